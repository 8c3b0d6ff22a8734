"""The nonlinear elements (:class:`Nonlinearity` and its kinds, the paper's :class:`Engine`) and
:class:`ControlNonlinearity`, a python-control describing function wrapped for harmonic balance."""

from __future__ import annotations

import dataclasses
import json
import numbers
from dataclasses import dataclass
from typing import Any, ClassVar, Dict, List, Optional

import numpy as np

from . import _dfstab
from ._checks import ArrayLike, _flag, _real, _reals, _text


class Nonlinearity:
    """A nonlinear element of dfstab. Every static one also has the methods python-control's
    ``describing_function`` and ``describing_function_response`` call (``describing_function(A)``,
    ``__call__(x)`` and ``_isstatic()``), so it can be passed to them directly."""

    _kind: ClassVar[str] = ""
    _native_cache: Any = None

    def _spec(self) -> Dict[str, Any]:
        raise NotImplementedError

    @property
    def _native(self) -> _dfstab.Element:
        n = self.__dict__.get("_native_obj")
        if n is None:
            n = _dfstab.Element(json.dumps(self._spec()))
            object.__setattr__(self, "_native_obj", n)
        return n

    # The library's parameter names that differ from the Python ones.
    _renames: ClassVar[Dict[str, str]] = {}

    def __post_init__(self) -> None:
        # Checks the parameters at once (ValueError naming the bad one, by its Python name).
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            if f.type in ("str", str):
                _text(f.name, v)
            elif isinstance(v, tuple):
                # Points and coefficients: checked by the library (named `points`, `coefficients`).
                pass
            else:
                object.__setattr__(self, f.name, _real(f.name, v))
        try:
            _ = self._native
        except ValueError as e:
            msg = str(e)
            for lib, py in self._renames.items():
                msg = msg.replace(f"`{lib}`", f"`{py}`")
            raise ValueError(msg) from None
        object.__setattr__(self, "_memory", 0.0)

    def to_dict(self) -> Dict[str, Any]:
        """The element as the library (and the loop file) describes it."""
        return self._spec()

    def describing_function(self, A: ArrayLike) -> Any:
        """The describing function ``N(A)`` (complex, per input unit) at amplitude(s) ``A`` > 0 in
        the input's units: a Python ``complex`` for a scalar, a complex ndarray otherwise. NaN where
        it does not exist (a relay with hysteresis that never switches, ``A <= half_width``)."""
        if isinstance(A, numbers.Real) and not isinstance(A, (bool, np.bool_)):
            return self._native.df(_real("amplitude", A), 1.0)
        from ._describing import describing_function  # the module imports the elements

        return describing_function(self, A)

    def _isstatic(self) -> bool:
        return True

    def __call__(self, x: ArrayLike, *, force: bool = False) -> Any:
        """The element's output ``y(x)`` (static elements; hysteresis and backlash remember their
        last output between calls, as python-control's elements do)."""
        arr = np.atleast_1d(_reals("x", x)).ravel()
        y = self._native.output(np.ascontiguousarray(arr), float(self.__dict__.get("_memory", 0.0)), _flag("force", force))
        if y.size:
            object.__setattr__(self, "_memory", float(y[-1]))
        if np.ndim(x) == 0:
            return float(y[0])
        return y.reshape(np.shape(x))


@dataclass(frozen=True)
class Saturation(Nonlinearity):
    """Ideal saturation: ``y = slope * x`` for ``|x| <= limit``, ``+-slope * limit`` beyond.
    ``limit`` is the input breakpoint (> 0, input units), as ``--limit`` of the CLI; with the
    default ``slope = 1`` it is also the output limit, as python-control's
    ``saturation_nonlinearity(limit)``."""

    limit: float = 1.0
    slope: float = 1.0
    _renames: ClassVar[Dict[str, str]] = {"breakpoint": "limit"}

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "saturation", "slope": self.slope, "breakpoint": self.limit}}


@dataclass(frozen=True)
class DeadZone(Nonlinearity):
    """Dead zone: 0 for ``|x| <= half_width``, ``slope * (x - half_width * sign x)`` beyond."""

    half_width: float = 1.0
    slope: float = 1.0

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "dead-zone", "slope": self.slope, "half_width": self.half_width}}


@dataclass(frozen=True)
class Relay(Nonlinearity):
    """Ideal relay: ``y = level * sign(x)``."""

    level: float = 1.0

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "relay", "level": self.level}}


@dataclass(frozen=True)
class RelayHysteresis(Nonlinearity):
    """Relay with hysteresis: switches to ``+level`` at ``x = +half_width`` and to ``-level`` at
    ``x = -half_width`` (has memory)."""

    level: float = 1.0
    half_width: float = 0.1

    def _spec(self) -> Dict[str, Any]:
        return {
            "kind": "static",
            "element": {"kind": "relay-hysteresis", "level": self.level, "half_width": self.half_width},
        }

    def _isstatic(self) -> bool:
        return False


@dataclass(frozen=True)
class Backlash(Nonlinearity):
    """Backlash with total gap ``2 * half_gap`` and slope ``slope`` (has memory)."""

    half_gap: float = 0.1
    slope: float = 1.0

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "backlash", "slope": self.slope, "half_gap": self.half_gap}}

    def _isstatic(self) -> bool:
        return False


@dataclass(frozen=True)
class Sine(Nonlinearity):
    """The element ``y = sin(x)`` (x in rad)."""

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "sine"}}


def _tuple(name: str, v: Any, depth: int) -> Any:
    # A sequence of reals (depth 1) or of pairs of reals (depth 2), as nested tuples.
    if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
        raise TypeError(f"invalid parameter `{name}`: {type(v).__name__}; must be a sequence")
    if depth == 1:
        return tuple(_real(name, x) for x in v)
    return tuple(_tuple(name, x, 1) for x in v)


@dataclass(frozen=True)
class Table(Nonlinearity):
    """Piecewise linear through ``points`` (``(input, output)`` pairs, inputs strictly increasing,
    2 to 16 of them), extended beyond the first and last points by the end segments' slopes: a
    measured actuator curve. Offsets: move the points."""

    points: Any = ((-1.0, -1.0), (1.0, 1.0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _tuple("points", self.points, 2))
        super().__post_init__()

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "static", "element": {"kind": "table", "points": [list(p) for p in self.points]}}


@dataclass(frozen=True)
class Polynomial(Nonlinearity):
    """``y = sum_k coefficients[k] * (x + input_offset)**k + output_offset`` (lowest power first,
    degree at most 15): ``Polynomial([0, 0, 0, 1])`` is the Van der Pol element ``x**3``."""

    coefficients: Any = (0.0, 1.0)
    input_offset: float = 0.0
    output_offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficients", _tuple("coefficients", self.coefficients, 1))
        super().__post_init__()

    def _spec(self) -> Dict[str, Any]:
        return {
            "kind": "static",
            "element": {
                "kind": "polynomial",
                "coefficients": list(self.coefficients),
                "input_offset": self.input_offset,
                "output_offset": self.output_offset,
            },
        }


@dataclass(frozen=True)
class ThreeLevelRelay(Nonlinearity):
    """Dead zone plus relay: 0 for ``|x + input_offset| < half_width``, ``+-level`` beyond, plus
    ``output_offset``."""

    level: float = 1.0
    half_width: float = 0.1
    input_offset: float = 0.0
    output_offset: float = 0.0

    def _spec(self) -> Dict[str, Any]:
        return {
            "kind": "static",
            "element": {
                "kind": "three-level-relay",
                "level": self.level,
                "half_width": self.half_width,
                "input_offset": self.input_offset,
                "output_offset": self.output_offset,
            },
        }


@dataclass(frozen=True)
class AsymmetricSaturation(Nonlinearity):
    """Saturation with its own output limits: ``clip(slope * (x + input_offset), lower, upper) +
    output_offset`` (``lower < upper``). Its limit cycles are biased: the rows of
    :meth:`Loop.limit_cycles` carry the input's mean ``bias``."""

    lower: float = -1.0
    upper: float = 1.0
    slope: float = 1.0
    input_offset: float = 0.0
    output_offset: float = 0.0

    def _spec(self) -> Dict[str, Any]:
        return {
            "kind": "static",
            "element": {
                "kind": "asymmetric-saturation",
                "slope": self.slope,
                "lower": self.lower,
                "upper": self.upper,
                "input_offset": self.input_offset,
                "output_offset": self.output_offset,
            },
        }


@dataclass(frozen=True)
class RateLimit(Nonlinearity):
    """The ideal rate limiter: the output follows the input with ``|du/dt| <= rate`` (input units
    per second). Time domain only: its describing function is not available yet."""

    rate: float = 1.0

    def _spec(self) -> Dict[str, Any]:
        return {"kind": "rate-limit", "rate": self.rate}

    def _isstatic(self) -> bool:
        return False


@dataclass(frozen=True)
class Engine(Nonlinearity):
    """The paper's control engine with hard stops (eqs. (3)-(4)) followed by its thrust coupling
    ``u = sin(beta)``: damping ratio ``xi`` in (0, 1), natural frequency ``wn`` rad/s, stops at
    ``beta_limit_deg`` in (0, 90] degrees. Its describing function depends on the amplitude ratio
    ``sigma = beta0/beta_l`` and the frequency ``w`` (rad/s): use
    :func:`dfstab.describing_function` with ``w``."""

    xi: float = 0.4
    wn: float = 2.0
    beta_limit_deg: float = 90.0
    coupling: str = "sine"
    _renames: ClassVar[Dict[str, str]] = {"beta-limit": "beta_limit_deg"}

    def _spec(self) -> Dict[str, Any]:
        return {
            "kind": "engine",
            "xi": self.xi,
            "wn": self.wn,
            "beta_limit_deg": self.beta_limit_deg,
            "coupling": self.coupling,
        }

    def describing_function(self, A: ArrayLike, w: Optional[ArrayLike] = None) -> Any:
        """``N(sigma, w)`` of the default (attracting) branch; ``A`` is ``sigma = beta0/beta_l``."""
        if w is None:
            raise ValueError("invalid parameter `w`: the engine's describing function needs the frequency w (rad/s)")
        scalar = (numbers.Real,)
        if isinstance(A, scalar) and isinstance(w, scalar) and not isinstance(A, (bool, np.bool_)) and not isinstance(w, (bool, np.bool_)):
            return self._native.df(_real("amplitude", A), _real("w", w))
        from ._describing import describing_function  # the module imports the elements

        return describing_function(self, A, w)

    def branches(self, sigma: float, w: float) -> List[Dict[str, Any]]:
        """Every coexisting steady state of the engine at ``(sigma, w)`` with its ``N`` (per rad),
        branch label and whether it attracts (the CLI's ``df --all-branches``)."""
        out: List[Dict[str, Any]] = []
        for b in _dfstab.engine_branches(self.xi, self.wn, self.beta_limit_deg, _real("sigma", sigma), _real("w", w)):
            d = b.to_dict()
            d["n"] = complex(d["n"][0], d["n"][1])
            out.append(d)
        return out

    def _isstatic(self) -> bool:
        return False

    def __call__(self, x: ArrayLike, *, force: bool = False) -> Any:
        raise TypeError("the engine has dynamics: it has no static output map y(x)")


class ControlNonlinearity:
    """A python-control ``DescribingFunctionNonlinearity`` (or any object with a
    ``describing_function(A)`` method, amplitude only) for dfstab: :func:`describing_function`
    evaluates it, and ``Loop(plant, nonlinearity)`` uses it in harmonic balance
    (:meth:`Loop.limit_cycles`, :meth:`Loop.boundaries`).

    Restriction: it is called on one thread at a time, with the GIL held (dfstab's worker threads
    take turns), so it need not be thread-safe but gains nothing from dfstab's parallelism; its
    values are cached per amplitude for one loop. It has no small-signal linearisation and no time
    domain: linear stability, simulation and orbits need a dfstab element (``Saturation(limit=ub)``
    for ``saturation_nonlinearity(ub)``). The stability of its limit cycles comes from harmonic
    balance alone and the verdict takes the linear loop as unstable."""

    def __init__(self, obj: Any) -> None:
        if not hasattr(obj, "describing_function"):
            raise ValueError("invalid parameter `nonlinearity`: it has no describing_function(A) method")
        self.obj = obj

    def describing_function(self, A: ArrayLike) -> Any:
        a = _reals("amplitude", A)
        out = np.vectorize(self.obj.describing_function, otypes=[complex])(a)
        return out
