"""A pure delay in a Python loop (issue 23): ``delay=``, the exact frequency response, harmonic
balance of a relay with a delayed first-order plant against its closed form, ``margins()``, and the
the delayed relay oscillation simulated against its closed form, and the exact boundaries of the
delayed paper's loop against the CLI's."""

from __future__ import annotations

import math
from typing import Any, Callable, Dict

import numpy as np
import pytest

import dfstab
from conftest import close
from dfstab._record import plain


def test_relay_with_delay_matches_the_closed_form() -> None:
    # e^{-theta s}/(s + 1) with a unit relay: w theta + atan(w) = pi, A = 4/(pi sqrt(1 + w^2)).
    theta = 0.5
    loop = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay(), delay=theta)
    assert loop.delay == theta
    c = min(loop.limit_cycles(), key=lambda c: c.w)
    assert c.w * theta + math.atan(c.w) == pytest.approx(math.pi, rel=1e-12)
    assert c.amplitude == pytest.approx(4.0 / (math.pi * math.sqrt(1.0 + c.w**2)), rel=1e-9)
    # The frequency response carries the exact e^{-jw theta}.
    w = np.array([0.5, 2.0])
    undelayed = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay()).frequency_response(w)
    np.testing.assert_allclose(loop.frequency_response(w), undelayed * np.exp(-1j * w * theta), rtol=1e-14)


def test_margins_and_time_domain_refusal() -> None:
    loop = dfstab.Loop.lester(a0=10.0, a1=5.0, xi=0.7, wn=5.0, delay=0.02)
    m = loop.margins()
    lin = m["linear"]
    pm = lin["phase_margins"][0]
    assert lin["delay_margin"]["Extra"]["delay"] == pytest.approx(math.radians(pm["margin_deg"]) / pm["w"], rel=1e-12)
    assert m["describing_function"]["gain_up"]["db"] > 0.0
    # The engine is simulated with its command delayed, and so is a shaped element.
    assert loop.simulate(t_end=10.0).result.t_final == pytest.approx(10.0)
    shaped = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Table(), delay=0.1).simulate(t_end=10.0)
    assert shaped.result.t_final == pytest.approx(10.0)
    with pytest.raises(ValueError, match="delay"):
        dfstab.Loop.lester(delay=-1.0)
    assert loop.with_delay(0.0).delay == 0.0


def test_simulated_relay_with_delay_matches_the_closed_form() -> None:
    # e^{-theta s}/(s + 1) with a unit relay: half period ln(2 e^theta - 1), peak 1 - e^-theta
    # (derived in crates/dfstab/tests/time_delay.rs).
    theta = 0.5
    loop = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay(), delay=theta)
    r = loop.simulate(t_end=40.0, x0=[0.1], sample_dt=None)
    assert r.outcome == "limit_cycle"
    assert r.period == pytest.approx(2.0 * math.log(2.0 * math.exp(theta) - 1.0), rel=1e-8)
    assert r.result.peak == pytest.approx(1.0 - math.exp(-theta), rel=1e-8)


def test_exact_orbit_of_the_delayed_relay_matches_the_closed_form() -> None:
    # The exact orbit (the history over [-theta, 0] in its state): period 2 ln(2 e^theta - 1).
    theta = 0.5
    loop = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay(), delay=theta)
    o = loop.orbit(t_end=40.0, x0=[0.1])
    assert o.period == pytest.approx(2.0 * math.log(2.0 * math.exp(theta) - 1.0), rel=1e-9)


def test_delayed_orbits_continued_in_the_delay_follow_the_closed_form() -> None:
    # The relay with e^{-theta s}/(s + 1): every point's period is 2 ln(2 e^theta - 1) at its delay.
    loop = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay(), delay=0.5)
    c = loop.continue_orbit(0.3, 0.8, parameter="delay", t_end=40.0)
    n = 0
    for b in c.branches:
        assert b.end.kind == "gain_bound"
        for p in b.points:
            assert p.orbit.period == pytest.approx(2.0 * math.log(2.0 * math.exp(p.gain) - 1.0), rel=1e-8)
            assert p.orbit.multiplier_accuracy < 1e-4
            n += 1
    assert n >= 10
    # In the gain the period stays the one at theta = 0.5.
    g = loop.continue_orbit(0.5, 2.0, t_end=40.0)
    for p in g.branches[0].points:
        assert p.orbit.period == pytest.approx(2.0 * math.log(2.0 * math.exp(0.5) - 1.0), rel=1e-8)
    with pytest.raises(ValueError, match="parameter"):
        loop.continue_orbit(0.3, 0.8, parameter="tau")
    with pytest.raises(ValueError, match="delay"):
        dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay()).continue_orbit(0.0, 1.0, parameter="delay", t_end=40.0)


def test_time_margins_bracket_the_linear_ones() -> None:
    # 4/(s (s + 1)(s + 3)) with a saturation the disturbance never reaches: the linear gain
    # margin is the factor 3; the time-domain runs (300 s) place it on the safe side within 2 %
    # (how far depends on the realisation the disturbance is put into: 1.5 % here, 0.9 % in the
    # CLI's loop file).
    loop = dfstab.Loop(([4.0], [1.0, 4.0, 3.0, 0.0]), dfstab.Saturation(limit=10.0))
    m = loop.margins(0.05, time=True, factor_max=50.0)
    up = m["time"]["gain_up"]
    assert up["result"] == "bracket"
    assert 0.98 * 3.0 < up["value"] < 3.0
    assert up["settles"] < up["unsettled"]
    assert m["time"]["gain_down"]["result"] == "settles_to_bound"
    assert loop.margins(0.05)["time"] is None
    with pytest.raises(ValueError, match="factor_max"):
        loop.margins(0.05, time=True, factor_max=1.0)


def test_exact_margins_are_the_crossings_when_the_element_is_inactive() -> None:
    # The same loop: the exact margins are the equilibrium's crossings, the linear margins
    # themselves (the saturation is never reached within the amplitude), with a delay too; the
    # dict is the CLI's `margins --exact` entry.
    for tau in (0.0, 0.1):
        loop = dfstab.Loop(([4.0], [1.0, 4.0, 3.0, 0.0]), dfstab.Saturation(limit=10.0), delay=tau)
        m = loop.margins(1.0, exact=True, t_end=600.0)
        lin, ex = m["linear"], m["exact"]
        assert ex["gain_up"]["result"] == "event"
        assert ex["gain_up"]["event"] == "crossing"
        assert ex["gain_up"]["value"] == lin["gain_up"]["factor"]
        assert ex["delay"]["event"] == "crossing"
        assert ex["delay"]["value"] == lin["delay_margin"]["Extra"]["delay"]
        assert ex["gain_down"]["result"] == "none_to_bound"
        assert m["time"] is None
    assert loop.margins(1.0)["exact"] is None
    with pytest.raises(ValueError, match="resolution"):
        loop.margins(1.0, exact=True, resolution=0.9)


def test_attractor_of_the_delayed_relay_is_periodic_with_the_closed_form_period() -> None:
    # Loop.attractor takes the delay (the CLI's `attractor --delay`): the settled orbit's period
    # is 2 ln(2 e^theta - 1), the exponents those of the return map with the history on 24 nodes;
    # a chain runs too (its exponent with the chain's exact monodromy).
    theta = 0.5
    loop = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Relay(), delay=theta)
    st = loop.attractor(time=40.0, transient=10.0, x0=[0.1])
    assert st.classification.kind == "periodic"
    assert st.settled.period == pytest.approx(2.0 * math.log(2.0 * math.exp(theta) - 1.0), rel=1e-9)
    assert st.lyapunov.history_nodes == 24
    assert st.lyapunov.tangent < 0.0
    with pytest.raises(ValueError, match="time"):
        loop.attractor(time=-1.0)
    chain = dfstab.Loop(([1.0], [1.0, 1.0, 0.0]), [dfstab.RateLimit(0.5), dfstab.Saturation(1.0)], gain=2.0)
    st = chain.attractor(time=300.0, transient=300.0, near_cycle=(4.7, 0.4356))
    assert st.classification.kind == "periodic"
    assert st.settled.period == pytest.approx(14.425742575, rel=1e-8)


def _exact_as_cli(ex: Any) -> Dict[str, Any]:
    """Python's exact curve (the library's ``ExactCurve`` record) in the layout of the CLI's JSON
    key ``exact`` (crates/dfstab-cli/src/commands/boundaries.rs: `exact_json`, scale beta_l)."""
    scale = math.radians(ex.beta_limit_deg)

    def point(p: Any) -> Dict[str, Any]:
        o = p.orbit
        d = {
            "gain": p.gain,
            "amplitude": None if p.sigma is None else p.sigma * scale,
            "sigma": p.sigma,
            "w": o.w,
            "period": o.period,
            "stability": o.stability,
            "spectral_radius": o.spectral_radius,
            "events": o.events,
        }
        if o.multiplier_accuracy is not None:
            d["multiplier_accuracy"] = o.multiplier_accuracy
        return d

    def bifurcation(b: Any) -> Dict[str, Any]:
        d = {
            "kind": b.kind,
            "gain": b.point.gain,
            "sigma": b.point.sigma,
            "w": b.point.orbit.w,
            "branch": b.branch,
            "gain_bracket": b.gain_bracket,
        }
        if b.point.orbit.multiplier_accuracy is not None:
            d["multiplier_accuracy"] = b.point.orbit.multiplier_accuracy
        return d

    return {
        "branches": [
            {
                "seed": {
                    "df_branch": b.seed.df_branch,
                    "gain": b.seed.a1,
                    "df_amplitude": b.seed.df_sigma * scale,
                    "df_sigma": b.seed.df_sigma,
                    "df_w": b.seed.df_w,
                },
                "end": plain(b.branch.end),
                "detail": b.branch.detail,
                "points": [point(p) for p in b.branch.points],
                "df_error": plain(b.df_error),
            }
            for b in ex.branches
        ],
        "bifurcations": [bifurcation(b) for b in ex.bifurcations],
        "failed_seeds": list(ex.failed_seeds),
    }


def test_exact_boundaries_with_a_delay_match_the_cli(cli: Callable[..., Any]) -> None:
    # Python's `boundaries(exact=True)` is the CLI's `boundaries --exact`, delay included: one
    # curve (a0 = 50, wn = 5, beta_l = 90, from its linear crossing at a1 = 9.96) up to a1 = 30
    # with a 10 ms delay, every number bit for bit (tol 0); about 5 s of CPU on each side. The
    # exact branches are the delayed loop's (each point with the multipliers' accuracy from the
    # refined history), and their `w` and stability are the branch's columns.
    args = ["--xi", "0.4", "--a0", "50", "--wn", "5", "--a1-max", "30"]
    want = cli("boundaries", *args, "--exact", "--delay", "0.01")["loops"][0]
    loop = dfstab.Loop.lester(a0=50, a1=35, wn=5, xi=0.4, delay=0.01)
    got = loop.boundaries(a1_max=30, exact=True)
    assert got.exact is not None and loop.boundaries(a1_max=30).exact is None
    mine = _exact_as_cli(got.exact)
    assert mine["branches"], want["exact"]
    assert not close(mine, want["exact"], tol=0.0)
    pts = [p for b in got.exact.branches for p in b.branch.points]
    assert pts and all(p.orbit.multiplier_accuracy is not None for p in pts)
    b0 = got.exact.branches[0].branch
    np.testing.assert_array_equal(b0.w, [p.orbit.w for p in b0.points])
    assert b0.stability == tuple(p.orbit.stability for p in b0.points)
    # The describing-function branches are unchanged by `exact`.
    assert not close(plain(got.branches), plain(loop.boundaries(a1_max=30).branches), tol=0.0)


def test_exact_boundaries_refuse_as_the_cli() -> None:
    # Not the paper's loop: refused naming the element, as `boundaries --exact --loop FILE`.
    with pytest.raises(ValueError, match="element"):
        dfstab.Loop(([1.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation(), gain=5.0).boundaries(gain=[5.0], exact=True)
    # An initial history: a periodic orbit does not depend on it.
    hist = dfstab.Loop.lester(delay=0.02, history=([-0.02, 0.0], [0.0, 0.01]))
    with pytest.raises(ValueError, match="history"):
        hist.boundaries(a1_max=12, exact=True)
    with pytest.raises(TypeError, match="exact"):
        dfstab.Loop.lester().boundaries(a1_max=12, exact="yes")
