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


def test_what_does_not_take_a_ring_names_the_block(tmp_path: Path) -> None:
    f = tmp_path / "ring.toml"
    f.write_text(RING)
    loop = dfstab.Loop.from_toml(f)
    with pytest.raises(ValueError, match="block"):
        loop.simulate()
