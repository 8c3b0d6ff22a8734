"""Rings of blocks (:meth:`dfstab.Loop.ring`): the linear block :class:`Linear` and each block
as the native module takes it (``("nonlinear", [Element, ...])``, ``("tf", num, den)``,
``("ss", a, b, c, d)``); the library checks the ring once and names the entry, ``block[i]``."""

from typing import Any, Tuple

from ._elements import Nonlinearity
from ._plant import _plant


class Linear:
    """A linear block of a ring (:meth:`Loop.ring`): ``Linear(num, den)`` (descending powers),
    ``Linear(A, B, C, D)`` (SISO, taken as its transfer function ``C (sI - A)^-1 B + D``) or
    ``Linear(system)`` with a python-control ``TransferFunction`` or ``StateSpace``. It must be
    proper; the library checks it when the ring is built, naming the block (``block[i].num``)."""

    def __init__(self, *system: Any) -> None:
        if len(system) == 1:
            p = _plant(system[0])
        elif len(system) in (2, 4):
            p = _plant(tuple(system))
        else:
            raise TypeError(
                f"invalid parameter `Linear`: {len(system)} arguments; give num, den, or A, B, C, D, "
                "or one python-control system"
            )
        if p[0] == "tf":
            self._entry: Tuple[Any, ...] = ("tf", list(p[1]), list(p[2]))
        else:
            _, a, b, c, d = p
            self._entry = (
                "ss",
                [[float(x) for x in row] for row in a],
                [float(x) for x in b.ravel()],
                [float(x) for x in c.ravel()],
                float(d),
            )

    def __repr__(self) -> str:
        if self._entry[0] == "tf":
            return f"Linear({self._entry[1]!r}, {self._entry[2]!r})"
        return f"Linear(A={self._entry[1]!r}, B={self._entry[2]!r}, C={self._entry[3]!r}, D={self._entry[4]!r})"


def _ring_entry(i: int, b: Any) -> Tuple[Any, ...]:
    """Block ``i`` of a ring as the native module takes it (see :meth:`Loop.ring`)."""
    if isinstance(b, Nonlinearity):
        return ("nonlinear", [b._native])
    if isinstance(b, Linear):
        return b._entry
    if isinstance(b, (list, tuple)) and b and all(isinstance(x, Nonlinearity) for x in b):
        return ("nonlinear", [x._native for x in b])
    if (type(b).__module__ or "").startswith("control"):
        try:
            return Linear(b)._entry
        except (TypeError, ValueError) as e:
            raise type(e)(f"block[{i}]: {e}") from None
    raise TypeError(
        f"invalid parameter `block[{i}]`: a {type(b).__name__}; a ring's blocks are dfstab elements, lists of "
        "them (a chain at one place), dfstab.Linear blocks or python-control systems"
    )
