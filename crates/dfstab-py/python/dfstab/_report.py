"""The paper's report written in-process (:func:`report`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Union

from . import _dfstab
from ._checks import _flag, _real
from ._vehicle import Vehicle


def report(
    out: Union[str, os.PathLike[str]] = "report/",
    *,
    beta_limit_deg: float = 90.0,
    exact: bool = False,
    vehicle: Optional[Vehicle] = None,
) -> Path:
    """The paper's report, the same files as ``dfstab report --out DIR`` (every figure as SVG, PNG
    and CSV, ``results.json``, ``checkpoints.csv`` and ``index.html``; with ``exact``, the exact
    figures 12-13 and ``verdict_errors.csv`` as ``--exact``), written in-process by the report
    writer the CLI uses (no ``dfstab`` binary is needed), into a staging folder beside ``out``
    that replaces it whole once complete: a folder holding other files is refused
    (``ValueError``), and ``Ctrl-C`` leaves ``out`` as it was. Returns the path of
    ``index.html``."""
    if vehicle is not None and not isinstance(vehicle, Vehicle):
        raise TypeError(f"invalid parameter `vehicle`: a {type(vehicle).__name__}; must be a dfstab.Vehicle")
    v = None if vehicle is None else vehicle._json()
    return Path(_dfstab.report(os.fspath(out), _real("beta_limit_deg", beta_limit_deg), _flag("exact", exact), v))
