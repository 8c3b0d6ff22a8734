"""describing_function: numpy broadcasting, dtypes and C-contiguous arrays out; bad input raises
ValueError naming the parameter (NaN, negative, empty among them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dfstab

ENGINE = dfstab.Engine(xi=0.4, wn=1, beta_limit_deg=90)


def test_issue_example_broadcasts_to_a_complex_c_contiguous_grid() -> None:
    a = np.linspace(0.1, 3, 30)[:, None]
    w = np.linspace(0.2, 2, 19)
    N = dfstab.describing_function(ENGINE, amplitude=a, w=w)
    assert N.shape == (30, 19) and N.dtype == np.complex128 and N.flags.c_contiguous
    for i, j in [(0, 0), (7, 3), (29, 18), (15, 10)]:
        assert N[i, j] == ENGINE.describing_function(float(a[i, 0]), float(w[j]))


def test_engine_df_reduces_to_the_linear_engine_at_small_amplitude() -> None:
    # Below the stops the engine is wn^2/(s^2 + 2 xi wn s + wn^2) followed by sin: N -> that, sigma -> 0.
    w = np.array([0.3, 0.9, 1.7])
    N = dfstab.describing_function(ENGINE, 1e-3, w)
    lin = 1.0 / (1.0 - w**2 + 2j * 0.4 * w)
    np.testing.assert_allclose(N, lin, rtol=1e-5)


def test_scalars_and_shapes() -> None:
    assert dfstab.describing_function(ENGINE, 0.5, 1.0).shape == ()
    assert dfstab.describing_function(ENGINE, [0.5, 1.0], 1.0).shape == (2,)
    assert dfstab.describing_function(ENGINE, np.ones((2, 1, 3)), np.ones((4, 1))).shape == (2, 4, 3)
    s = dfstab.describing_function(dfstab.Saturation(limit=1), np.linspace(0.5, 3, 12).reshape(3, 4))
    assert s.shape == (3, 4) and s.dtype == np.complex128 and s.flags.c_contiguous
    with pytest.raises(ValueError, match="`w`"):
        dfstab.describing_function(ENGINE, np.ones(3), np.ones(4))


def test_dtypes_and_non_contiguous_inputs() -> None:
    a = np.linspace(0.2, 3, 40)
    want = dfstab.describing_function(dfstab.Saturation(limit=1), a)
    for x in (a.astype(np.float32), a[::-1][::-1], np.asfortranarray(np.vstack([a, a]))[0], list(a)):
        got = dfstab.describing_function(dfstab.Saturation(limit=1), x)
        assert got.flags.c_contiguous and got.dtype == np.complex128
        np.testing.assert_allclose(got, want, rtol=1e-6)
    strided = np.asfortranarray(np.tile(a, (3, 1)))
    out = dfstab.describing_function(ENGINE, strided, 1.0)
    assert out.flags.c_contiguous and out.shape == (3, 40)
    assert dfstab.describing_function(dfstab.Relay(), np.array([1, 2, 4])).dtype == np.complex128


def test_static_closed_forms() -> None:
    A = np.array([0.5, 1.0, 2.0, 10.0])
    sat = dfstab.describing_function(dfstab.Saturation(limit=1, slope=2), A)
    d = 1.0 / A
    expect = np.where(A <= 1, 2.0, 2.0 * (2 / np.pi) * (np.arcsin(np.minimum(d, 1)) + d * np.sqrt(np.maximum(1 - d**2, 0))))
    np.testing.assert_allclose(sat.real, expect, rtol=1e-14)
    np.testing.assert_allclose(dfstab.describing_function(dfstab.Relay(level=3), A).real, 12 / (np.pi * A), rtol=1e-14)
    dz = dfstab.describing_function(dfstab.DeadZone(half_width=1), A)
    np.testing.assert_allclose(dz.real + dfstab.describing_function(dfstab.Saturation(limit=1), A).real, 1.0, rtol=1e-14)
    assert abs(complex(dfstab.Sine().describing_function(2.0)).real - 2 * 0.5767248077568734 / 2.0) < 1e-12


@pytest.mark.parametrize("bad", [np.nan, -1.0, 0.0, np.inf])
def test_bad_amplitudes_name_amplitude(bad: float) -> None:
    with pytest.raises(ValueError, match="`amplitude`"):
        dfstab.describing_function(dfstab.Saturation(), np.array([1.0, bad]))
    with pytest.raises(ValueError, match="`amplitude`"):
        dfstab.describing_function(ENGINE, bad, 1.0)


@pytest.mark.parametrize("bad", [np.nan, -0.5])
def test_bad_frequencies_name_w(bad: float) -> None:
    with pytest.raises(ValueError, match="`w`"):
        dfstab.describing_function(ENGINE, [0.5, 1.0], bad)


def test_empty_inputs_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="`amplitude`.*empty"):
        dfstab.describing_function(dfstab.Saturation(), [])
    with pytest.raises(ValueError, match="`w`.*empty"):
        dfstab.describing_function(ENGINE, 1.0, np.array([]))
    with pytest.raises(ValueError, match="`a1`.*empty"):
        dfstab.Loop.lester().boundaries(a1=[])
    with pytest.raises(ValueError, match="`num`"):
        dfstab.Loop(([], [1.0, 1.0]), dfstab.Saturation())
    with pytest.raises(ValueError, match="`w`"):
        ENGINE.describing_function(1.0)


def test_bad_parameters_name_the_parameter(tmp_path: Path) -> None:
    cases = [
        (lambda: dfstab.Loop.lester(a0=float("nan")), "a0"),
        (lambda: dfstab.Loop.lester(a1=float("nan")), "a1"),
        (lambda: dfstab.Loop.lester(xi=10.0), "xi"),
        # an overdamped engine is a linear model; harmonic balance needs 0 < xi < 1
        (lambda: dfstab.Loop.lester(xi=1.5).limit_cycles(), "xi"),
        (lambda: dfstab.Loop.lester(wn=-2.0), "wn"),
        (lambda: dfstab.Loop.lester(beta_limit_deg=120.0), "beta_limit_deg"),
        (lambda: dfstab.Engine(xi=0.4, wn=1, beta_limit_deg=0.0), "beta_limit_deg"),
        (lambda: dfstab.Saturation(limit=-1.0), "limit"),
        (lambda: dfstab.Saturation(limit=1.0, slope=float("nan")), "slope"),
        (lambda: dfstab.DeadZone(half_width=-0.1), "half_width"),
        (lambda: dfstab.RateLimit(rate=0.0), "rate"),
        (lambda: dfstab.Loop.lester().simulate(t_end=-1.0), "t_end"),
        (lambda: dfstab.Loop.lester().simulate(theta0_deg=float("nan")), "theta0_deg"),
        (lambda: dfstab.Loop.lester().simulate(sample_dt=0.0), "sample_dt"),
        # The one tolerance range of every integration (ode::Tolerances), checked before the run.
        (lambda: dfstab.Loop.lester().orbit(rtol=0.05), "rtol"),
        (lambda: dfstab.Loop.lester().orbit(tol=0.0), "tol"),
        (lambda: dfstab.Loop.lester().boundaries(a1=[10.0, float("nan")]), "a1"),
        (lambda: dfstab.Loop.lester().boundaries(a1=[-5.0]), "a1"),
        (lambda: dfstab.Loop.lester().verify(a1=[-12.0]), "a1"),
        (lambda: dfstab.Loop(([1.0], [1.0, float("nan")]), dfstab.Saturation()), "den"),
        (lambda: dfstab.Loop(([1.0, 0.0, 0.0], [1.0, 1.0]), dfstab.Saturation()), "num"),
        (lambda: dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Saturation()).simulate(x0=[1.0, 2.0]), "x0"),
        (lambda: dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay()).linear_stability(), "nonlinearity"),
    ]
    for f, name in cases:
        with pytest.raises(ValueError, match=f"`{name}`"):
            f()
    bad = tmp_path / "bad.toml"
    bad.write_text('[linear]\nnum = [1.0]\nden = [1.0, 1.0]\nbogus = 3\n\n[nonlinearity]\nkind = "saturation"\nlimit = 1.0\n')
    with pytest.raises(ValueError, match="bogus"):
        dfstab.Loop.from_toml(bad)
    veh = tmp_path / "v.toml"
    veh.write_text("normal_damping = 1.0\n")
    with pytest.raises(ValueError, match="missing key"):
        dfstab.Vehicle.from_toml(veh)


def test_convergence_error_is_its_own_exception() -> None:
    assert issubclass(dfstab.ConvergenceError, RuntimeError) and not issubclass(dfstab.ConvergenceError, ValueError)
    # A linearly stable loop settles to the equilibrium: no periodic orbit near the end of the run.
    loop = dfstab.Loop(([1.0], [1.0, 2.0, 1.0]), dfstab.Saturation(limit=1))
    with pytest.raises(dfstab.ConvergenceError):
        loop.orbit(t_end=50)


def test_rate_limiter_describing_function_closed_form():
    """The rate limiter's N depends on rho = R/(A w) only: 1 for rho >= 1, and 2 rho^2 - j (4 rho/pi)
    sqrt(1 - (rho pi/2)^2) in the triangle regime rho < 2/sqrt(4 + pi^2) (closed form)."""
    import math
    rl = dfstab.RateLimit(rate=0.5)
    n = dfstab.describing_function(rl, amplitude=np.array([0.25, 5.0]), w=np.array([1.0, 1.0]))
    assert n.dtype == np.complex128
    assert abs(n[0] - 1.0) < 1e-15
    rho = 0.5 / 5.0
    y = rho * math.pi / 2
    want = complex(2 * rho * rho, -(4 * rho / math.pi) * math.sqrt(1 - y * y))
    assert abs(n[1] - want) < 1e-12
