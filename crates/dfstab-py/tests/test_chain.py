"""Chains of elements from Python (issue 24 item 1): ``Loop(plant, [RateLimit(1), Saturation(1)])``.
A list of one element is that element (same results, bit for bit); a longer chain's linear
stability closes the loop through the product of its stages' linearisations; a chain simulates
(the library's chain time domain); a chain's exact periodic orbit (the chain's driver, a saltation
matrix at every stage's event) is the CLI's, with every element's amplitude; a chain with a delay
simulates and has its exact orbit (the delayed chain's time domain, the delay before the first
stage); bad chains and the analyses that do not take a longer chain yet are refused with a
``ValueError`` naming ``nonlinearity``."""

from __future__ import annotations

import math
from typing import Any, Callable
from pathlib import Path

import pytest

import dfstab

PLANT = ([1.0], [1.0, 1.0, 0.0])  # 1/(s (s + 1))
PLANT3 = ([1.0], [1.0, 3.0, 2.0, 0.0])  # 1/(s (s + 1) (s + 2))


def test_a_list_of_one_is_the_element() -> None:
    one = dfstab.Loop(PLANT3, dfstab.Saturation(limit=1.0), gain=8.0)
    chain = dfstab.Loop(PLANT3, [dfstab.Saturation(limit=1.0)], gain=8.0)
    assert one.element == chain.element
    a, b = one.limit_cycles().to_dict(), chain.limit_cycles().to_dict()
    assert a == b


def test_a_chains_linear_stability_is_rouths() -> None:
    # rate limit > saturation of slope 2 around K/(s (s + 1) (s + 2)): s^3 + 3 s^2 + 2 s + 2 K is
    # stable iff 3 * 2 > 2 K, K < 3, the roots crossing at w = sqrt(2).
    loop = dfstab.Loop(PLANT3, [dfstab.RateLimit(1.0), dfstab.Saturation(limit=1.0, slope=2.0)], gain=1.0)
    assert [e["kind"] for e in loop.element] == ["rate-limit", "static"]
    g = loop.linear_stability().to_dict()
    assert len(g["stable"]) == 1
    assert abs(g["stable"][0][1] - 3.0) < 1e-9
    assert abs(g["crossings"][0]["a1"] - 3.0) < 1e-9
    assert abs(g["crossings"][0]["w"] - math.sqrt(2.0)) < 1e-9


def test_bad_chains_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="nonlinearity"):
        dfstab.Loop(PLANT, [])
    with pytest.raises(TypeError, match=r"nonlinearity\[1\]"):
        dfstab.Loop(PLANT, [dfstab.RateLimit(1.0), "saturation"])  # type: ignore[list-item]
    loop = dfstab.Loop(PLANT, [dfstab.RateLimit(1.0), dfstab.Saturation(limit=1.0)], gain=2.0)
    # Harmonic balance runs the chain's time domain: what that does not take is named by stage.
    with pytest.raises(ValueError, match=r"nonlinearity\[0\]"):
        dfstab.Loop(PLANT, [dfstab.Sine(), dfstab.Saturation(limit=1.0)], gain=2.0).limit_cycles()
    with pytest.raises(ValueError, match="delay"):
        loop.with_delay(-0.5)
    # What the chain's time domain does not take yet is named by its stage.
    with pytest.raises(ValueError, match=r"nonlinearity\[0\]"):
        dfstab.Loop(PLANT, [dfstab.Sine(), dfstab.Saturation(limit=1.0)], gain=2.0).simulate(10.0)


def test_a_chain_simulates_and_a_far_rate_limit_leaves_the_saturations_cycle() -> None:
    # A rate limit far above any reachable rate before a unit saturation around
    # 10/(s (s + 1) (s + 2)): the saturation's stable cycle near w = sqrt(2) (the library's test,
    # tests/chain_time.rs, holds the runs to 1e-9 from the same full state; here the limiter
    # starts at rest and catches its input within 1e-6 s).
    one = dfstab.Loop(PLANT3, dfstab.Saturation(limit=1.0), gain=10.0)
    chain = dfstab.Loop(PLANT3, [dfstab.RateLimit(1e6), dfstab.Saturation(limit=1.0)], gain=10.0)
    a = one.simulate(200.0, x0=[0.2, 0.0, 0.0], sample_dt=None)
    b = chain.simulate(200.0, x0=[0.2, 0.0, 0.0])
    assert a.outcome == b.outcome == "limit_cycle"
    assert abs(a.amplitude - b.amplitude) < 1e-8 * a.amplitude
    assert abs(a.w - b.w) < 1e-8 * a.w
    assert b.state_names == ("x0", "x1", "x2", "u0")
    assert b.states.shape[1] == 4
    assert set(b.signals) == {"e", "u"}


def test_vehicle_actuator_limits_from_a_loop_file(tmp_path: Path) -> None:
    # `[autopilot] command_limit_deg` and `[engine] rate_limit_deg_s` build the chain saturation of
    # beta_c > rate limit > engine, in signal order; bad values are refused naming the key, as
    # the CLI refuses them (crates/dfstab-cli/tests/bad_input/chain.rs).
    head = '[vehicle]\npreset = "max-q"\n[autopilot]\na0 = 20.0\na1 = 12.0\n'
    good = tmp_path / "good.toml"
    good.write_text(head + "command_limit_deg = 10.0\n[engine]\nxi = 0.4\nwn = 3.0\nrate_limit_deg_s = 30.0\n")
    loop = dfstab.Loop.from_toml(good)
    kinds = [e["kind"] for e in loop.element]
    assert kinds == ["static", "rate-limit", "engine"], loop.element
    for body, key in [
        ("[engine]\nxi = 0.4\nwn = 3.0\nrate_limit_deg_s = -30.0\n", "rate_limit_deg_s"),
        ("command_limit_deg = 0.0\n[engine]\nxi = 0.4\nwn = 3.0\n", "command_limit_deg"),
    ]:
        bad = tmp_path / f"{key}.toml"
        bad.write_text(head + body)
        with pytest.raises(ValueError, match=key):
            dfstab.Loop.from_toml(bad)


def test_a_chains_limit_cycles_are_the_librarys() -> None:
    # Rate limit 0.5 then saturation 1 before 2/(s (s + 1)): the unstable cycle (the basin's
    # threshold) and the stable one of the library's test (crates/dfstab/tests/chain_balance.rs),
    # with every element's input amplitude.
    loop = dfstab.Loop(PLANT, [dfstab.RateLimit(0.5), dfstab.Saturation(limit=1.0)], gain=2.0)
    case = loop.limit_cycles()
    cycles = list(case)
    assert [c.stability for c in cycles] == ["unstable", "stable"]
    assert abs(cycles[0].amplitude - 1.6099457599) < 1e-8
    assert abs(cycles[1].w - 0.3979981208) < 1e-8
    for c in cycles:
        assert len(c.amplitudes) == 2
        assert abs(c.amplitudes[0] - c.amplitude) < 1e-9 * c.amplitude
        assert c.amplitudes[1] < c.amplitudes[0]
        assert c.branch == "chain"
    b = loop.boundaries(gain=[4.0])
    assert len(b.branches) >= 1
    # The chain settles at every node of its table (tests/chain_balance_unsettled.rs counts a
    # chain that does not).
    assert b.unsettled == 0
    # Every boundary point carries every element's amplitude (the chain's steady state there).
    for p in (p for br in b.branches for p in br.points):
        assert len(p.amplitudes) == 2
        assert abs(p.amplitudes[0] - p.sigma) < 1e-9 * p.sigma
    # One element: its one amplitude.
    one = dfstab.Loop(PLANT3, dfstab.Saturation(limit=1.0), gain=8.0).boundaries(gain=[10.0])
    pts = [p for br in one.branches for p in br.points]
    assert pts and one.unsettled == 0
    for p in pts:
        assert list(p.amplitudes) == [p.sigma * one.scale]


def test_a_chains_exact_orbit_is_the_clis(tmp_path: Path, cli: Callable[..., Any]) -> None:
    # Rate limit 0.5 then saturation 1 before 2/(s (s + 1)): from e(0) = 2.5 the run settles on
    # the stable orbit (A = 4.707521, w = 0.435554, multiplier 0.5423; tests/chain_orbit.rs).
    loop = dfstab.Loop(PLANT, [dfstab.RateLimit(0.5), dfstab.Saturation(limit=1.0)], gain=2.0)
    o = loop.orbit(300.0, x0=[-2.5, 0.0])
    assert o.stability == "stable"
    assert abs(o.amplitude - 4.707521) < 1e-5
    assert abs(o.w - 0.435554) < 1e-5
    assert abs(o.spectral_radius - 0.5423) < 1e-3
    assert len(o.amplitudes) == 2 and abs(o.amplitudes[0] - o.amplitude) < 1e-9 * o.amplitude
    f = tmp_path / "chain.toml"
    f.write_text(
        '[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ngain = 2.0\n'
        '[[nonlinearity]]\nkind = "rate-limit"\nrate = 0.5\n'
        '[[nonlinearity]]\nkind = "saturation"\nlimit = 1.0\n'
    )
    want = cli("orbit", "--loop", str(f), "--x0=-2.5,0")["loops"][0]["orbits"][0]
    assert o.amplitude == want["amplitude"] and o.w == want["w"]
    assert list(o.amplitudes) == want["amplitudes"]


def test_a_chains_unsettled_nodes_are_counted(tmp_path: Path) -> None:
    # A dead zone (half-width 1), the undamped block 1/(s^2 + 1), a saturation: past the dead
    # zone the block's free oscillation never dies, so the nodes with amplitude > 1 have no
    # periodic steady state of the input's period (tests/chain_balance_unsettled.rs counts them
    # one by one); below it the block stays at rest.
    f = tmp_path / "undamped.toml"
    f.write_text(
        '[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ngain = 2.0\n'
        '[[nonlinearity]]\nkind = "dead-zone"\nlimit = 1.0\n'
        '[[nonlinearity]]\nkind = "linear"\nnum = [1.0]\nden = [1.0, 0.0, 1.0]\n'
        '[[nonlinearity]]\nkind = "saturation"\nlimit = 1.0\n'
    )
    amps = [0.1, 0.4, 1.6, 4.0]
    case = dfstab.Loop.from_toml(f).limit_cycles(amplitude=amps, w=[0.3, 0.95, 3.0])
    assert case.unsettled == 2 * 3
    # A single element and a chain that settles everywhere: none.
    assert dfstab.Loop(PLANT, dfstab.Saturation(limit=1.0), gain=2.0).limit_cycles().unsettled == 0
    ok = dfstab.Loop(PLANT, [dfstab.RateLimit(0.5), dfstab.Saturation(limit=1.0)], gain=2.0)
    assert ok.limit_cycles(amplitude=amps, w=[0.3, 0.95, 3.0]).unsettled == 0


def test_a_delayed_chain_with_a_far_rate_limit_is_the_delayed_saturation() -> None:
    # 2 e^{-0.8 s}/(s (s + 1)) with a unit saturation, alone and behind a rate limit of 1e6 that
    # the loop never reaches: the same delayed cycle by runs and by exact orbits (the library's
    # test, crates/dfstab/tests/time_delay_chain.rs, holds them to 1e-9 from the same state).
    one = dfstab.Loop(PLANT, dfstab.Saturation(limit=1.0), gain=2.0, delay=0.8)
    chain = dfstab.Loop(PLANT, [dfstab.RateLimit(1e6), dfstab.Saturation(limit=1.0)], gain=2.0, delay=0.8)
    a = one.simulate(200.0, x0=[0.5, 0.0])
    b = chain.simulate(200.0, x0=[0.5, 0.0])
    assert a.outcome == b.outcome == "limit_cycle"
    assert abs(a.amplitude - b.amplitude) < 1e-8 * a.amplitude
    assert abs(a.w - b.w) < 1e-8 * a.w
    oa, ob = one.orbit(60.0, x0=[0.5, 0.0]), chain.orbit(60.0, x0=[0.5, 0.0])
    assert abs(oa.period - ob.period) < 1e-8 * oa.period
    assert ob.multiplier_accuracy is not None and ob.multiplier_accuracy < 1e-3
    assert len(ob.amplitudes) == 2
