"""Python and the CLI's JSON agree to 1e-12 on the paper's worked example (a0 = 20, wn = 2,
xi = 0.4, a1 in {12, 35}, beta_l in {90, 45}): limit cycles, boundaries at one (a0, wn), simulate,
orbit, verify, linear stability and a loop file. Both call the same library path, so the numbers are
in fact identical; 1e-12 is the issue's bound."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import dfstab
from conftest import close

CASES = [(12.0, 90.0), (35.0, 90.0), (12.0, 45.0), (35.0, 45.0)]
WORKED = ["--a0", "20", "--wn", "2", "--xi", "0.4"]


@pytest.mark.parametrize("a1,bl", CASES)
def test_limit_cycles_match_cli(cli: Callable[..., Any], a1: float, bl: float) -> None:
    want = cli("limit-cycles", *WORKED, "--a1", str(a1), "--beta-limit", str(bl))["loops"][0]["cases"][0]
    got = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=bl).limit_cycles()
    assert got.linearly_stable == want["linearly_stable"]
    # The CLI's verdict adds the amplitude (sigma beta_l) beside the library's keys.
    assert not close(got.verdict, {k: want["verdict"][k] for k in got.verdict})
    assert len(got) == len(want["limit_cycles"])
    for c, w in zip(got, want["limit_cycles"]):
        assert not close(
            {k: getattr(c, k) for k in ("sigma", "w", "beta0_deg", "stability", "branch", "residual", "harmonic_ratio")}, w
        )
        assert c.amplitude == pytest.approx(c.sigma * np.radians(bl), rel=1e-15)


@pytest.mark.parametrize("bl", [90.0, 45.0])
def test_boundaries_match_cli(cli: Callable[..., Any], bl: float) -> None:
    want = cli("boundaries", "--xi", "0.4", "--a0", "20", "--wn", "2", "--a1-max", "80", "--beta-limit", str(bl))["loops"][0]
    got = dfstab.Loop.lester(a0=20, a1=35, wn=2, xi=0.4, beta_limit_deg=bl).boundaries(a1=np.arange(1, 81))
    assert got.gain_max == 80.0
    assert not close(list(got.linear_gains), want["linear_crossings"])
    assert len(got.branches) == len(want["branches"]) >= 1
    for b, wb in zip(got.branches, want["branches"]):
        mine = [{"gain": a, "sigma": s, "w": w, "stability": st} for a, s, w, st in zip(b.gain, b.sigma, b.w, b.stability)]
        assert not close(mine, [{k: p[k] for k in ("gain", "sigma", "w", "stability")} for p in wb["points"]])


@pytest.mark.parametrize("a1,bl", CASES)
def test_simulate_matches_cli(cli: Callable[..., Any], a1: float, bl: float) -> None:
    want = cli("simulate", *WORKED, "--a1", str(a1), "--beta-limit", str(bl), "--theta0-deg", "5", "--t-end", "300")
    # With and without the sampled history: sampling must not change the run.
    for dt in (None, 0.01):
        sim = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=bl).simulate(t_end=300, theta0_deg=5, sample_dt=dt)
        assert not close(sim.result, want), dt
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
    want = cli("orbit", *WORKED, "--a1", str(a1), "--beta-limit", str(bl), "--near-cycle", nc)
    got = loop.orbit(near_cycle=(stable.sigma, stable.w))
    assert not close(got.result, want)
    assert got.stability == want["stability"] and got.period == want["period"]
    assert got.multipliers.dtype == np.complex128 and got.multipliers.flags.c_contiguous
    assert np.max(np.abs(got.multipliers)) == pytest.approx(want["spectral_radius"], rel=1e-12)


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
    want = cli("verify", *WORKED, "--a1", "12,35", "--beta-limit", "90")
    got = dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=90).verify(a1=[12, 35])
    assert len(got) == len(want) == 3
    for g, w in zip(got, want):
        # The CLI's rows carry their (a0, wn) context beside the library's row (serde flatten).
        assert not close(g.result, {k: w[k] for k in g.result})
    assert [g.verdict for g in got] == ["confirmed_not_periodic", "threshold_found", "confirmed_not_periodic"]


def test_linear_stability_matches_cli(cli: Callable[..., Any]) -> None:
    want = cli("linear", "--xi", "0.4", "--wn", "4", "--a0", "10")["loops"][0]
    got = dfstab.Loop.lester(a0=10, a1=5, wn=4, xi=0.4).linear_stability()
    assert got.gain_name == "a1" and len(got.stable) >= 1
    assert not close([list(iv) for iv in got.stable], want["stable"])
    assert not close([{"gain": c.gain, "w": c.w} for c in got.crossings], want["crossings"])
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
    )
    sim_want = cli("simulate", "--loop", str(f), "--t-end", "100")["runs"][0]["result"]
    sim = dfstab.Loop.from_toml(f).simulate(t_end=100)
    assert not close(sim.result, sim_want)
