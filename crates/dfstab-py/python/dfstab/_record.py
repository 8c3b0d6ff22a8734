"""Results as Python objects: one frozen, dataclass-like class per result struct of the library.

The native module builds every result directly from the library's ``Serialize`` structs (no JSON
on the way): a struct becomes an instance of the :class:`Record` subclass named after it
(``LimitCycle``, ``PeriodicOrbit``, ``LoopVerifyRow``, ...), with the struct's field names as
attributes; a field holding a sequence of floats becomes a 1-d ``numpy`` array, a sequence of
equal-length rows of floats a 2-d array; enums are strings (unit variants) or records with their
``kind``; maps stay dicts. Every number is the ``f64`` the library computed, bit for bit, so a
result equals the CLI's ``--format json`` to the last digit (the JSON writer prints the shortest
decimal that reads back to the same ``f64``).

:meth:`Record.to_dict` gives plain data (dicts, lists, floats) ready for ``json.dumps``;
:meth:`Record.field_names` the fields in the library's order.
"""

from __future__ import annotations

from typing import Any, ClassVar, Dict, Mapping, Tuple

import numpy as np


def plain(v: Any) -> Any:
    """``v`` as plain Python data: records and mappings as dicts, arrays and tuples as lists,
    numpy scalars as Python numbers."""
    if isinstance(v, Record):
        return {k: plain(x) for k, x in v._fields.items()}
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


class Record:
    """A result of the library: read-only attributes named as the library's struct fields.
    Subclasses are made per struct name on demand (:meth:`kind_of`); a subclass declared in the
    package (with methods of its own) is used for the struct of its name."""

    __slots__ = ("_fields",)
    _fields: Dict[str, Any]
    _classes: ClassVar[Dict[str, type]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        Record._classes[cls.__name__] = cls

    def __init__(self, fields: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_fields", dict(fields))

    @staticmethod
    def kind_of(name: str) -> type:
        """The record class of the library's struct ``name`` (made once, then reused)."""
        cls = Record._classes.get(name)
        if cls is None:
            cls = type(name, (Record,), {"__slots__": (), "__module__": "dfstab"})
        return cls

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        try:
            return object.__getattribute__(self, "_fields")[name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no field `{name}`") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self._fields))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Record) or type(other).__name__ != type(self).__name__:
            return NotImplemented
        return bool(plain(self) == plain(other))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        def short(v: Any) -> str:
            if isinstance(v, np.ndarray):
                return f"array(shape={v.shape}, dtype={v.dtype})"
            if isinstance(v, (list, tuple)) and len(v) > 4:
                return f"[{len(v)} items]"
            return repr(v)

        body = ", ".join(f"{k}={short(v)}" for k, v in self._fields.items())
        return f"{type(self).__name__}({body})"

    def to_dict(self) -> Dict[str, Any]:
        """The result as plain Python data (JSON-ready): records as dicts, arrays as lists."""
        out = plain(self)
        assert isinstance(out, dict)
        return out

    def field_names(self) -> Tuple[str, ...]:
        """The field names, in the library's order."""
        return tuple(self._fields)


def make(name: str, fields: Dict[str, Any]) -> Record:
    """Called by the native module: the record of struct ``name`` with ``fields``."""
    cls = Record.kind_of(name)
    rec: Record = cls(fields)
    return rec
