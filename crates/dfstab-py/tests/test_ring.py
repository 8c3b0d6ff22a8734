"""Rings of several nonlinear blocks from Python (issue 24 item 2): a ring loop file's limit
cycles through the ring's harmonic balance, with every element's amplitude, equal to the CLI's;
bad rings refused with a ``ValueError`` naming the block, as the CLI's corpus
(crates/dfstab-cli/tests/bad_input/ring.rs)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

import pytest

import dfstab

RING = (
    "[ring]\ngain = 10.0\n"
    '[[block]]\nkind = "saturation"\nlimit = 1.0\n'
    '[[block]]\nkind = "linear"\nnum = [1.0]\nden = [1.0, 1.0]\n'
    '[[block]]\nkind = "saturation"\nlimit = 0.5\n'
    '[[block]]\nkind = "linear"\nnum = [1.0]\nden = [1.0, 2.0, 0.0]\n'
)


def test_a_ring_files_limit_cycles(tmp_path: Path, cli: Callable[..., Any]) -> None:
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    got = dfstab.Loop.from_toml(f).limit_cycles()
    assert len(got) == 1
    c = got[0]
    assert abs(c.w - math.sqrt(2.0)) < 1e-9
    assert c.stability == "stable"
    assert len(c.amplitudes) == 2 and c.amplitudes[0] == c.amplitude
    want = cli("limit-cycles", "--loop", str(f))["loops"][0]["cases"][0]["limit_cycles"][0]
    assert list(c.amplitudes) == want["amplitudes"]
    assert c.amplitude == want["amplitude"] and c.w == want["w"]


@pytest.mark.parametrize(
    "old,new,needle",
    [
        ('kind = "saturation"\nlimit = 0.5', 'kind = "spring"\nlimit = 0.5', r"block\[2\]"),
        ("limit = 0.5", "limit = -0.5", r"block\[2\]\.limit"),
        ("num = [1.0]\nden = [1.0, 1.0]", "num = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]", r"block\[1\]\.num"),
    ],
)
def test_bad_rings_are_refused_naming_the_block(tmp_path: Path, old: str, new: str, needle: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(RING.replace(old, new))
    with pytest.raises(ValueError, match=needle):
        dfstab.Loop.from_toml(f)


def test_a_ring_without_a_nonlinear_block(tmp_path: Path) -> None:
    f = tmp_path / "lin.toml"
    f.write_text('[[block]]\nkind = "linear"\nnum = [1.0]\nden = [1.0, 1.0]\n')
    with pytest.raises(ValueError, match="nonlinear block"):
        dfstab.Loop.from_toml(f)


def test_a_delayed_ring_simulates_as_the_cli_and_a_bad_delay_names_the_key(
    tmp_path: Path, cli: Callable[..., Any]
) -> None:
    # A ring runs as its chain, and a delayed chain has its own driver (tests/time_delay_chain.rs):
    # the delayed ring's run equals the CLI's to the bit; a negative delay is refused naming `delay`.
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    loop = dfstab.Loop.from_toml(f)
    r = loop.with_delay(0.5).simulate(10.0)
    want = cli("simulate", "--loop", str(f), "--delay", "0.5", "--t-end", "10")["loops"][0]["runs"][0]["result"]
    got = r.result
    assert got.outcome == want["outcome"] and got.peak == want["peak"] and got.bias == want["bias"]
    assert got.steps == want["steps"] and got.steps > 0 and got.t_final == 10.0
    with pytest.raises(ValueError, match="delay"):
        loop.with_delay(-0.5)


def test_a_rings_exact_orbit_and_verify(tmp_path: Path) -> None:
    # The ring's exact orbit (its chain's driver and monodromy): the long run's cycle
    # (A = 1.623660, w = 1.433353, multiplier 0.0845; tests/chain_orbit.rs), both places'
    # amplitudes; verify checks the harmonic-balance cycle (A 1.65975, w 1.41421) against the
    # run and the exact orbit.
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    loop = dfstab.Loop.from_toml(f)
    o = loop.orbit()
    assert o.stability == "stable"
    assert abs(o.amplitude - 1.623660) < 1e-5 and abs(o.w - 1.433353) < 1e-5
    assert len(o.amplitudes) == 2
    rows = loop.verify()
    assert len(rows) == 1
    r = rows[0].to_dict()
    assert r["verdict"] == "confirmed"
    assert abs(r["orbit"]["amplitude"] - 1.623660) < 1e-5


def test_a_rings_run_equals_the_clis(tmp_path: Path, cli: Callable[..., Any]) -> None:
    # The ring's time domain (its chain closed by the last link): the run settles on the
    # ring's cycle, the same numbers as the CLI's simulate.
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    got = dfstab.Loop.ring(_blocks(), gain=10.0).simulate(t_end=200.0)
    want = cli("simulate", "--loop", str(f), "--t-end", "200")["loops"][0]["runs"][0]["result"]
    assert got.outcome == want["outcome"] == "limit_cycle"
    assert abs(got.amplitude / want["amplitude"] - 1.0) < 1e-12
    assert abs(got.amplitude / 1.6597483 - 1.0) < 0.05


def _blocks() -> list[Any]:
    return [
        dfstab.Saturation(limit=1.0),
        dfstab.Linear([1.0], [1.0, 1.0]),
        dfstab.Saturation(limit=0.5),
        dfstab.Linear([1.0], [1.0, 2.0, 0.0]),
    ]


def test_loop_ring_is_the_ring_file(tmp_path: Path) -> None:
    # Loop.ring builds the loop file's ring: the same cycles, bit for bit.
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    a = dfstab.Loop.ring(_blocks(), gain=10.0).limit_cycles()
    b = dfstab.Loop.from_toml(f).limit_cycles()
    assert len(a) == len(b) == 1
    assert a[0].amplitude == b[0].amplitude and a[0].w == b[0].w
    assert list(a[0].amplitudes) == list(b[0].amplitudes)
    assert a[0].stability == "stable"


def test_linear_blocks_by_state_space_and_python_control() -> None:
    # 1/(s+1) as (A, B, C, D) and as a python-control system: the same cycle (w = sqrt 2).
    control = pytest.importorskip("control")
    base = dfstab.Loop.ring(_blocks(), gain=10.0).limit_cycles()[0]
    for first in (dfstab.Linear([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), control.tf([1.0], [1.0, 1.0])):
        blocks = _blocks()
        blocks[1] = first
        c = dfstab.Loop.ring(blocks, gain=10.0).limit_cycles()[0]
        assert abs(c.w - math.sqrt(2.0)) < 1e-9
        assert abs(c.amplitude - base.amplitude) < 1e-9 * base.amplitude


def test_ring_boundaries_equal_the_clis(tmp_path: Path, cli: Callable[..., Any]) -> None:
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    got = dfstab.Loop.ring(_blocks(), gain=10.0).boundaries(a1_max=30.0)
    want = cli("boundaries", "--loop", str(f), "--a1-max", "30")["loops"][0]
    pts = [p for b in want["branches"] for p in b["points"]]
    mine = [p for b in got.branches for p in b.points]
    assert len(mine) == len(pts) > 10
    assert got.unsettled == want["unsettled"] == 0
    for p, q in zip(mine, pts):
        assert p.a1 == q["gain"] and p.sigma == q["amplitude"] and p.w == q["w"]
        # Stable all along but at the linear crossing (both saturations linear: neutral).
        linear = p.sigma <= 1.0 and p.sigma / math.sqrt(3.0) <= 0.5
        assert p.stability == q["stability"] == ("indeterminate" if linear else "stable")
        # Every place's input amplitude, as the CLI gives it.
        assert len(p.amplitudes) == 2 and list(p.amplitudes) == q["amplitudes"]
        assert p.amplitudes[0] == p.sigma


@pytest.mark.parametrize(
    "blocks,error,needle",
    [
        ([dfstab.Linear([1.0], [1.0, 1.0])], ValueError, "nonlinear block"),
        (
            [dfstab.Saturation(limit=1.0), dfstab.Linear([1.0, 0.0, 0.0], [1.0, 1.0])],
            ValueError,
            r"block\[1\]\.num",
        ),
        ([dfstab.Saturation(limit=1.0), "1/(s+1)"], TypeError, r"block\[1\]"),
        ([], ValueError, "nonlinear block"),
    ],
)
def test_bad_ring_blocks_are_refused_naming_the_entry(blocks: list[Any], error: type, needle: str) -> None:
    with pytest.raises(error, match=needle):
        dfstab.Loop.ring(blocks, gain=10.0)


def test_a_rings_continued_orbits_carry_every_elements_amplitude() -> None:
    # The ring at gain 10 (its equilibrium unstable above the Hopf point at 6; the warm-up run
    # from 0.2 in the first state settles on the stable orbit, A = 1.623660), continued over
    # 9.9:10.1: every point's `amplitudes` has both saturations' input amplitudes, the first
    # the orbit's own (the CLI's orbit --continue).
    c = dfstab.Loop.ring(_blocks(), gain=10.0).continue_orbit(9.9, 10.1)
    points = [p for b in c.branches for p in b.points]
    assert points
    for p in points:
        a = list(p.amplitudes)
        assert len(a) == 2
        assert abs(a[0] - p.orbit.amplitude) < 1e-9 * p.orbit.amplitude
        assert a[1] > 0.0
