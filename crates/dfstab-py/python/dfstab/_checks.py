"""Checks of the arguments every entry point of :mod:`dfstab` applies before it calls the native
module: one typed exception per bad argument, naming it, its value and what is allowed
(``TypeError`` for a value of the wrong kind: a string, complex number or bool where a real number
belongs; ``ValueError`` for a wrong value or shape: NaN, infinities, empty or ragged arrays)."""

from __future__ import annotations

import math
import numbers
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]
# A number, a sequence of numbers or an array (the arguments the checks below take).
ArrayLike = Union[float, Sequence[float], npt.NDArray[Any]]


def _real(name: str, v: Any) -> float:
    """``v`` as a float: a finite real number (``int``, ``float``, a numpy real scalar or 0-d array).
    ``TypeError`` for a string, complex, bool or anything else; ``ValueError`` for NaN and +-inf."""
    if isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "fiu":
        v = v.item()
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        raise TypeError(f"invalid parameter `{name}` = {v!r}: must be a real number, not {type(v).__name__}")
    x = float(v)
    if not math.isfinite(x):
        raise ValueError(f"invalid parameter `{name}` = {x}: must be a finite number")
    return x


def _opt_real(name: str, v: Any) -> Optional[float]:
    """``None`` (not given) or ``v`` as by :func:`_real`."""
    return None if v is None else _real(name, v)


def _flag(name: str, v: Any) -> bool:
    """``v`` as a bool: ``True``/``False`` (or a numpy bool) only."""
    if not isinstance(v, (bool, np.bool_)):
        raise TypeError(f"invalid parameter `{name}` = {v!r}: must be True or False, not {type(v).__name__}")
    return bool(v)


def _text(name: str, v: Any) -> str:
    if not isinstance(v, str):
        raise TypeError(f"invalid parameter `{name}` = {v!r}: must be a string, not {type(v).__name__}")
    return v


def _reals(name: str, a: Any, max_ndim: Optional[int] = None) -> FloatArray:
    """``a`` as a float64 array of finite real numbers: ``TypeError`` for strings, complex, bools or
    objects that are not real numbers; ``ValueError`` for an empty or ragged array, one of more
    than ``max_ndim`` dimensions, NaN or +-inf (naming the first bad element)."""
    if isinstance(a, (str, bytes)):
        raise TypeError(f"invalid parameter `{name}` = {a!r}: must be real numbers, not {type(a).__name__}")
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError) as e:
        raise ValueError(f"invalid parameter `{name}`: not an array of real numbers ({e})") from None
    if arr.dtype.kind == "O":
        bad = next((x for x in arr.flat if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real)), None)
        if bad is not None:
            raise TypeError(
                f"invalid parameter `{name}`: holds {bad!r} ({type(bad).__name__}); must be real numbers"
            )
        arr = arr.astype(np.float64)
    if arr.dtype.kind not in "fiu":
        what = {"c": "complex numbers", "b": "booleans", "U": "strings", "S": "bytes"}.get(arr.dtype.kind, str(arr.dtype))
        raise TypeError(f"invalid parameter `{name}`: holds {what}; must be real numbers")
    arr = arr.astype(np.float64, copy=False)
    if arr.size == 0:
        raise ValueError(f"invalid parameter `{name}`: is empty")
    if max_ndim is not None and arr.ndim > max_ndim:
        raise ValueError(
            f"invalid parameter `{name}`: has shape {arr.shape}; must have at most {max_ndim} dimension(s)"
        )
    if not np.all(np.isfinite(arr)):
        i = tuple(int(k) for k in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"invalid parameter `{name}`: [{', '.join(map(str, i))}] = {arr[i]}: must be a finite number")
    return arr


def _positive(name: str, a: Any, max_ndim: Optional[int] = None) -> FloatArray:
    """:func:`_reals` with every value > 0."""
    arr = _reals(name, a, max_ndim)
    if np.any(arr <= 0):
        i = tuple(int(k) for k in np.argwhere(arr <= 0)[0])
        raise ValueError(f"invalid parameter `{name}`: [{', '.join(map(str, i))}] = {arr[i]}: must be a finite number > 0")
    return arr


def _near_cycle(c: Any) -> Optional[Tuple[float, float]]:
    """``near_cycle=(sigma, w)`` checked: two real numbers."""
    if c is None:
        return None
    if isinstance(c, (str, bytes)) or not hasattr(c, "__len__") or len(c) != 2:
        raise ValueError(f"invalid parameter `near_cycle` = {c!r}: must be a pair (sigma, w)")
    return (_real("near_cycle sigma", c[0]), _real("near_cycle w", c[1]))


def _x0(x0: Any) -> Optional[List[float]]:
    """``x0``: a 1-d array of finite real numbers (the length is checked against the loop)."""
    if x0 is None:
        return None
    return [float(x) for x in np.atleast_1d(_reals("x0", x0, max_ndim=1))]
