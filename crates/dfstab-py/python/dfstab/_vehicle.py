"""The launch vehicle's rigid-body coefficients (:class:`Vehicle`) and the base of the input
classes (``to_dict()``)."""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Tuple, Union

from . import _dfstab
from ._checks import _real, _text
from ._record import plain


class _Result:
    """Base of the input classes (vehicles): ``to_dict()`` gives plain Python data."""

    def to_dict(self) -> Dict[str, Any]:
        """The value as plain Python data: dicts, lists, floats, strings."""
        return {k: plain(v) for k, v in vars(self).items() if not k.startswith("_")}


@dataclass(frozen=True)
class Vehicle(_Result):
    """Rigid-body pitch-plane coefficients of a launch vehicle (eqs. (1)-(2), the paper's units:
    inches, seconds, radians). :meth:`max_q` is the paper's Appendix B vehicle."""

    name: str
    normal_damping: float
    normal_attitude: float
    normal_attitude_rate: float
    control_force: float
    pitch_normal_rate: float
    pitch_stiffness: float
    pitch_damping: float
    control_moment: float

    def __post_init__(self) -> None:
        _text("name", self.name)
        for f in dataclasses.fields(self)[1:]:
            object.__setattr__(self, f.name, _real(f.name, getattr(self, f.name)))

    @classmethod
    def max_q(cls) -> "Vehicle":
        """The paper's Appendix B vehicle at maximum dynamic pressure (the default)."""
        return cls(**_dfstab.vehicle_max_q().to_dict())

    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike[str]]) -> "Vehicle":
        """A vehicle from a TOML file (``dfstab vehicle --template``); unknown, missing and
        non-finite keys raise ``ValueError`` naming the key."""
        text = Path(path).read_text()
        return cls(**_dfstab.vehicle_from_toml(text).to_dict())

    def _json(self) -> str:
        return json.dumps(dataclasses.asdict(self))

    def plant(self) -> Tuple[List[float], List[float]]:
        """The plant ``theta/gamma = A(s)/C(s)`` (eqs. (20)-(21)) as ``(num, den)``, descending
        powers of ``s`` (python-control's order)."""
        return _dfstab.vehicle_plant(self._json())
