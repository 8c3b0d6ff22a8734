"""Shared fixtures: the CLI binary (for the Python-vs-CLI comparisons) and the repository root."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, Callable, List

import pytest

ROOT = Path(__file__).resolve().parents[3]


def _cli_path() -> Path:
    env = os.environ.get("DFSTAB_BIN")
    if env:
        return Path(env)
    return ROOT / "target" / "release" / "dfstab"


@pytest.fixture(scope="session")
def cli() -> Callable[..., Any]:
    """Runs `dfstab ARGS --format json` and returns the parsed JSON. The binary must exist (built by
    `cargo test --workspace --release` or `cargo build --release -p dfstab-cli`): a missing binary is
    a failure, not a skip, so that the comparisons never pass silently."""
    exe = _cli_path()
    if not exe.is_file():
        pytest.fail(f"the dfstab CLI is needed at {exe} (cargo build --release -p dfstab-cli) or DFSTAB_BIN")

    def run(*args: str) -> Any:
        p = subprocess.run([str(exe), *args, "--format", "json"], capture_output=True, text=True, check=False)
        if p.returncode != 0:
            raise RuntimeError(p.stderr.strip())
        return json.loads(p.stdout)

    return run


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def close(a: Any, b: Any, tol: float = 1e-12, path: str = "") -> List[str]:
    """Differences between two JSON-like values beyond `tol` (relative, absolute near zero)."""
    out: List[str] = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in set(a) | set(b):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: missing on one side")
            else:
                out += close(a[k], b[k], tol, f"{path}.{k}")
    elif isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return [f"{path}: lengths {len(a)} != {len(b)}"]
        for i, (x, y) in enumerate(zip(a, b)):
            out += close(x, y, tol, f"{path}[{i}]")
    elif isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        if a != b:
            out.append(f"{path}: {a!r} != {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if abs(a - b) > tol * max(1.0, abs(a), abs(b)):
            out.append(f"{path}: {a!r} != {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} != {b!r}")
    return out
