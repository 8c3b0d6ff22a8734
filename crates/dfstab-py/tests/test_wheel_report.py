"""The report from a wheel-only install (issue 21): a fresh virtual environment with only the wheel
(and numpy, its one dependency) installed, no `dfstab` on PATH, the working directory outside the
repository: `dfstab.report(out)` and a loop's report write every file in-process.

The wheel is `$DFSTAB_WHEEL`, else the newest `target/wheels/dfstab-*.whl` of the repository (the
one `scripts/test-all.sh` builds and installs); a missing wheel is a failure, not a skip."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

SCRIPT = """
import json, os, shutil, sys
from pathlib import Path
import dfstab
assert shutil.which("dfstab") is None, shutil.which("dfstab")
assert "DFSTAB_BIN" not in os.environ
out = Path("paper-report")
index = dfstab.report(out)
loop = dfstab.Loop(([1.0], [1.0, 3.0, 2.0, 0.0]), dfstab.Saturation(limit=1.0), gain=12.0)
lindex = loop.report("loop-report")
print(json.dumps({
    "index": str(index),
    "files": sorted(p.name for p in out.iterdir()),
    "loop_index": str(lindex),
    "loop_files": sorted(p.name for p in Path("loop-report").iterdir()),
    "module": dfstab.__file__,
}))
"""


def _wheel(root: Path) -> Path:
    env = os.environ.get("DFSTAB_WHEEL")
    if env:
        return Path(env)
    wheels = sorted((root / "target" / "wheels").glob("dfstab-*.whl"), key=lambda p: p.stat().st_mtime)
    if not wheels:
        pytest.fail(f"no wheel in {root / 'target' / 'wheels'} (maturin build --release, or DFSTAB_WHEEL)")
    return wheels[-1]


def test_report_from_a_wheel_only_install(root: Path, tmp_path: Path) -> None:
    wheel = _wheel(root)
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True, clear=True).create(env_dir)
    py = env_dir / "bin" / "python"
    pip = subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(wheel)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert pip.returncode == 0, pip.stdout + pip.stderr
    work = tmp_path / "work"
    work.mkdir()
    assert root not in work.parents
    # PATH holds the new environment's bin and the system's, with no dfstab anywhere on it.
    path = os.pathsep.join([str(env_dir / "bin"), "/usr/bin", "/bin"])
    env = {k: v for k, v in os.environ.items() if k not in ("DFSTAB_BIN", "PYTHONPATH", "VIRTUAL_ENV")}
    env.update(PATH=path, MPLBACKEND="Agg")
    p = subprocess.run([str(py), "-c", SCRIPT], cwd=work, env=env, capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stdout + p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    # The installed package, not the sources, was imported.
    assert str(env_dir) in got["module"], got["module"]
    files = set(got["files"])
    assert {"index.html", "results.json", "checkpoints.csv"} <= files
    for fig in ("fig04a", "fig05a", "fig08a", "fig09", "fig10a", "fig11", "fig12a", "fig13e", "dferror"):
        assert {f"{fig}.svg", f"{fig}.png", f"{fig}.csv"} <= files, fig
    assert Path(work / got["index"]).is_file()
    results = json.loads((work / "paper-report" / "results.json").read_text())
    assert len(results["figures"]) * 3 + 3 == len(files), sorted(files)
    assert all(c["status"] in ("pass", "fail", "pending") for c in results["checks"])
    loop_files = set(got["loop_files"])
    assert {"index.html", "results.json", "loopcycles.svg", "loopsim.png", "looprl.csv"} <= loop_files
    # Nothing is left beside the reports (no staging folders).
    assert sorted(p.name for p in work.iterdir()) == ["loop-report", "paper-report"]
    assert sys.executable != str(py)
