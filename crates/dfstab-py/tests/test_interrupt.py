"""Ctrl-C in Python (issue 22 item 11): a SIGINT sent while a long call runs raises
``KeyboardInterrupt`` within a second, with no ``PanicException``. Before, ``limit_cycles`` on a
fine grid raised it only after 81 s (when done), and ``Loop.simulate`` finished and then raised
``PanicException: Failed to access NumPy array API capsule``, which ``except Exception`` cannot
catch.

Each case runs in a child interpreter (so that a failure cannot leave this one interrupted or
hung): a thread of the child sends SIGINT to the child 0.5 s into the call, and the child reports
what was raised and how long after the signal."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any, Dict

import pytest

CHILD = r"""
import json, os, signal, sys, threading, time
import numpy as np
import dfstab

call = {
    # Every branch of the engine on a 300 x 300 grid: minutes of work.
    # (force=True: past the work limit on every-branch scans, which refuses it at once.)
    "limit_cycles": lambda: dfstab.Loop.lester().limit_cycles(
        True, amplitude=np.geomspace(0.01, 5, 300), w=np.geomspace(0.05, 20, 300), force=True
    ),
    # 3e5 s of the paper's loop with a history every 0.05 s: several seconds.
    "simulate": lambda: dfstab.Loop.lester().simulate(t_end=3e5, sample_dt=0.05),
    # A general loop's run, for the integrator of the time domain.
    "simulate_general": lambda: dfstab.Loop(
        ([1.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation(limit=1.0), gain=8.0
    ).simulate(t_end=3e5, sample_dt=0.05, force=True),
}[sys.argv[1]]
sent = []

def interrupt():
    time.sleep(0.5)
    sent.append(time.monotonic())
    os.kill(os.getpid(), signal.SIGINT)

threading.Thread(target=interrupt, daemon=True).start()
start = time.monotonic()
try:
    call()
    out = {"raised": None}
except BaseException as e:  # the point is to see which
    out = {"raised": type(e).__name__}
end = time.monotonic()
out["after_signal_s"] = end - sent[0] if sent else None
out["total_s"] = end - start
print(json.dumps(out))
"""


def run_child(case: str) -> Dict[str, Any]:
    p = subprocess.run([sys.executable, "-c", CHILD, case], capture_output=True, text=True, timeout=600, check=False)
    assert "PanicException" not in p.stderr, p.stderr
    assert p.returncode == 0, p.stderr
    out: Dict[str, Any] = json.loads(p.stdout.strip().splitlines()[-1])
    return out


@pytest.mark.parametrize("case", ["limit_cycles", "simulate", "simulate_general"])
def test_sigint_raises_keyboard_interrupt_within_a_second(case: str) -> None:
    out = run_child(case)
    assert out["raised"] == "KeyboardInterrupt", out
    assert out["after_signal_s"] is not None and out["after_signal_s"] < 1.0, out
