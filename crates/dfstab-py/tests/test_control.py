"""Interoperation with python-control: plants, the saturation loop against
`control.describing_function_response` (to the latter's accuracy) with the exact orbit beside it,
and dfstab's elements inside python-control's describing-function functions."""

from __future__ import annotations

import warnings

import control as ct  # type: ignore[import-untyped]
import numpy as np
import pytest

import dfstab

PLANT = ct.tf([10], [1, 3, 2, 0])  # 10 / (s (s + 1) (s + 2))


def test_saturation_loop_agrees_with_python_control_and_the_exact_orbit() -> None:
    loop = dfstab.Loop(PLANT, dfstab.Saturation(limit=1))
    cycles = loop.limit_cycles()
    assert len(cycles) == 1 and cycles[0].stability == "stable"
    c = cycles[0]
    # The exact answer of harmonic balance: w = sqrt(2) (phase crossover of G), N(a) = 1/|G| = 0.6.
    assert c.w == pytest.approx(np.sqrt(2.0), rel=1e-12)
    assert complex(dfstab.Saturation(limit=1).describing_function(c.amplitude)).real == pytest.approx(0.6, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        resp = ct.describing_function_response(PLANT, ct.saturation_nonlinearity(1), np.linspace(1, 5, 50), omega=np.logspace(-1, 1, 400))
    (a_ct, w_ct), = resp.intersections
    # python-control refines with scipy.optimize.minimize (default tolerances): ~1e-7 relative.
    assert c.amplitude == pytest.approx(a_ct, rel=1e-6)
    assert c.w == pytest.approx(w_ct, rel=1e-6)
    # The exact periodic orbit of the nonlinear loop, beside the prediction: close, and stable.
    orb = loop.orbit(t_end=200)
    assert orb.stability == "stable" and orb.spectral_radius < 1
    assert orb.amplitude == pytest.approx(c.amplitude, rel=0.05)
    assert orb.w == pytest.approx(c.w, rel=0.02)
    assert orb.period == pytest.approx(2 * np.pi / orb.w, rel=1e-12)


def test_dfstab_elements_work_inside_python_control() -> None:
    amp = np.linspace(0.5, 5, 40)
    sat = dfstab.Saturation(limit=1)
    np.testing.assert_allclose(ct.describing_function(sat, amp), ct.describing_function(ct.saturation_nonlinearity(1), amp), rtol=1e-12, atol=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ct.describing_function_response(PLANT, sat, np.linspace(1, 5, 50), omega=np.logspace(-1, 1, 400))
    assert len(r.intersections) == 1
    assert r.intersections[0][1] == pytest.approx(np.sqrt(2.0), rel=1e-6)
    # The static map, as python-control's zero check and plots call it.
    assert sat(0.0) == 0.0 and sat(3.0) == 1.0
    np.testing.assert_array_equal(sat(np.array([-2.0, 0.5, 2.0])), [-1.0, 0.5, 1.0])


def test_relay_with_hysteresis_matches_python_control() -> None:
    # python-control's relay_hysteresis_nonlinearity(b, c): output +-b, switching at +-c.
    amp = np.linspace(0.2, 4, 30)
    mine = dfstab.describing_function(dfstab.RelayHysteresis(level=1.0, half_width=0.1), amp)
    theirs = ct.describing_function(ct.relay_hysteresis_nonlinearity(1.0, 0.1), amp)
    np.testing.assert_allclose(mine, theirs, rtol=1e-10)
    # Below the switching level there is no describing function: NaN, not an error.
    assert np.isnan(dfstab.describing_function(dfstab.RelayHysteresis(level=1.0, half_width=0.5), 0.3)).all()


def test_python_control_nonlinearity_is_evaluated_by_its_own_method() -> None:
    amp = np.linspace(0.5, 3, 7)
    got = dfstab.describing_function(ct.saturation_nonlinearity(1), amp)
    np.testing.assert_allclose(got, dfstab.describing_function(dfstab.Saturation(limit=1), amp), rtol=1e-12)



def test_python_control_nonlinearity_in_harmonic_balance() -> None:
    """A python-control DescribingFunctionNonlinearity drives dfstab's harmonic balance (called back
    one call at a time): the same cycle as dfstab's own saturation, to the quadrature-free closed
    forms of both (python-control's saturation DF is closed form too)."""
    mine = dfstab.Loop(PLANT, dfstab.Saturation(limit=1)).limit_cycles()
    theirs = dfstab.Loop(PLANT, ct.saturation_nonlinearity(1)).limit_cycles()
    assert len(theirs) == 1 and theirs[0].stability == "stable" and theirs.linearly_stable is None
    assert theirs[0].amplitude == pytest.approx(mine[0].amplitude, rel=1e-10)
    assert theirs[0].w == pytest.approx(mine[0].w, rel=1e-10)
    loop = dfstab.Loop(PLANT, ct.saturation_nonlinearity(1))
    assert loop.element["kind"] == "python"
    assert len(loop.boundaries(gain=[3.0]).branches) >= 1
    for f in (loop.linear_stability, loop.simulate, loop.orbit):
        with pytest.raises(ValueError, match="`nonlinearity`"):
            f()
    # An object with no describing function is the wrong kind of nonlinearity: a TypeError.
    with pytest.raises(TypeError, match="`nonlinearity`"):
        dfstab.Loop(PLANT, object())


def test_limit_cycles_on_the_given_amplitudes_and_frequencies() -> None:
    loop = dfstab.Loop(PLANT, dfstab.Saturation(limit=1))
    full = loop.limit_cycles()[0]
    same = loop.limit_cycles(amplitude=np.linspace(1, 5, 50), w=np.logspace(-1, 1, 400))
    assert len(same) == 1 and same[0].amplitude == pytest.approx(full.amplitude, rel=1e-9)
    assert len(loop.limit_cycles(amplitude=np.linspace(3, 5, 20))) == 0  # the cycle (2.03) is outside
    for bad in ([1.0], [1.0, np.nan], [-1.0, 2.0]):
        with pytest.raises(ValueError, match="`amplitude`"):
            loop.limit_cycles(amplitude=bad)


def test_plant_forms_give_the_same_loop() -> None:
    base = dfstab.Loop(PLANT, dfstab.Saturation(limit=1)).limit_cycles()[0]
    forms = [
        ([10], [1, 3, 2, 0]),
        ct.tf2ss(PLANT),
        tuple(ct.ssdata(ct.tf2ss(PLANT))),
    ]
    for f in forms:
        c = dfstab.Loop(f, dfstab.Saturation(limit=1)).limit_cycles()[0]
        assert c.amplitude == pytest.approx(base.amplitude, rel=1e-9)
        assert c.w == pytest.approx(base.w, rel=1e-9)
    # Not a plant at all: a TypeError (a plant of the wrong shape is a ValueError).
    with pytest.raises(TypeError, match="plant"):
        dfstab.Loop("not a plant", dfstab.Saturation())


def test_linear_part_is_a_python_control_transfer_function() -> None:
    loop = dfstab.Loop(PLANT, dfstab.Saturation(limit=1), gain=2.5)
    tf = loop.linear_part()
    assert isinstance(tf, ct.TransferFunction)
    w = np.array([0.3, 1.0, 4.0])
    np.testing.assert_allclose(tf(1j * w), 2.5 * PLANT(1j * w), rtol=1e-12)
    np.testing.assert_allclose(loop.frequency_response(w), 2.5 * PLANT(1j * w), rtol=1e-12)
    # The paper's loop: G = (a0 + a1 s) A/C.
    lp = dfstab.Loop.lester(a0=20, a1=35).linear_part()
    num, den = dfstab.Vehicle.max_q().plant()
    np.testing.assert_allclose(lp(1j * w), (20 + 35j * w) * ct.tf(num, den)(1j * w), rtol=1e-10)


def test_linear_stability_of_the_saturation_loop_is_exact() -> None:
    # 1 + k 10/(s (s+1) (s+2)) = 0: s^3 + 3 s^2 + 2 s + 10 k, stable for 0 < k < 0.6, crossing w = sqrt 2.
    lin = dfstab.Loop(PLANT, dfstab.Saturation(limit=1)).linear_stability()
    assert lin.gain_name == "k" and len(lin.stable) == 1
    lo, hi = lin.stable[0]
    assert lo == 0.0 and hi == pytest.approx(0.6, rel=1e-12)
    assert lin.crossings[0].w == pytest.approx(np.sqrt(2.0), rel=1e-10)
    assert lin.is_stable(0.5) and not lin.is_stable(0.7)
