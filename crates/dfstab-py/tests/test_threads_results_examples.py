"""The GIL is released (by wall time), results are plain objects (repr, to_dict), the stubs agree
with the module (mypy --strict, stubtest), plots return Axes, and both examples run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, List, Tuple

import numpy as np
import pytest

import dfstab

LOOP = dfstab.Loop.lester(a0=20, a1=35, wn=2, xi=0.4, beta_limit_deg=90)
REPEAT = 4


def _timed(f: Callable[[], Any]) -> Tuple[float, float]:
    t0 = time.perf_counter()
    for _ in range(REPEAT):
        f()
    return t0, time.perf_counter()


def test_two_threads_run_boundaries_concurrently() -> None:
    """Two threads call loop.boundaries at once. With the GIL held, the second call could only start
    when the first ended (the intervals would not overlap beyond a switch interval, 5 ms); released,
    they overlap for most of their length. Overlap is measured in wall time, so a loaded machine
    only stretches both intervals, it does not separate them."""
    call = lambda: LOOP.boundaries(a1_max=80)  # noqa: E731
    call()  # warm-up
    serial = _timed(call)
    spans: List[Tuple[float, float]] = []
    barrier = threading.Barrier(2)

    def worker() -> None:
        barrier.wait()
        spans.append(_timed(call))

    threads = [threading.Thread(target=worker) for _ in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - t0
    (a0, a1), (b0, b1) = spans
    overlap = min(a1, b1) - max(a0, b0)
    shorter = min(a1 - a0, b1 - b0)
    print(f"serial {REPEAT} calls: {serial[1] - serial[0]:.3f} s; two threads: {wall:.3f} s; overlap {overlap:.3f} s")
    assert overlap > 0.5 * shorter


def test_python_runs_while_a_long_call_is_in_rust() -> None:
    """A pure-Python counter thread keeps counting while the main thread is inside loop.boundaries
    and loop.verify (with the GIL held it would be frozen for the whole call)."""
    count = [0]
    stop = threading.Event()

    def counter() -> None:
        while not stop.is_set():
            count[0] += 1

    th = threading.Thread(target=counter)
    th.start()
    try:
        time.sleep(0.01)
        c0 = count[0]
        LOOP.boundaries(a1_max=80)
        LOOP.verify(a1=[35])
        c1 = count[0]
    finally:
        stop.set()
        th.join()
    assert c1 - c0 > 1000


def test_results_have_repr_and_to_dict() -> None:
    cycles = LOOP.limit_cycles()
    curves = LOOP.boundaries(a1=np.arange(1, 80))
    lin = dfstab.Loop.lester(a0=10, a1=5, wn=4).linear_stability()
    sim = LOOP.simulate(t_end=50, theta0_deg=5)
    orb = LOOP.orbit()
    rows = LOOP.verify(a1=[35])
    for r in [cycles, cycles[0], curves, curves.branches[0], lin, sim, orb, rows[0], dfstab.Vehicle.max_q()]:
        text = repr(r)
        assert text.startswith(type(r).__name__ + "(")
        d = r.to_dict()
        assert isinstance(d, dict)
        json.dumps(d)  # plain data only
    assert "LimitCycle(sigma=" in repr(cycles[0]) and "amplitude=" in repr(cycles[0])
    assert sim.to_dict()["t"][0] == 0.0 and len(sim.to_dict()["states"][0]) == 5
    assert orb.floquet.dtype == np.complex128 and orb.floquet.size == len(orb.multipliers)
    # Records are read-only, and numeric sequences are float arrays.
    with pytest.raises(AttributeError):
        cycles[0].w = 1.0  # type: ignore[misc]
    gains = dfstab.Loop.lester(a0=10, a1=5, wn=4).boundaries(a1_max=50).linear_gains
    assert isinstance(gains, np.ndarray) and gains.dtype == np.float64 and gains.size == 2
    assert gains.tolist() == [lo_hi for iv in lin.stable for lo_hi in iv]  # the same crossings
    # the state on the section, one value per state of the loop (the vehicle loop's five)
    assert isinstance(orb.state, np.ndarray) and orb.state.shape == (5,)
    assert repr(LOOP) == "Loop.lester(a0=20.0, a1=35.0, wn=2.0, xi=0.4, beta_limit_deg=90.0)"
    assert LOOP.to_dict()["gain_name"] == "a1"
    assert dfstab.Saturation(limit=2).to_dict()["element"] == {"kind": "saturation", "slope": 1.0, "breakpoint": 2}


def test_with_gain_is_the_same_loop_at_another_gain() -> None:
    a = LOOP.with_gain(12).limit_cycles()
    b = dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=90).limit_cycles()
    assert a == b and len(a) == 2
    assert LOOP.with_gain(12).gain == 12.0 and LOOP.gain == 35.0


def test_general_loop_simulation_and_orbit() -> None:
    loop = dfstab.Loop(([10.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation(limit=1))
    sim = loop.simulate(t_end=100, x0=[0.5, 0.0, 0.0])
    assert sim.outcome == "limit_cycle" and sim.states.shape[1] == 3 and sim.state_names == ("x0", "x1", "x2")
    assert sim.states.flags.c_contiguous and sim.signals["u"].max() <= 1.0 + 1e-12
    assert sim.amplitude == pytest.approx(loop.limit_cycles()[0].amplitude, rel=0.05)
    # A relay loop: no linearisation, but limit cycles and the time domain.
    relay = dfstab.Loop(([10.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Relay(level=1))
    c = relay.limit_cycles()
    assert c.linearly_stable is None and c[0].w == pytest.approx(np.sqrt(2), rel=1e-10)
    assert c[0].amplitude == pytest.approx(4 * 10 / (np.pi * 6), rel=1e-10)  # |G(j sqrt 2)| = 10/6


def test_engine_branches_and_vehicle() -> None:
    bs = dfstab.Engine(xi=0.4, wn=2, beta_limit_deg=90).branches(0.8, 2.0)
    assert bs and isinstance(bs[0]["n"], complex) and "branch" in bs[0]
    v = dfstab.Vehicle.max_q()
    assert v.name == "max-q"
    num, den = v.plant()
    assert len(den) >= 3 and all(np.isfinite(num))


def test_plots_return_axes(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import dfstab.plot

    curves = LOOP.boundaries(a1_max=80)
    ax1 = dfstab.plot.boundaries(curves)
    ax2 = dfstab.plot.nichols(LOOP)
    ax3 = dfstab.plot.inverse_df(dfstab.Engine(xi=0.4, wn=2))
    ax4 = dfstab.plot.inverse_df(dfstab.Saturation(limit=1))
    ax5 = dfstab.plot.nichols(dfstab.Loop(([10.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation()))
    for ax in (ax1, ax2, ax3, ax4, ax5):
        assert type(ax).__name__ == "Axes" and ax.lines
    ax1.figure.savefig(tmp_path / "b.png")
    # Issue 25: the gain axis has its unit and the legend says what solid and dashed mean.
    assert ax1.get_xlabel() == "a1 (s)" and "beta_l = 90 deg" in ax1.get_ylabel()
    keys = [t.get_text() for t in ax1.get_legend().get_texts()]
    assert "stable cycle" in keys and "unstable cycle" in keys, keys
    assert ("linear crossing" in keys) == bool(curves.linear_gains), keys
    styles = {h.get_linestyle() for h in ax1.get_legend().legend_handles}
    assert {"-", "--"} <= styles, styles
    general = dfstab.Loop(([10.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation()).boundaries(gain=[5.0])
    ax6 = dfstab.plot.boundaries(general)
    assert ax6.get_xlabel().endswith("(loop gain)") and ax6.get_ylabel() == "amplitude (input units)"


def _run(args: List[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, env=env, check=False)


@pytest.mark.parametrize("name", ["worked_example.py", "your_own_loop.py"])
def test_examples_run(root: Path, tmp_path: Path, name: str) -> None:
    p = _run([sys.executable, str(root / "examples" / "python" / name), str(tmp_path)], tmp_path)
    assert p.returncode == 0, p.stderr
    assert list(tmp_path.glob("*.png"))


def test_stubs_agree_with_the_module_mypy_strict(root: Path, tmp_path: Path) -> None:
    files = [str(root / "examples" / "python" / f) for f in ("worked_example.py", "your_own_loop.py")]
    for args in (["-p", "dfstab"], files):
        p = _run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", *args], tmp_path)
        assert p.returncode == 0, p.stdout + p.stderr


def test_native_stub_agrees_with_the_native_module_stubtest(tmp_path: Path) -> None:
    p = _run([sys.executable, "-m", "mypy.stubtest", "dfstab._dfstab"], tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr


def test_report_writes_the_cli_report_in_process(cli: Any, root: Path, tmp_path: Path) -> None:
    # dfstab.report runs the CLI's report writer (dfstab-report) in-process: the same files as
    # `dfstab report`, results.json byte for byte, with no binary anywhere.
    old = os.environ.pop("DFSTAB_BIN", None)
    try:
        index = dfstab.report(tmp_path / "report")
    finally:
        if old is not None:
            os.environ["DFSTAB_BIN"] = old
    out = tmp_path / "report"
    assert index == out / "index.html" and index.is_file()
    exe = os.environ.get("DFSTAB_BIN") or str(root / "target" / "release" / "dfstab")
    p = _run([exe, "report", "--quiet", "--out", str(tmp_path / "cli")], tmp_path)
    assert p.returncode == 0, p.stderr
    mine = sorted(f.name for f in out.iterdir())
    assert mine == sorted(f.name for f in (tmp_path / "cli").iterdir())
    for name in ("results.json", "checkpoints.csv", "fig10a.csv", "fig10a.svg", "index.html"):
        assert (out / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # A folder holding other files is refused, before any work, and left as it was.
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not a report file"):
        dfstab.report(other)
    assert [f.name for f in other.iterdir()] == ["notes.txt"]
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


def test_loop_report_is_the_cli_loop_report(root: Path, tmp_path: Path) -> None:
    f = tmp_path / "sat.toml"
    f.write_text('[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = "saturation"\nlimit = 1.0\n')
    index = dfstab.Loop.from_toml(f).report(tmp_path / "mine")
    assert index == tmp_path / "mine" / "index.html" and index.is_file()
    exe = os.environ.get("DFSTAB_BIN") or str(root / "target" / "release" / "dfstab")
    p = _run([exe, "report", "--quiet", "--loop", str(f), "--out", str(tmp_path / "cli")], tmp_path)
    assert p.returncode == 0, p.stderr
    for name in ("results.json", "loopcycles.csv", "loopsim.svg", "index.html"):
        assert (tmp_path / "mine" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
