"""dfstab: describing-function stability of feedback loops with a hard nonlinearity.

The Python face of the Rust library ``dfstab`` (H. C. Lester, *A describing-function analysis of
the stability of a launch vehicle with nonlinear thrust vectoring*, NASA TN D-3035, 1965, and
beyond it): the paper's launch-vehicle loop with its control engine against hard stops, or any
SISO loop (a python-control ``TransferFunction``/``StateSpace``, ``(num, den)`` or
``(A, B, C, D)``) with saturation, dead zone, relays, backlash, ``sin x``, a rate limiter or the
engine. For every loop: limit cycles of ``1 + N G = 0`` with their stability and the verdict,
nonlinear stability boundaries by continuation, exact linear stability, an event-exact time
simulation, exact periodic orbits with Floquet multipliers, and the check of predictions by
simulation.

Examples (in the repository): ``examples/python/worked_example.py`` (the paper's worked example,
figure 10, checked by simulation) and ``examples/python/your_own_loop.py`` (a python-control plant
with saturation, compared with ``control.describing_function_response``).

Units: time in s, frequencies in rad/s, angles in degrees where a name ends in ``_deg`` and in rad
otherwise. For the engine, ``amplitude`` is ``sigma = beta0/beta_l`` as in the paper and the CLI;
for the other elements it is the input amplitude in the input's units.

Threads: every call that can take longer than a millisecond releases the GIL, so analyses run in
parallel from Python threads.

Limits and refusals: every entry point applies the library's limits on work (the CLI's, see
``dfstab::limits``: e.g. 10^7 describing-function points, 10^5 engine periods of simulated time,
10^7 samples of history, a quarter of the machine's memory) and refuses more with a
``ValueError`` naming the work, unless called with ``force=True``. A number given as a string, a
complex number or a bool is a ``TypeError``; NaN, infinities, values out of range and arrays of the
wrong shape are a ``ValueError``; both name the parameter, its value and what is allowed.
python-control systems must be continuous-time and SISO.

Ctrl-C: long calls check for signals every few milliseconds and raise ``KeyboardInterrupt``
promptly (from the main thread). A failed check inside the library raises ``dfstab.InternalError``
(a ``RuntimeError``), never a ``BaseException``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _dfstab
from ._dfstab import ConvergenceError, InternalError
from ._checks import _flag, _near_cycle, _opt_real, _positive, _real, _reals, _text, _x0
from ._record import Record, plain

__version__: str = _dfstab.__version__

__all__ = [
    "ConvergenceError",
    "InternalError",
    "Nonlinearity",
    "Saturation",
    "DeadZone",
    "Relay",
    "RelayHysteresis",
    "Backlash",
    "Sine",
    "Table",
    "Polynomial",
    "ThreeLevelRelay",
    "AsymmetricSaturation",
    "RateLimit",
    "Engine",
    "ControlNonlinearity",
    "describing_function",
    "biased_describing_function",
    "BiasedDf",
    "Vehicle",
    "Loop",
    "Linear",
    "Record",
    "LoopCase",
    "LimitCycles",
    "Branch",
    "Boundaries",
    "GainStability",
    "LinearStability",
    "Simulation",
    "PeriodicOrbit",
    "LoopOrbit",
    "report",
]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]
ArrayLike = Union[float, Sequence[float], npt.NDArray[Any]]


class _Result:
    """Base of the input classes (vehicles): ``to_dict()`` gives plain Python data."""

    def to_dict(self) -> Dict[str, Any]:
        """The value as plain Python data: dicts, lists, floats, strings."""
        return {k: plain(v) for k, v in vars(self).items() if not k.startswith("_")}


# ------------------------------------------------------------------------------------------------
# Nonlinear elements
# ------------------------------------------------------------------------------------------------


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


# Memory per describing-function point (the result and the inputs, in Rust and numpy), about.
_BYTES_PER_POINT = 64


def describing_function(
    nonlinearity: Any, amplitude: ArrayLike, w: Optional[ArrayLike] = None, *, force: bool = False
) -> ComplexArray:
    """The describing function ``N`` of ``nonlinearity`` at ``amplitude`` (and ``w`` rad/s for the
    engine), with numpy broadcasting: the result is a C-contiguous complex128 array of the
    broadcast shape of ``amplitude`` and ``w`` (0-d for scalars).

    For the :class:`Engine`, ``amplitude`` is ``sigma = beta0/beta_l`` and ``N`` is per radian of
    ``beta``; for the other elements it is the input amplitude in the input's units. Every
    amplitude and frequency must be finite and > 0 (``ValueError`` naming ``amplitude`` or ``w``).
    NaN marks where ``N`` does not exist (no period-one steady state of the engine; a relay with
    hysteresis that never switches). A python-control ``DescribingFunctionNonlinearity`` is
    accepted too (evaluated by its own method, one call at a time).

    At most 10^7 points (the broadcast size) unless ``force=True`` (``ValueError``, counted before
    anything is allocated); ``Ctrl-C`` stops a long evaluation."""
    force = _flag("force", force)
    a = _positive("amplitude", amplitude)
    if not isinstance(nonlinearity, Nonlinearity):
        if w is not None:
            raise ValueError("invalid parameter `w`: only dfstab.Engine has a frequency-dependent describing function")
        _dfstab.check_work("describing_function points", a.size, "points", _BYTES_PER_POINT, force)
        return np.ascontiguousarray(ControlNonlinearity(nonlinearity).describing_function(a), dtype=np.complex128)
    if w is None:
        if isinstance(nonlinearity, Engine):
            raise ValueError("invalid parameter `w`: the engine's describing function needs the frequency w (rad/s)")
        _dfstab.check_work("describing_function points", a.size, "points", _BYTES_PER_POINT, force)
        ab = np.ascontiguousarray(a.ravel())
        out = nonlinearity._native.df_array(ab, np.ones_like(ab), force)
        return out.reshape(a.shape)
    ww = _positive("w", w)
    try:
        shape = np.broadcast_shapes(a.shape, ww.shape)
    except ValueError:
        raise ValueError(
            f"invalid parameter `w`: shape {ww.shape} does not broadcast with amplitude's {a.shape}"
        ) from None
    # Counted before the broadcast arrays are made (a Python int: no overflow).
    count = math.prod(int(n) for n in shape)
    _dfstab.check_work(
        f"describing_function points amplitude x w = {' x '.join(map(str, shape)) or '1'}",
        min(count, 2**127),
        "points",
        _BYTES_PER_POINT,
        force,
    )
    ab, wb = np.broadcast_arrays(a, ww)
    out = nonlinearity._native.df_array(np.ascontiguousarray(ab).ravel(), np.ascontiguousarray(wb).ravel(), force)
    return out.reshape(ab.shape)


class BiasedDf(NamedTuple):
    """The dual-input describing function at every point (:func:`biased_describing_function`):
    ``n``, the output's fundamental over the input's amplitude ``A`` (complex128), and ``mean``,
    the output's mean ``F0`` (float64), each of the broadcast shape of the inputs."""

    n: ComplexArray
    mean: FloatArray


# Memory per dual-input point (the two results and the three inputs, in Rust and numpy), about.
_BYTES_PER_BIASED_POINT = 96


def biased_describing_function(
    nonlinearity: Union[Nonlinearity, Sequence[Nonlinearity]],
    bias: ArrayLike,
    amplitude: ArrayLike,
    w: Optional[ArrayLike] = None,
    *,
    force: bool = False,
) -> BiasedDf:
    """The dual-input (biased) describing function of an element or a chain of elements (a list,
    each one's output the next one's input) under the input ``bias + amplitude sin(w t)``, with
    numpy broadcasting of ``bias``, ``amplitude`` and ``w``: ``BiasedDf(n, mean)``, ``n`` the
    output's fundamental over ``amplitude`` (complex: its imaginary part is the cosine
    component, negative for a lagging output) and ``mean`` the output's mean, as the biased
    harmonic balance of ``Loop.limit_cycles`` takes them.

    A single memoryless static element (saturation, dead zone, relay, ``sin x``, table,
    polynomial, three-level relay, asymmetric saturation) takes its closed form (``w`` is not
    needed and not used); every other element and every chain of several takes the chain's exact
    periodic steady state reached from rest (``w`` rad/s needed; ``ConvergenceError`` where it
    does not settle to the input's period), each point about a millisecond. For a chain with the
    :class:`Engine` ``bias`` and ``amplitude`` are over ``beta_l`` (as ``sigma``) and ``n`` is per
    radian. ``amplitude`` and ``w`` must be finite and > 0, ``bias`` finite (``ValueError``
    naming them). At most 10^7 points for the closed forms, 10^5 for steady states, unless
    ``force=True``; ``Ctrl-C`` stops a long evaluation."""
    force = _flag("force", force)
    given = list(nonlinearity) if isinstance(nonlinearity, (list, tuple)) else [nonlinearity]
    elements: list[Nonlinearity] = []
    for i, x in enumerate(given):
        if not isinstance(x, Nonlinearity):
            raise TypeError(
                f"invalid parameter `nonlinearity[{i}]`: a chain's entries must be dfstab elements, "
                f"got {type(x).__name__}"
            )
        elements.append(x)
    if not elements:
        raise ValueError("invalid parameter `nonlinearity`: a chain must have at least one stage")
    b = _reals("bias", bias)
    a = _positive("amplitude", amplitude)
    # The hysteretic elements, the rate limit and the engine are not static: they have memory.
    memoryless = len(elements) == 1 and elements[0]._isstatic()
    if w is None:
        if not memoryless:
            raise ValueError(
                "invalid parameter `w`: the dual-input describing function of an element with memory "
                "or of a chain needs the frequency w (rad/s)"
            )
        ww = np.ones(())
    else:
        ww = _positive("w", w)
    try:
        shape = np.broadcast_shapes(b.shape, a.shape, ww.shape)
    except ValueError:
        raise ValueError(
            f"invalid parameter `w`: the shapes of bias {b.shape}, amplitude {a.shape} and w {ww.shape} "
            "do not broadcast"
        ) from None
    count = math.prod(int(n) for n in shape)
    _dfstab.check_work(
        f"biased_describing_function points {' x '.join(map(str, shape)) or '1'}",
        min(count, 2**127),
        "points" if memoryless else "slow",
        _BYTES_PER_BIASED_POINT,
        force,
    )
    bb, ab, wb = np.broadcast_arrays(b, a, ww)
    n, mean = _dfstab.biased_df_array(
        [x._native for x in elements],
        np.ascontiguousarray(bb, dtype=np.float64).ravel(),
        np.ascontiguousarray(ab, dtype=np.float64).ravel(),
        np.ascontiguousarray(wb, dtype=np.float64).ravel(),
        force,
    )
    return BiasedDf(n.reshape(shape), mean.reshape(shape))


# ------------------------------------------------------------------------------------------------
# Vehicle
# ------------------------------------------------------------------------------------------------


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


# ------------------------------------------------------------------------------------------------
# Results: records built by the native module from the library's structs (``_record``); the
# classes of ``_results`` add iteration, a stability test and array columns to some of them.
# ------------------------------------------------------------------------------------------------

from ._results import (  # noqa: E402 (after the elements, as before)
    Boundaries,
    Branch,
    GainStability,
    LimitCycles,
    LinearStability,
    LoopCase,
    PeriodicOrbit,
    LoopOrbit,
    Simulation,
)

# ------------------------------------------------------------------------------------------------
# The loop
# ------------------------------------------------------------------------------------------------


def _poly(name: str, c: Any) -> List[float]:
    """Polynomial coefficients: a real scalar or a 1-d array of real numbers (descending powers)."""
    return [float(x) for x in np.atleast_1d(_reals(name, c, max_ndim=1))]


def _ss_data(A: Any, B: Any, C: Any, D: Any) -> Tuple[Any, Any, Any, float]:
    """``(A, B, C, D)`` checked (real, finite, SISO: ``A`` n x n, ``B`` n x 1, ``C`` 1 x n, ``D``
    1 x 1) as arrays and a float; ``B`` and ``C`` may be 1-d, ``D`` a scalar."""
    a = np.atleast_2d(_reals("A", A, max_ndim=2))
    n = a.shape[0]
    if a.shape != (n, n):
        raise ValueError(f"invalid parameter `A`: has shape {a.shape}; must be square (n x n)")
    b, c = _reals("B", B, max_ndim=2), _reals("C", C, max_ndim=2)
    if b.shape not in ((n,), (n, 1)):
        raise ValueError(f"invalid parameter `B`: has shape {b.shape}; must be {n} x 1 (one input: SISO)")
    if c.shape not in ((n,), (1, n)):
        raise ValueError(f"invalid parameter `C`: has shape {c.shape}; must be 1 x {n} (one output: SISO)")
    dd = _reals("D", D, max_ndim=2)
    if dd.size != 1:
        raise ValueError(f"invalid parameter `D`: has shape {dd.shape}; must be 1 x 1 (SISO)")
    return a, b.reshape(n, 1), c.reshape(1, n), float(dd.reshape(-1)[0])


def _ss_to_tf(a: Any, b: Any, c: Any, d: float) -> Tuple[List[float], List[float]]:
    """``C (sI - A)^-1 B + D`` as ``(num, den)`` via the characteristic polynomial (for a Python
    describing function only, which serves harmonic balance on the transfer function; every other
    loop keeps its state space)."""
    n = a.shape[0]
    den = np.poly(a) if n else np.array([1.0])
    # num = det(sI - A + B C) - det(sI - A) + D det(sI - A)
    num = (np.poly(a - b @ c) - den if n else np.array([0.0])) + d * den
    return [float(x) for x in num], [float(x) for x in den]


def _plant(plant: Any) -> Tuple[Any, ...]:
    """``("tf", num, den)`` or ``("ss", A, B, C, D)`` of a plant."""
    mod = type(plant).__module__ or ""
    if mod.startswith("control"):
        import control  # type: ignore[import-untyped]  # noqa: PLC0415 (optional dependency)

        if not isinstance(plant, (control.StateSpace, control.TransferFunction)):
            raise TypeError(
                f"invalid parameter `plant`: a {type(plant).__name__}; must be a control.TransferFunction or "
                "control.StateSpace (a linear system)"
            )
        if plant.ninputs != 1 or plant.noutputs != 1:
            raise ValueError(
                f"invalid parameter `plant`: has {plant.ninputs} inputs and {plant.noutputs} outputs; "
                "must be SISO (one input, one output)"
            )
        if plant.isdtime(strict=True):
            raise ValueError(
                f"invalid parameter `plant`: is discrete-time (dt = {plant.dt}); must be continuous-time "
                "(dt = 0 or None)"
            )
        if isinstance(plant, control.StateSpace):
            A, B, C, D = control.ssdata(plant)
            return ("ss", *_ss_data(A, B, C, D))
        num, den = control.tfdata(plant)
        return ("tf", _poly("num", np.squeeze(num[0][0])), _poly("den", np.squeeze(den[0][0])))
    if isinstance(plant, (tuple, list)):
        if len(plant) == 2:
            return ("tf", _poly("num", plant[0]), _poly("den", plant[1]))
        if len(plant) == 4:
            return ("ss", *_ss_data(*plant))
    raise TypeError(
        "invalid parameter `plant`: expected a control.TransferFunction or control.StateSpace, "
        "(num, den) or (A, B, C, D)"
    )


from ._ring import Linear, _ring_entry  # noqa: E402 (uses the elements and _plant above)


def _with_history(core: "_dfstab.Core", history: Any) -> "_dfstab.Core":
    """``core`` with ``history``: a callable (sampled in Rust) or samples ``(t, v)``."""
    if callable(history):
        return core.with_history(f=history)
    try:
        t, v = history
        ts = [float(x) for x in np.asarray(t, dtype=float).ravel()]
        vs = [float(x) for x in np.asarray(v, dtype=float).ravel()]
    except (TypeError, ValueError) as e:
        raise ValueError(
            "invalid parameter `history`: give samples (t, v) of equal length or a callable f(t)"
            f" ({e})"
        ) from None
    return core.with_history(t=ts, v=vs)


class Loop:
    """A feedback loop ``e = -L(s) u``, ``u = N(e)``: a linear part ``L`` affine in a gain and a
    nonlinear element ``N``.

    ``Loop(plant, nonlinearity, gain=1.0, gain_name="k")``: ``L = gain * plant`` with ``plant`` a
    python-control ``TransferFunction`` or ``StateSpace`` (read with ``control.tfdata`` /
    ``control.ssdata``; control is not a hard dependency), ``(num, den)`` (descending powers) or
    ``(A, B, C, D)``. A state space keeps its states: the time domain (:meth:`simulate`,
    :meth:`orbit`) runs on them, so ``x0`` and the columns of ``states`` are the user's. :meth:`lester`
    builds the paper's loop, :meth:`from_toml` the CLI's loop file, :meth:`ring` a ring of
    linear and nonlinear blocks.

    ``delay=`` (seconds, ``0 <= delay <= 1000``) puts a pure delay ``e^{-s delay}`` between the
    element's output and ``L`` (between the autopilot and the engine command for vehicle loops),
    taken exactly by the frequency-domain analyses (:meth:`frequency_response`,
    :meth:`linear_stability`, :meth:`limit_cycles`, :meth:`boundaries`, :meth:`margins`) and by
    :meth:`simulate` (the element driven by ``e(t - delay)``, ``e`` held at its start value before
    ``t = 0``, by the method of steps; every element, the shaped ones included), :meth:`orbit`
    (the exact periodic orbit with the history over ``[-delay, 0]`` in its state),
    :meth:`continue_orbit` (in the gain or in the delay), :meth:`attractor` (the delayed run,
    orbits and the Lyapunov exponent of the discretised return map) and :meth:`verify` (the
    CLI's `boundaries --exact` takes one too).
    python-control's ``TransferFunction`` and ``StateSpace`` carry no delay attribute, so a
    delay is given only with ``delay=``.

    ``history=`` (with a delay) is the delayed signal ``e(t)`` over ``[-delay, 0]`` before a
    time-domain run, instead of ``e(0)`` held: samples ``(t, v)`` (``t`` increasing, from
    ``-delay`` or earlier to 0, interpolated piecewise linearly) or a callable ``f(t)``, sampled
    in Rust before the run on ``2^j + 1`` equally spaced times until the piecewise-linear
    interpolant is within 1e-9 (relative) of ``f`` at every midpoint (``h^2 |f''| / 8``, the
    interpolation error of a smooth ``f``; a jump or a kink is refused: give it as samples).
    :meth:`simulate` and :meth:`attractor`'s long run start from it, :meth:`orbit` and
    :meth:`continue_orbit` start their first run from it; ``margins(time=..., exact=...)`` and :meth:`verify` refuse it (their runs start
    from states of their own). Units: the element's input (for :meth:`lester`, the engine
    command in rad).

    ``nonlinearity`` is a dfstab element, a list of them (a chain, each element's output the next
    one's input: ``Loop(plant, [RateLimit(1), Saturation(1)])``; a list of one is that element,
    and the analyses that do not take a longer chain yet refuse it naming ``nonlinearity``), or a
    python-control ``DescribingFunctionNonlinearity``
    (any object with ``describing_function(A)``): that one serves harmonic balance only
    (:meth:`limit_cycles`, :meth:`boundaries`; no linear stability, no time domain), and is called
    back with the GIL held, one call at a time (see :class:`ControlNonlinearity`).
    """

    _python_nl: Optional["ControlNonlinearity"] = None

    def __init__(
        self,
        plant: Any,
        nonlinearity: Union[Nonlinearity, Sequence[Nonlinearity], "ControlNonlinearity", Any],
        gain: float = 1.0,
        gain_name: str = "k",
        *,
        delay: float = 0.0,
        history: Any = None,
        _core: Optional[_dfstab.Core] = None,
    ) -> None:
        if _core is not None:
            self._core = _core
        else:
            gain = _real("gain", gain)
            gain_name = _text("gain_name", gain_name)
            p = _plant(plant)
            if isinstance(nonlinearity, (list, tuple)):
                for i, x in enumerate(nonlinearity):
                    if not isinstance(x, Nonlinearity):
                        raise TypeError(
                            f"invalid parameter `nonlinearity[{i}]`: a chain's entries must be dfstab "
                            f"elements, got {type(x).__name__}"
                        )
                chain = [x._native for x in nonlinearity]
            elif isinstance(nonlinearity, Nonlinearity):
                chain = [nonlinearity._native]
            else:
                chain = None
            if chain is not None:
                if p[0] == "ss":
                    _, a, b, c, d = p
                    self._core = _dfstab.Core.state_space(
                        [[float(x) for x in row] for row in a],
                        [float(x) for x in b.ravel()],
                        [float(x) for x in c.ravel()],
                        float(d),
                        chain,
                        gain_name,
                        float(gain),
                    )
                else:
                    self._core = _dfstab.Core.siso(p[1], p[2], chain, gain_name, float(gain))
            else:
                num, den = _ss_to_tf(*p[1:]) if p[0] == "ss" else (p[1], p[2])
                obj = nonlinearity.obj if isinstance(nonlinearity, ControlNonlinearity) else nonlinearity
                if not hasattr(obj, "describing_function"):
                    raise TypeError(
                        "invalid parameter `nonlinearity`: expected a dfstab element or an object with a "
                        "describing_function(A) method (a python-control DescribingFunctionNonlinearity)"
                    )
                self._core = _dfstab.Core.siso_python(num, den, obj, gain_name, float(gain))
                self._python_nl = ControlNonlinearity(obj)
        d = _real("delay", delay)
        if d != 0.0:
            self._core = self._core.with_delay(d)
        if history is not None:
            self._core = _with_history(self._core, history)
        self._info: Dict[str, Any] = self._core.info()

    @classmethod
    def lester(
        cls,
        a0: float = 20.0,
        a1: float = 35.0,
        wn: float = 2.0,
        xi: float = 0.4,
        beta_limit_deg: float = 90.0,
        vehicle: Optional[Vehicle] = None,
        delay: float = 0.0,
        history: Any = None,
    ) -> "Loop":
        """The paper's loop (eqs. (1)-(6)): ``vehicle`` (default :meth:`Vehicle.max_q`), autopilot
        ``a0 + a1 s`` (``a0`` dimensionless, ``a1`` in s), the engine ``(xi, wn rad/s)`` with stops
        at ``beta_limit_deg`` and ``gamma = sin(beta)``. The gain path is ``a1``. Every analysis
        takes the CLI's path for the paper's flags, so its numbers equal ``dfstab ... --format
        json``. ``delay`` (s): a delay between the autopilot's output and the engine command;
        ``history``: the engine command (rad) over ``[-delay, 0]``, as for :class:`Loop`."""
        v = vehicle if vehicle is not None else Vehicle.max_q()
        if not isinstance(v, Vehicle):
            raise TypeError(f"invalid parameter `vehicle`: a {type(v).__name__}; must be a dfstab.Vehicle")
        core = _dfstab.Core.lester(
            v._json(), _real("a0", a0), _real("a1", a1), _real("xi", xi), _real("wn", wn), _real("beta_limit_deg", beta_limit_deg)
        )
        d = _real("delay", delay)
        if d != 0.0:
            core = core.with_delay(d)
        if history is not None:
            core = _with_history(core, history)
        return cls(None, Sine(), _core=core)

    @classmethod
    def ring(cls, blocks: Sequence[Any], gain: float = 1.0, gain_name: str = "k") -> "Loop":
        """A ring of blocks in signal order, closed with negative feedback (a loop file's
        ``[[block]]`` entries): each a dfstab element, a list of elements (a chain at one place),
        a :class:`Linear` block or a python-control system. The gain ``gain`` (named
        ``gain_name``) multiplies the linear blocks that close the ring into its first nonlinear
        block. ``Loop.ring([Saturation(1), Linear([1], [1, 1]), Saturation(0.5), Linear([1],
        [1, 2, 0])], gain=10)``. A ring of one nonlinear place is the ordinary loop; a longer one
        takes :meth:`limit_cycles` and :meth:`boundaries` (the ring's harmonic balance: each
        element's input amplitude in ``amplitudes``; stability by Loeb's rule on the ring) and
        :meth:`linear_stability`; the time domain refuses it naming ``block``. Bad blocks (no
        nonlinear block, an improper linear block, a bad element) are refused naming
        ``block[i]``."""
        if isinstance(blocks, (str, bytes)) or not isinstance(blocks, Sequence):
            raise TypeError(f"invalid parameter `block`: a {type(blocks).__name__}; must be a list of blocks")
        entries = [_ring_entry(i, b) for i, b in enumerate(blocks)]
        core = _dfstab.ring_core(entries, _text("gain_name", gain_name), _real("gain", gain))
        return cls(None, Sine(), _core=core)

    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike[str]]) -> "Loop":
        """The loop of a CLI loop file (``dfstab loop --template``): a transfer function or state
        space with any element, or a vehicle with bending and slosh modes and filters. Errors name
        the key and the line."""
        return cls(None, Sine(), _core=_dfstab.Core.from_toml(os.fspath(path)))

    # -- what the loop is ------------------------------------------------------------------------

    @property
    def gain(self) -> float:
        """The value of the loop's gain (``a1`` for vehicle loops)."""
        return float(self._info["gain"])

    @property
    def gain_name(self) -> str:
        """The name of the gain path (``a1`` for vehicle loops, ``k`` by default)."""
        return str(self._info["gain_name"])

    @property
    def a0(self) -> Optional[float]:
        """The attitude gain of vehicle loops."""
        a0 = self._info["a0"]
        return None if a0 is None else float(a0)

    @property
    def element(self) -> Any:
        """The nonlinear element, as the library describes it (``{"kind": "python", ...}`` for a
        python-control nonlinearity; a list of the stages for a chain)."""
        if self._python_nl is not None:
            return {"kind": "python", "object": repr(self._python_nl.obj)}
        return self._info["element"]

    @property
    def is_lester(self) -> bool:
        """Whether this is the paper's loop built by :meth:`lester`."""
        return self._info["lester"] is not None

    @property
    def _scale(self) -> float:
        return float(self._info["scale"])

    @property
    def _engine(self) -> bool:
        # A chain's element is a list of stages: never the engine alone.
        e = self.element
        return isinstance(e, dict) and bool(e.get("kind") == "engine")

    def __repr__(self) -> str:
        if self.is_lester:
            p = self._info["lester"]
            return (
                f"Loop.lester(a0={p['a0']!r}, a1={p['a1']!r}, wn={p['wn']!r}, xi={p['xi']!r}, "
                f"beta_limit_deg={p['beta_limit_deg']!r})"
            )
        return f"Loop(order={self._info['order']}, element={self.element!r}, {self.gain_name}={self.gain!r})"

    def to_dict(self) -> Dict[str, Any]:
        """What the loop is: gain, element, order, and the paper's parameters for vehicle loops."""
        return dict(self._info)

    @property
    def delay(self) -> float:
        """The loop's pure delay, s (0: none)."""
        return float(self._info["delay"])

    def with_history(self, history: Any) -> "Loop":
        """The same loop with the initial history ``history`` (samples ``(t, v)`` or a callable,
        as ``Loop(..., history=...)``) of its delayed signal."""
        new = Loop(None, Sine(), _core=_with_history(self._core, history))
        new._python_nl = self._python_nl
        return new

    def with_delay(self, delay: float) -> "Loop":
        """The same loop with the pure delay ``delay`` (s) instead of its own."""
        new = Loop(None, Sine(), _core=self._core.with_delay(_real("delay", delay)))
        new._python_nl = self._python_nl
        return new

    def margins(
        self,
        amplitude: float = 1.0,
        *,
        time: bool = False,
        t_end: float = 300.0,
        resolution: float = 1e-3,
        factor_max: float = 1000.0,
        delay_max: float = 10.0,
        max_runs: int = 80,
        exact: bool = False,
    ) -> Dict[str, Any]:
        """The linear margins (gain margins up and down in dB with their frequencies, the phase
        margin at every gain crossover, the delay margin) and the describing-function margins (the
        factor on the linear part and the extra delay at which harmonic balance first has a limit
        cycle of amplitude ratio ``sigma <= amplitude``); with ``time=True`` also the time-domain
        margins (the factor and the extra delay at which a ``t_end`` s run from the state
        disturbance ``e(0) = amplitude`` stops settling, by bisection on runs to ``resolution``,
        up to ``factor_max`` and ``delay_max``, at most ``max_runs`` runs a margin): the CLI's
        ``margins`` keys ``{"linear": ..., "describing_function": ..., "time": ...}`` (``time``
        is ``None`` unless asked for); with ``exact=True`` also the exact margins (key ``exact``:
        the factor and the extra delay where the exact picture changes, the equilibrium's crossing
        or the end of the exact orbit's branch nearest the nominal point, with the event that
        bounds the region; ``t_end``, ``resolution``, ``factor_max`` and ``delay_max`` apply to
        its seed runs and its continuation; the CLI's ``margins --exact``). ``Ctrl-C`` stops the
        runs."""
        a = _real("amplitude", amplitude)
        ex = None
        if _flag("exact", exact):
            ex = (
                _real("t_end", t_end),
                _real("resolution", resolution),
                _real("factor_max", factor_max),
                _real("delay_max", delay_max),
            )
        if not _flag("time", time):
            m: Dict[str, Any] = self._core.margins(a, None, ex)
            return m
        if isinstance(max_runs, bool) or not isinstance(max_runs, int):
            raise TypeError(f"`max_runs` must be an int, not {type(max_runs).__name__}")
        if max_runs < 0:
            raise ValueError(f"invalid parameter `max_runs` = {max_runs}: must be in [4, 1000]")
        settings = (
            _real("t_end", t_end),
            _real("resolution", resolution),
            _real("factor_max", factor_max),
            _real("delay_max", delay_max),
            max_runs,
        )
        mt: Dict[str, Any] = self._core.margins(a, settings, ex)
        return mt

    def with_gain(self, gain: float) -> "Loop":
        """The same loop at another value of its gain."""
        new = Loop(None, Sine(), _core=self._core.with_gain(_real(self.gain_name, gain)))
        new._python_nl = self._python_nl
        return new

    def linear_part(self) -> Any:
        """``L(s)`` at the loop's gain: a ``control.TransferFunction`` when python-control is
        installed, else ``(num, den)`` in descending powers."""
        num, den = self._core.linear_part()
        try:
            import control  # noqa: PLC0415
        except ImportError:
            return (num, den)
        return control.tf(num, den)

    def frequency_response(self, w: ArrayLike, *, force: bool = False) -> ComplexArray:
        """``L(jw) e^{-jw delay}`` at ``w`` rad/s (> 0), with the shape of ``w`` (at most 10^7
        frequencies unless ``force=True``)."""
        force = _flag("force", force)
        ww = _positive("w", w)
        _dfstab.check_work("frequency_response frequencies", ww.size, "points", 32, force)
        return self._core.l_jw(np.ascontiguousarray(ww.ravel()), force).reshape(ww.shape)

    # -- analyses --------------------------------------------------------------------------------

    def limit_cycles(
        self,
        every_branch: bool = False,
        *,
        amplitude: Optional[ArrayLike] = None,
        w: Optional[ArrayLike] = None,
        force: bool = False,
    ) -> LoopCase:
        """Every limit cycle ``1 + N G = 0`` at the loop's gain (eqs. (27)-(28)) with its stability,
        branch and filter-hypothesis ratio, and the figure-11 verdict: a :class:`LoopCase`
        (iterable as its ``LimitCycle`` records, each with ``amplitude`` in the element input's units,
        ``w``, ``stability``, ``branch``, ...; engine loops add ``sigma`` = amplitude / ``beta_l``
        and ``beta0_deg``; the verdict has ``kind`` and, where it names a cycle or a threshold, its
        ``amplitude`` (and ``sigma``) and ``w``, as the CLI's JSON).
        ``every_branch``: search every coexisting describing-function branch of the engine (slower).

        The search runs on a logarithmic grid, then Newton to round-off: by default the paper's box
        for the paper's loop (``sigma`` in [0.01, 5], ``w`` in [0.05, 20] rad/s) and eight decades of
        amplitude around the element's scale with the poles' and zeros' frequency range otherwise.
        ``amplitude`` (``sigma`` for the engine) and ``w`` (rad/s) replace its range and number of
        nodes by those of the given values (as python-control's amplitude list ``A``); cycles
        outside the box are not found.

        The grid is at most 10^7 nodes (10^5 for the engine and Python describing functions, about
        a millisecond each) unless ``force=True``; ``Ctrl-C`` stops the search."""
        box: Dict[str, Any] = {}
        for name, vals, lo, hi, n in (("amplitude", amplitude, "sigma_min", "sigma_max", "n_sigma"), ("w", w, "w_min", "w_max", "n_w")):
            if vals is None:
                continue
            arr = _positive(name, vals, max_ndim=1)
            if arr.size < 2 or arr.min() == arr.max():
                raise ValueError(f"invalid parameter `{name}`: needs at least two different finite values > 0")
            box.update({lo: float(arr.min()), hi: float(arr.max()), n: int(arr.size)})
        case: LoopCase = self._core.limit_cycles(_flag("every_branch", every_branch), **box, force=_flag("force", force))
        return case

    def boundaries(
        self,
        a1: Optional[ArrayLike] = None,
        *,
        gain: Optional[ArrayLike] = None,
        a1_max: Optional[float] = None,
        exact: bool = False,
    ) -> Boundaries:
        """Nonlinear stability boundaries (figures 12-13): every branch of limit cycles for gains in
        ``(0, max]`` by pseudo-arclength continuation, where the largest gain is ``max(a1)`` (or
        ``max(gain)``, or ``a1_max``; default 80). The branches carry their own continuation points
        (they fold back, so they are not sampled at the given gains).

        ``exact=True`` (the paper's loop only, :meth:`lester` or a vehicle loop of the rigid
        vehicle; the CLI's ``boundaries --exact``) adds ``exact``, the exact curves beside the
        branches (otherwise ``None``): the exact periodic orbits seeded on every branch (at
        ``a1 = 35`` where it passes, else mid-branch) and continued in ``a1`` up to the largest
        gain, an ``ExactCurve`` record with ``branches`` (each with its ``seed``, its continued
        ``branch`` of points ``gain``, ``sigma``, ``orbit`` (``w``, ``period``, ``stability``,
        ``spectral_radius``, ``events``, ``multipliers`` and, with a delay, the history over
        ``[-delay, 0]`` in the state, ``multiplier_accuracy``), its ``end``, and ``df_error``,
        the describing function's relative error in ``sigma`` and ``w`` along it),
        ``bifurcations`` (``kind``, ``point``, ``branch``, ``gain_bracket``) and ``failed_seeds``.
        The numbers are the CLI's JSON key ``exact``, bit for bit. Slow with a delay (seconds
        per curve); an initial ``history`` is refused (a periodic orbit does not depend on it)."""
        given = [x for x in (a1, gain, a1_max) if x is not None]
        if len(given) > 1:
            raise ValueError("invalid parameter `a1`: give one of a1, gain, a1_max")
        name = "a1" if a1 is not None or a1_max is not None else ("gain" if gain is not None else "a1_max")
        gmax = 80.0
        if given:
            gmax = float(np.max(_positive(name, given[0])))
        b: Boundaries = _dfstab.loop_boundaries(self._core, gmax, _flag("exact", exact))
        return b

    def linear_stability(self) -> GainStability:
        """The exact stable gains of the loop closed through the element's small-signal
        linearisation (``a1`` intervals for the paper's loop, figure 8), with every crossing.
        Relays have no small-signal gain: ``ValueError``."""
        g: GainStability = self._core.linear_stability()
        return g

    def simulate(
        self,
        t_end: float = 300.0,
        theta0_deg: Optional[float] = None,
        *,
        theta_dot0_deg_s: Optional[float] = None,
        beta0_deg: Optional[float] = None,
        beta_dot0_deg_s: Optional[float] = None,
        y_dot0: Optional[float] = None,
        near_cycle: Optional[Tuple[float, float]] = None,
        x0: Optional[Sequence[float]] = None,
        sample_dt: Optional[float] = 0.01,
        force: bool = False,
    ) -> Simulation:
        """An event-exact simulation of the nonlinear closed loop for ``t_end`` s, its outcome and
        the oscillation measured over the last half of the run (the CLI's ``simulate``).

        The start, resolved by the library for every loop as the CLI does: a vehicle loop with the
        engine (the paper's, or one from a file) starts from the initial attitude ``theta0_deg``
        (deg; default 5), rate ``theta_dot0_deg_s`` (deg/s) and normal velocity ``y_dot0`` (in/s);
        any loop from ``x0``, its linear part's state (the user's states for a state-space plant;
        default 0.01 in the first state for loops without a vehicle), or ``near_cycle=(amplitude,
        w)`` on the linearised cycle of a prediction; an engine loop's engine at ``beta0_deg`` (deg; errors name it
        ``beta_init_deg``, as the CLI's ``--beta-init-deg``) and ``beta_dot0_deg_s`` (deg/s). An argument the loop has no use for is refused (``ValueError``), not
        ignored. Samples every ``sample_dt`` s plus the states just before and after every event
        (``None``: no history). Signals: ``e`` and ``u`` (``beta_c`` too for vehicle loops, the
        same as ``e``), and ``on_stop`` for engine loops.

        At most 10^5 engine periods (of 1 rad/s for other elements) of simulated time and 10^7
        samples of history unless ``force=True``; ``Ctrl-C`` stops the run."""
        force = _flag("force", force)
        t_end = _real("t_end", t_end)
        if sample_dt is not None:
            sample_dt = _real("sample_dt", sample_dt)
            if sample_dt <= 0:
                raise ValueError(f"invalid parameter `sample_dt` = {sample_dt}: must be a finite number > 0")
        result, t, states, extra, names = self._core.simulate(
            t_end,
            _opt_real("theta0_deg", theta0_deg),
            _opt_real("theta_dot0_deg_s", theta_dot0_deg_s),
            _opt_real("y_dot0", y_dot0),
            _opt_real("beta0_deg", beta0_deg),
            _opt_real("beta_dot0_deg_s", beta_dot0_deg_s),
            _x0(x0),
            _near_cycle(near_cycle),
            sample_dt,
            force,
        )
        signals = {"e": np.ascontiguousarray(extra[:, 0]), "u": np.ascontiguousarray(extra[:, 1])}
        if self._info["vehicle"]:
            signals["beta_c"] = signals["e"]
        if self._engine:
            signals["on_stop"] = np.ascontiguousarray(extra[:, 2])
        return Simulation(
            result=result,
            t=t,
            states=states,
            state_names=tuple(names),
            signals=signals,
            scale=self._scale,
            engine=self._engine,
        )

    def orbit(
        self,
        t_end: float = 300.0,
        theta0_deg: Optional[float] = None,
        *,
        near_cycle: Optional[Tuple[float, float]] = None,
        x0: Optional[Sequence[float]] = None,
        tol: float = 1e-9,
        rtol: float = 1e-11,
        force: bool = False,
    ) -> PeriodicOrbit:
        """The exact periodic orbit near the end of a ``t_end`` s run (the CLI's ``orbit``): Newton
        on the Poincaré return map from the run's last section crossing, with the Floquet
        multipliers (a :class:`PeriodicOrbit`; ``floquet`` gives them as a complex array), and
        ``amplitudes``, every element's input amplitude (one per element of a chain or a ring,
        whose orbits are found through the chain's driver with a saltation matrix at every
        stage's event; ``[amplitude]`` for one element). The run
        starts as in :meth:`simulate` (``theta0_deg`` for vehicle loops, ``x0`` or ``near_cycle``
        for any). A run that does not settle wanders around an unstable orbit, which is then the
        one found. ``ConvergenceError`` when the run diverges or settles to the equilibrium. The
        run is limited as in :meth:`simulate` unless ``force=True``; ``Ctrl-C`` stops it."""
        force = _flag("force", force)
        o: PeriodicOrbit = self._core.orbit(
            _real("t_end", t_end),
            _opt_real("theta0_deg", theta0_deg),
            _x0(x0),
            _near_cycle(near_cycle),
            _real("tol", tol),
            _real("rtol", rtol),
            force,
        )
        return o

    def continue_orbit(
        self,
        start: float,
        stop: float,
        *,
        parameter: str = "gain",
        t_end: float = 300.0,
        force: bool = False,
    ) -> Record:
        """The exact periodic orbit a ``t_end`` s run settles near, continued by pseudo-arclength
        in ``parameter`` (``"gain"``, or ``"delay"`` for a loop with a delay) over ``[start, stop]``
        both ways from the loop's own value (the CLI's ``orbit --continue START:STOP --in
        PARAMETER``): a ``Continuation`` record with ``branches`` (each with ``points``: the
        parameter's value as ``gain``, and the exact ``orbit``, a :class:`LoopOrbit` with its
        ``multiplier_accuracy`` when the loop has a delay; and ``end``) and the located
        ``bifurcations``. Runs are limited as in :meth:`simulate` unless ``force=True``; ``Ctrl-C``
        stops it."""
        c: Record = self._core.continue_orbit(
            _real("start", start),
            _real("stop", stop),
            _text("parameter", parameter),
            _real("t_end", t_end),
            _flag("force", force),
        )
        return c

    def attractor(
        self,
        time: float = 20000.0,
        transient: float = 500.0,
        theta0_deg: Optional[float] = None,
        *,
        x0: Optional[Sequence[float]] = None,
        near_cycle: Optional[Tuple[float, float]] = None,
        rtol: float = 1e-10,
        force: bool = False,
    ) -> Record:
        """What the long motion settles on (the CLI's ``attractor``, its JSON key ``attractor``):
        an ``AttractorStudy`` record with the ``classification`` (``kind``: periodic,
        heteroclinic-cycle, quasi-periodic, chaotic, diverged, undetermined; ``reason``), the
        largest ``lyapunov`` exponent (1/s) by Benettin's pair and by tangent propagation over
        ``time`` s and its first half, the ``settled`` orbit, the period-one orbits found
        (``symmetric``, ``one_sided``), the ``return_map``, ``residences`` and amplitude
        ``bands``, from a run of ``transient + time`` s started as in :meth:`simulate`. With a
        delay the run is the delayed one (from the loop's ``history``), the orbits carry the
        history on Chebyshev nodes (``multiplier_accuracy``) and the exponents are those of the
        return map with the history on ``lyapunov.history_nodes`` nodes (``node_change``: their
        change from half as many, part of ``uncertainty``). A chain or a ring runs on the chain's
        driver (its exponent's tangent with the chain's exact monodromy). Limited as the CLI's run unless
        ``force=True``; ``Ctrl-C`` stops it."""
        st: Record = _dfstab.loop_attractor(
            self._core,
            _real("time", time),
            _real("transient", transient),
            _real("rtol", rtol),
            _opt_real("theta0_deg", theta0_deg),
            _x0(x0),
            _near_cycle(near_cycle),
            _flag("force", force),
        )
        return st

    def verify(
        self, gains: Optional[ArrayLike] = None, t_end: float = 300.0, *, a1: Optional[ArrayLike] = None, force: bool = False
    ) -> List[Record]:
        """Every limit cycle harmonic balance predicts at ``gains`` (``a1`` for vehicle loops;
        default: the loop's gain), checked in the time domain (``t_end`` s runs): stable ones run
        from their linearised cycle, unstable ones bisected for the basin threshold, each with its
        exact orbit. The paper's loop takes the CLI's ``verify --a1`` path (``VerifyRow`` records),
        any other loop the CLI's ``verify --loop`` (``LoopVerifyRow`` records). At most 10^3 gains
        and runs limited as in :meth:`simulate` unless ``force=True``; ``Ctrl-C`` stops it."""
        if gains is not None and a1 is not None:
            raise ValueError("invalid parameter `a1`: give one of gains, a1")
        g = a1 if a1 is not None else gains
        name = "a1" if a1 is not None else "gains"
        vals = [self.gain] if g is None else [float(x) for x in np.atleast_1d(_positive(name, g, max_ndim=1))]
        rows: List[Record] = list(self._core.verify(vals, _real("t_end", t_end), _flag("force", force)))
        return rows

    def report(self, out: Union[str, os.PathLike[str]] = "report/", *, gain_max: Optional[float] = None) -> Path:
        """The loop's report, the same files as ``dfstab report --loop FILE --out DIR``: its linear
        stability and root locus in the gain, ``L(jw)`` with the ``-1/N`` loci, the element's
        describing function, the limit cycles and boundaries against the gain, and a predicted
        cycle simulated with its exact orbit, every figure as SVG, PNG and CSV, ``results.json``
        and ``index.html``. Written in-process (no ``dfstab`` binary), into a staging folder beside
        ``out`` that replaces it whole once complete (a folder holding other files is refused:
        ``ValueError``); ``Ctrl-C`` leaves ``out`` as it was. Returns the path of ``index.html``."""
        return Path(self._core.report(os.fspath(out), None if gain_max is None else _real("gain_max", gain_max)))

    def describing(self) -> Union[Nonlinearity, "ControlNonlinearity"]:
        """The loop's element as a dfstab :class:`Nonlinearity` (or the wrapped python-control
        nonlinearity), for plots and :func:`describing_function`."""
        if self._python_nl is not None:
            return self._python_nl
        e = self.element
        kind = e["kind"]
        if kind == "engine":
            return Engine(xi=e["xi"], wn=e["wn"], beta_limit_deg=e["beta_limit_deg"], coupling=e["coupling"])
        if kind == "rate-limit":
            return RateLimit(rate=e["rate"])
        s = e["element"]
        k = s["kind"]
        if k == "saturation":
            return Saturation(limit=s["breakpoint"], slope=s["slope"])
        if k == "dead-zone":
            return DeadZone(half_width=s["half_width"], slope=s["slope"])
        if k == "relay":
            return Relay(level=s["level"])
        if k == "relay-hysteresis":
            return RelayHysteresis(level=s["level"], half_width=s["half_width"])
        if k == "backlash":
            return Backlash(half_gap=s["half_gap"], slope=s["slope"])
        if k == "table":
            return Table(points=s["points"])
        if k == "polynomial":
            return Polynomial(coefficients=s["coefficients"], input_offset=s["input_offset"], output_offset=s["output_offset"])
        if k == "three-level-relay":
            return ThreeLevelRelay(level=s["level"], half_width=s["half_width"], input_offset=s["input_offset"], output_offset=s["output_offset"])
        if k == "asymmetric-saturation":
            return AsymmetricSaturation(
                lower=s["lower"], upper=s["upper"], slope=s["slope"], input_offset=s["input_offset"], output_offset=s["output_offset"]
            )
        return Sine()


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


from . import plot  # noqa: E402 (needs the names above; matplotlib is imported only when drawing)
