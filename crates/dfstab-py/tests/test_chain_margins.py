"""Margins of a chain loop from Python (issue 24 with issue 23): ``Loop.margins()`` on a rate
limit then a saturation before ``2/(s (s + 1))`` is the CLI's ``margins --loop`` JSON to the last
bit (the describing-function margins through the chain's own harmonic balance; the time-domain
and exact ones, and the refusal of their delay margins naming ``delay``, are the library's,
crates/dfstab/tests/margins_chain.rs)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import dfstab

from conftest import close

CHAIN = """[linear]
num = [2.0]
den = [1.0, 1.0, 0.0]
[[nonlinearity]]
kind = "rate-limit"
rate = 0.5
[[nonlinearity]]
kind = "saturation"
limit = 1.0
"""


def test_a_chains_margins_are_the_clis(cli: Callable[..., Any], tmp_path: Path) -> None:
    f = tmp_path / "chain.toml"
    f.write_text(CHAIN)
    py = dfstab.Loop.from_toml(f).margins()
    out = cli("margins", "--loop", str(f))
    assert close(py, out["loops"][0]["margins"][0], tol=0.0) == []
    # No linear gain margin (stable at every factor); harmonic balance's cycle reaches the
    # amplitude 1 at about +2.46 dB (the saddle of the chain's harmonic balance shrinking).
    assert py["linear"]["gain_up"] is None
    up = py["describing_function"]["gain_up"]
    assert abs(up["db"] - 2.4613) < 1e-3 and up["sigma"] == 1.0

