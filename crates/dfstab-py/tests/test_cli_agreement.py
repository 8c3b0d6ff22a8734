"""Python and the CLI's JSON agree on the paper's worked example (a0 = 20, wn = 2, xi = 0.4, a1 in
{12, 35}, beta_l in {90, 45}): limit cycles, boundaries at one (a0, wn), simulate, orbit, verify,
linear stability, and on loop files (limit cycles, linear stability, simulate, orbit, verify).
Both call the same library path and Python's results are built from the library's f64s directly
(no JSON on the way), so the numbers are identical to the last bit: the comparisons are exact
(`close(..., tol=0.0)`), except where noted."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import dfstab
from conftest import close
from dfstab._record import plain

CASES = [(12.0, 90.0), (35.0, 90.0), (12.0, 45.0), (35.0, 45.0)]
WORKED = ["--a0", "20", "--wn", "2", "--xi", "0.4"]


@pytest.mark.parametrize("a1,bl", CASES)
def test_limit_cycles_match_cli(cli: Callable[..., Any], a1: float, bl: float) -> None:
    want = cli("limit-cycles", *WORKED, "--a1", str(a1), "--beta-limit", str(bl))["loops"][0]["cases"][0]
    got = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=bl).limit_cycles()
    assert got.linearly_stable == want["linearly_stable"]
    # The verdict has the CLI's keys exactly (the amplitude sigma beta_l beside sigma).
    verdict = plain(got.verdict)
    assert set(verdict) == set(want["verdict"])
    assert not close(verdict, want["verdict"], tol=0.0)
    assert len(got) == len(want["limit_cycles"])
    for c, w in zip(got, want["limit_cycles"]):
        # One row type (the library's LimitCycleRow) for both: the CLI's keys exactly, bit for bit.
        assert set(c.field_names()) == set(w)
        assert not close(plain(c), w, tol=0.0)
        assert c.amplitude == pytest.approx(c.sigma * np.radians(bl), rel=1e-15)


@pytest.mark.parametrize("bl", [90.0, 45.0])
def test_boundaries_match_cli(cli: Callable[..., Any], bl: float) -> None:
    want = cli("boundaries", "--xi", "0.4", "--a0", "20", "--wn", "2", "--a1-max", "80", "--beta-limit", str(bl))["loops"][0]
    got = dfstab.Loop.lester(a0=20, a1=35, wn=2, xi=0.4, beta_limit_deg=bl).boundaries(a1=np.arange(1, 81))
    assert got.gain_max == 80.0
    assert not close(plain(got.linear_gains), want["linear_crossings"], tol=0.0)
    assert len(got.branches) == len(want["branches"]) >= 1
    for b, wb in zip(got.branches, want["branches"]):
        keys = ("gain", "sigma", "w", "stability")
        mine = [{"gain": float(a), "sigma": float(s), "w": float(w), "stability": st} for a, s, w, st in zip(b.gain, b.sigma, b.w, b.stability)]
        assert not close(mine, [{k: p[k] for k in keys} for p in wb["points"]], tol=0.0)


@pytest.mark.parametrize("a1,bl", CASES)
def test_simulate_matches_cli(cli: Callable[..., Any], a1: float, bl: float) -> None:
    want = cli("simulate", *WORKED, "--a1", str(a1), "--beta-limit", str(bl), "--theta0-deg", "5", "--t-end", "300")[
        "loops"
    ][0]["runs"][0]["result"]
    # With and without the sampled history: sampling must not change the run.
    for dt in (None, 0.01):
        sim = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=bl).simulate(t_end=300, theta0_deg=5, sample_dt=dt)
        assert not close(sim.result.to_dict(), want, tol=0.0), dt
        assert sim.outcome == want["outcome"] and sim.sigma == want["sigma"] and sim.w == want["w"]
    assert sim.states.shape == (sim.t.size, 5) and sim.t[0] == 0.0 and sim.t[-1] == pytest.approx(want["t_final"])
    assert sim.states[0, 1] == pytest.approx(np.radians(5.0))


@pytest.mark.parametrize("a1,bl", [(12.0, 90.0), (35.0, 90.0), (35.0, 45.0)])
def test_orbit_matches_cli(cli: Callable[..., Any], a1: float, bl: float) -> None:
    loop = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=bl)
    stable = [c for c in loop.limit_cycles() if c.stability == "stable"][0]
    assert stable.sigma is not None
    # At a1 = 12 the run from theta0 = 5 deg diverges: start on the predicted cycle, as the CLI can.
    nc = f"{stable.sigma!r}:{stable.w!r}"
    want = cli("orbit", *WORKED, "--a1", str(a1), "--beta-limit", str(bl), "--near-cycle", nc)["loops"][0]["orbits"][0]
    got = loop.orbit(near_cycle=(stable.sigma, stable.w))
    # The CLI's orbit rows carry their gain beside the library's orbit.
    assert want.pop("gain") == a1
    assert not close(got.to_dict(), want, tol=0.0)
    assert got.stability == want["stability"] and got.period == want["period"]
    assert got.floquet.dtype == np.complex128 and got.floquet.flags.c_contiguous
    assert np.max(np.abs(got.floquet)) == pytest.approx(want["spectral_radius"], rel=1e-12)


def test_orbit_from_a_diverging_run_is_a_convergence_error_as_in_the_cli(cli: Callable[..., Any]) -> None:
    with pytest.raises(RuntimeError, match="diverged") as cli_err:
        cli("orbit", *WORKED, "--a1", "12", "--beta-limit", "90")
    with pytest.raises(dfstab.ConvergenceError, match="diverged") as py_err:
        dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=90).orbit()
    assert str(py_err.value) in str(cli_err.value)
    # beta_l = 45, a1 = 12: no limit cycle and a diverging run; the same error both ways.
    with pytest.raises(RuntimeError, match="did not converge") as cli_err:
        cli("orbit", *WORKED, "--a1", "12", "--beta-limit", "45")
    with pytest.raises(dfstab.ConvergenceError) as py_err:
        dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=45).orbit()
    assert str(py_err.value) in str(cli_err.value)
    assert issubclass(dfstab.ConvergenceError, RuntimeError)


def test_verify_matches_cli(cli: Callable[..., Any]) -> None:
    want = cli("verify", *WORKED, "--a1", "12,35", "--beta-limit", "90")["loops"][0]["rows"]
    got = dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=90).verify(a1=[12, 35])
    assert len(got) == len(want) == 3
    for g, w in zip(got, want):
        # The CLI's rows are the library's rows, with the engine's sigma beside the amplitudes.
        d = g.to_dict()
        assert not close(d, {k: w[k] for k in d}, tol=0.0)
    assert [g.verdict for g in got] == ["confirmed_not_periodic", "threshold_found", "confirmed_not_periodic"]


def test_linear_stability_matches_cli(cli: Callable[..., Any]) -> None:
    want = cli("linear", "--xi", "0.4", "--wn", "4", "--a0", "10")["loops"][0]
    got = dfstab.Loop.lester(a0=10, a1=5, wn=4, xi=0.4).linear_stability()
    assert got.gain_name == "a1" and len(got.stable) >= 1
    assert not close([list(iv) for iv in got.stable], want["stable"], tol=0.0)
    assert not close([{"gain": c.a1, "w": c.w} for c in got.crossings], want["crossings"], tol=0.0)
    lo, hi = got.stable[0]
    assert got.is_stable(lo + 0.5 * ((hi or lo + 2.0) - lo)) and not got.is_stable(lo * 0.5)


def test_loop_file_matches_cli(cli: Callable[..., Any], tmp_path: Path) -> None:
    f = tmp_path / "loop.toml"
    f.write_text(
        '[linear]\nnum = [10.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 1.0\n\n[nonlinearity]\nkind = "saturation"\nlimit = 1.0\n'
    )
    want = cli("limit-cycles", "--loop", str(f))["loops"][0]["cases"][0]
    got = dfstab.Loop.from_toml(f).limit_cycles()
    assert len(got) == len(want["limit_cycles"]) == 1
    assert not close(
        {"amplitude": got[0].amplitude, "w": got[0].w, "stability": got[0].stability},
        {k: want["limit_cycles"][0][k] for k in ("amplitude", "w", "stability")},
        tol=0.0,
    )
    sim_want = cli("simulate", "--loop", str(f), "--t-end", "100")["loops"][0]["runs"][0]["result"]
    sim = dfstab.Loop.from_toml(f).simulate(t_end=100)
    assert not close(sim.result.to_dict(), sim_want, tol=0.0)


SAT = '[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n\n[nonlinearity]\nkind = "saturation"\nlimit = 1.0\n'
BENDING = (
    '[vehicle]\npreset = "max-q"\n[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n'
    "[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 90.0\n"
)


@pytest.mark.parametrize("text", [SAT, BENDING], ids=["saturation", "bending"])
def test_loop_file_verify_and_linear_match_cli_to_the_bit(cli: Callable[..., Any], tmp_path: Path, text: str) -> None:
    # verify works for every loop: the library's verify_loop, as `verify --loop`.
    f = tmp_path / "loop.toml"
    f.write_text(text)
    loop = dfstab.Loop.from_toml(f)
    # Without --gain the CLI follows the boundary branches; at the file's gain it is `Loop.verify()`.
    want = cli("verify", "--loop", str(f), "--gain", "12")["loops"][0]["rows"]
    got = loop.verify()
    assert len(got) == len(want) >= 1
    for g, w in zip(got, want):
        d = g.to_dict()
        assert not close(d, {k: w[k] for k in d}, tol=0.0)
    lin_want = cli("linear", "--loop", str(f))["loops"][0]
    lin = loop.linear_stability()
    assert not close([list(iv) for iv in lin.stable], lin_want["stable"], tol=0.0)
    assert not close([{"gain": c.a1, "w": c.w} for c in lin.crossings], lin_want["crossings"], tol=0.0)


def test_state_space_plant_keeps_the_users_states() -> None:
    # A loop from (A, B, C, D) runs on those states: x0 is in the user's coordinates, and while the
    # saturation stays linear the run is the closed-form solution x(t) = expm((A - k B C) t) x0.
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -2.0, -3.0]])
    T = np.array([[1.0, 0.5, 0.0], [0.0, 2.0, -1.0], [0.3, 0.0, 1.0]])  # not a canonical form
    Ti = np.linalg.inv(T)
    A2, B2, C2 = T @ A @ Ti, T @ np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 0.0, 0.0]]) @ Ti
    k = 0.5
    loop = dfstab.Loop((A2, B2, C2, 0.0), dfstab.Saturation(limit=1e6), gain=k)
    x0 = [0.01, -0.02, 0.03]
    sim = loop.simulate(t_end=5.0, x0=x0, sample_dt=0.5)
    assert sim.states.shape[1] == 3 and list(sim.states[0]) == x0
    acl = A2 - k * B2 @ C2
    lam, V = np.linalg.eig(acl)
    Vi = np.linalg.inv(V)
    for t, x in zip(sim.t, sim.states):
        want = (V @ np.diag(np.exp(lam * t)) @ Vi @ np.array(x0)).real
        assert np.allclose(x, want, rtol=1e-7, atol=1e-12), (t, x, want)
    # The same plant as a transfer function gives the same limit cycles (the same L(s)).
    tf_loop = dfstab.Loop((A2, B2, C2, 0.0), dfstab.Saturation(limit=1.0), gain=12.0)
    num, den = [1.0], [1.0, 3.0, 2.0, 0.0]
    ref = dfstab.Loop((num, den), dfstab.Saturation(limit=1.0), gain=12.0).limit_cycles()
    mine = tf_loop.limit_cycles()
    assert len(mine) == len(ref) == 1 and mine[0].w == pytest.approx(ref[0].w, rel=1e-9)


def test_a_vehicle_loop_file_starts_from_engineering_units_as_the_cli(cli: Callable[..., Any], tmp_path: Path) -> None:
    # Before, only Loop.lester took theta0_deg: a vehicle loop from a file (here with a bending
    # mode) could start only from x0. The start is now the library's RunStart for every loop.
    f = tmp_path / "bending.toml"
    f.write_text(BENDING)
    want = cli("simulate", "--loop", str(f), "--theta0-deg", "2", "--theta-dot0-deg-s", "1", "--t-end", "60")["loops"][0]
    sim = dfstab.Loop.from_toml(f).simulate(t_end=60, theta0_deg=2, theta_dot0_deg_s=1)
    assert not close(sim.result.to_dict(), want["runs"][0]["result"], tol=0.0)
    # The physical states are named and the attitude starts where it was asked to.
    assert sim.state_names[:3] == ("y_dot", "theta", "theta_dot") and sim.state_names[-2:] == ("beta", "beta_dot")
    assert sim.states.shape[1] == len(sim.state_names) > 5
    assert sim.states[0, 1] == pytest.approx(np.radians(2.0), rel=1e-15)
    assert sim.states[0, 2] == pytest.approx(np.radians(1.0), rel=1e-15)
    assert set(sim.signals) == {"e", "u", "beta_c", "on_stop"}


def test_a_start_the_loop_cannot_use_is_refused_naming_it(tmp_path: Path) -> None:
    sat = dfstab.Loop.from_toml(_write(tmp_path, "sat.toml", SAT))
    with pytest.raises(ValueError, match="`theta0_deg`"):
        sat.simulate(t_end=1, theta0_deg=3)
    with pytest.raises(ValueError, match="`beta_init_deg`"):
        sat.simulate(t_end=1, beta0_deg=3)
    paper = dfstab.Loop.lester(a0=20, a1=35, wn=2, xi=0.4, beta_limit_deg=45)
    with pytest.raises(ValueError, match="both set the start"):
        paper.simulate(t_end=1, theta0_deg=3, x0=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="both set the start"):
        paper.orbit(t_end=1, theta0_deg=3, near_cycle=(1.0, 2.0))


def _write(d: Path, name: str, text: str) -> Path:
    p = d / name
    p.write_text(text)
    return p


def test_a_loop_without_the_engine_has_no_sigma_as_in_the_cli(cli: Callable[..., Any], tmp_path: Path) -> None:
    # Before, Python's cycles and verdict of a saturation loop carried `sigma` (the amplitude
    # again) and `beta0_deg` (the amplitude read as radians of an engine angle), which the CLI's
    # JSON leaves out (issue 25).
    f = _write(tmp_path, "sat.toml", SAT)
    want = cli("limit-cycles", "--loop", str(f))["loops"][0]["cases"][0]
    got = dfstab.Loop.from_toml(f).limit_cycles()
    assert plain(got.verdict) == want["verdict"] and "sigma" not in want["verdict"]
    assert len(got) == len(want["limit_cycles"]) == 1
    for c, w in zip(got, want["limit_cycles"]):
        assert "sigma" not in c.field_names() and "beta0_deg" not in c.field_names()
        assert set(c.field_names()) == set(w)
        assert {k: plain(getattr(c, k)) for k in w} == w


def test_edge_cases_of_issue_22_from_python_as_from_the_cli(cli: Callable[..., Any], tmp_path: Path) -> None:
    # Item 3: backlash (half-gap 1) around 5/(s(s+1)). The small harmonic-balance cycle has no
    # periodic orbit; `verify` once reported a threshold at the gap (0.99999999764). Python gets
    # the library's row: no exact orbit, no threshold, as the CLI.
    f = _write(tmp_path, "backlash.toml", '[linear]\nnum = [5.0]\nden = [1.0, 1.0, 0.0]\ngain = 1.0\n\n[nonlinearity]\nkind = "backlash"\nslope = 1.0\nlimit = 1.0\n')
    want = cli("verify", "--loop", str(f), "--gain", "1")["loops"][0]["rows"]
    got = dfstab.Loop.from_toml(f).verify()
    assert [r.verdict for r in got] == [w["verdict"] for w in want] == ["no_exact_orbit", "confirmed"]
    assert got[0].threshold_amplitude is None and got[0].orbit is None
    # Item 1: a relay with hysteresis (M = 1, h = 0.5) around k/s with k = 2 moves on a triangle
    # wave of peak h: e' = -k u ramps at k M between the switching points, half period 2h/(k M),
    # so w = pi k M/(2h) and the fundamental amplitude is 8h/pi^2. The exact orbit from Python
    # has them to 1e-9 (before, `orbit` failed on this one-state loop: "the flow is tangent").
    k, m, h = 2.0, 1.0, 0.5
    loop = dfstab.Loop(([k], [1.0, 0.0]), dfstab.RelayHysteresis(level=m, half_width=h), gain=1.0)
    o = loop.orbit(t_end=50.0)
    assert o.w == pytest.approx(np.pi * k * m / (2 * h), rel=1e-9)
    assert o.amplitude == pytest.approx(8 * h / np.pi**2, rel=1e-9)
    assert o.peak == pytest.approx(h, rel=1e-9)


def test_verify_of_a_delayed_loop_is_the_clis(cli: Callable[..., Any], tmp_path: Path) -> None:
    # `verify --loop` takes a delay (the runs and the exact orbits carry the history); Python's
    # `Loop.verify` goes through the same library call and gives the same rows, key for key
    # (before, Python refused the delay that the CLI takes).
    f = _write(tmp_path, "sat_delay.toml", '[linear]\nnum = [10.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 1.0\ndelay = 0.1\n\n[nonlinearity]\nkind = "saturation"\nlimit = 1.0\n')
    want = cli("verify", "--loop", str(f), "--gain", "1")["loops"][0]["rows"]
    got = dfstab.Loop.from_toml(f).verify()
    assert len(got) == len(want) >= 1
    for r, w in zip(got, want):
        assert set(r.field_names()) == set(w)
        assert {k: plain(getattr(r, k)) for k in w} == w
