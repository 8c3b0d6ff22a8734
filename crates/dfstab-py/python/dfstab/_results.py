"""The result classes that add something to the library's records (``_record``): iteration over
the cycles of a :class:`LoopCase` and over the branches of :class:`Boundaries`, a stability test on
:class:`GainStability`, array columns of a :class:`Branch`, the Floquet multipliers of a
:class:`PeriodicOrbit` as a complex array, and :class:`Simulation`, a run with its history. The
native module builds a record of one of these classes for the library struct of the same name."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from ._record import Record

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

__all__ = [
    "Boundaries",
    "Branch",
    "GainStability",
    "LimitCycles",
    "LinearStability",
    "LoopCase",
    "PeriodicOrbit",
    "LoopOrbit",
    "Simulation",
]


# ------------------------------------------------------------------------------------------------


class LimitCycles(Record):
    """The limit cycles found at one gain (``cycles``, a list of ``LimitCycle`` records with
    ``sigma``, ``amplitude``, ``w``, ``stability``, ``branch``, ``harmonic_ratio``, ...), with the
    number of ``candidates`` of the grid search and of ``unconverged`` ones. Iterable and
    indexable as the list of cycles."""

    def __iter__(self) -> Iterator[Record]:
        it: Iterator[Record] = iter(self.cycles)
        return it

    def __len__(self) -> int:
        return len(self.cycles)

    def __getitem__(self, i: int) -> Record:
        c: Record = self.cycles[i]
        return c


class LoopCase(Record):
    """Harmonic balance at one gain (the library's ``LoopCase``): ``gain``, ``linearly_stable``
    (``None`` where the element has no linearisation), the figure-11 ``verdict`` (a record with its
    ``kind``: ``stable``, ``stable_below``, ``stable_limit_cycle``, ``divergent``),
    ``unsettled`` (the nodes of the search's table where a chain had no periodic steady state of
    the input's period, so no describing function; 0 for a single element and a ring) and
    ``limit_cycles`` (:class:`LimitCycles`). Iterable and indexable as the list of cycles."""

    @property
    def cycles(self) -> List[Record]:
        """The limit cycles (``LimitCycle`` records)."""
        c: List[Record] = list(self.limit_cycles.cycles)
        return c

    def __iter__(self) -> Iterator[Record]:
        it: Iterator[Record] = iter(self.limit_cycles.cycles)
        return it

    def __len__(self) -> int:
        return len(self.limit_cycles.cycles)

    def __getitem__(self, i: int) -> Record:
        c: Record = self.limit_cycles.cycles[i]
        return c


def _of_point(p: Any, name: str) -> Any:
    """A column of a branch point: its own field, else its exact orbit's (``orbit.w``,
    ``orbit.stability`` on the points of an exact branch)."""
    if name in p.field_names():
        return getattr(p, name)
    return getattr(p.orbit, name)


class Branch(Record):
    """One branch of limit cycles along the gain (the library's ``Branch``): its continuation
    ``points`` (records with ``a1`` = the gain, ``sigma``, ``w``, ``stability``, ``branch`` and
    ``amplitudes``, every nonlinear element's input amplitude: ``[sigma * scale]`` for one element,
    one per place for a ring, every element along a chain; empty where a ring's place has no
    describing function or a chain no periodic steady state there) and how it ``start``s and
    ``end``s; the columns as arrays through the properties. A branch of exact orbits
    (:meth:`Loop.continue_orbit`, ``Loop.boundaries(exact=True).exact``) has the same class:
    its points carry ``gain``, ``sigma`` (``None``, ``nan`` in the column, where the element
    has none) and the ``orbit``, whose ``w`` and ``stability`` are the columns."""

    @property
    def gain(self) -> FloatArray:
        """The gain of every point (``a1`` for vehicle loops)."""
        return np.array([p.a1 if "a1" in p.field_names() else p.gain for p in self.points], dtype=np.float64)

    a1 = gain

    @property
    def sigma(self) -> FloatArray:
        """``sigma = amplitude/scale`` of every point."""
        return np.array([np.nan if p.sigma is None else p.sigma for p in self.points], dtype=np.float64)

    @property
    def w(self) -> FloatArray:
        """The frequency of every point, rad/s."""
        return np.array([_of_point(p, "w") for p in self.points], dtype=np.float64)

    @property
    def stability(self) -> Tuple[str, ...]:
        """The stability of every point."""
        return tuple(str(_of_point(p, "stability")) for p in self.points)


class Boundaries(Record):
    """Nonlinear stability boundaries (figures 12-13): every :class:`Branch` of limit cycles for
    gains in ``(0, gain_max]`` by pseudo-arclength continuation, the linear crossings
    ``linear_gains`` (where branches start at ``sigma -> 0``), the amplitude ``scale``
    (amplitude = ``sigma * scale``) and ``unsettled`` (the nodes of the search's table where a
    chain had no periodic steady state of the input's period: the search that seeds the branches
    skips them; 0 for a single element and a ring). Iterable as the branches."""

    def __iter__(self) -> Iterator[Branch]:
        it: Iterator[Branch] = iter(self.branches)
        return it

    def __len__(self) -> int:
        return len(self.branches)


class GainStability(Record):
    """The exact stable gains of the loop closed through the element's small-signal
    linearisation (the library's ``GainStability``): ``stable`` intervals ``(lo, hi)`` (``hi =
    None``: unbounded) and every crossing (``crossings``) of a root over the imaginary axis."""

    @property
    def gain_name(self) -> str:
        """The gain's name (the library's field ``gain``)."""
        return str(self.gain)

    def is_stable(self, gain: float) -> bool:
        """Whether the linearised loop is stable at ``gain``."""
        return any(lo < gain and (hi is None or gain < hi) for lo, hi in self.stable)


# The names of the previous releases.
LinearStability = GainStability


@dataclass(frozen=True)
class Simulation:
    """A time simulation of the nonlinear closed loop: samples ``t`` (s) and ``states`` (one row
    per sample; columns ``state_names``), extra ``signals`` (``beta_c`` rad and ``on_stop`` for the
    paper's loop; ``e`` and ``u`` for other loops), and ``result``, the library's record of the run
    (``outcome``: ``equilibrium``, ``limit_cycle``, ``oscillation``, ``diverged``, and the measured
    oscillation; the CLI's JSON). ``outcome``, ``sigma``, ``amplitude``, ``w`` and ``period`` are
    read from it."""

    result: Record
    t: FloatArray = field(repr=False)
    states: FloatArray = field(repr=False)
    state_names: Tuple[str, ...] = field(repr=False)
    signals: Dict[str, FloatArray] = field(repr=False)
    scale: float = field(repr=False, default=1.0)
    engine: bool = field(repr=False, default=False)

    @property
    def outcome(self) -> str:
        """How the run ended."""
        return str(self.result.outcome)

    @property
    def w(self) -> Optional[float]:
        """The measured frequency, rad/s."""
        w: Optional[float] = self.result.w
        return w

    @property
    def period(self) -> Optional[float]:
        """The measured period, s."""
        p: Optional[float] = self.result.period
        return p

    @property
    def amplitude(self) -> Optional[float]:
        """The measured amplitude of the element's input (rad of ``beta_c`` for the engine)."""
        r = self.result
        if "amplitude" in r.field_names():
            a: Optional[float] = r.amplitude
            return a
        s = r.sigma
        return None if s is None else s * self.scale

    @property
    def sigma(self) -> Optional[float]:
        """``amplitude/beta_l`` (engine loops; ``None`` otherwise)."""
        r = self.result
        if "sigma" in r.field_names():
            s: Optional[float] = r.sigma
            return s
        a = r.amplitude
        return None if a is None or not self.engine else a / self.scale

    def to_dict(self) -> Dict[str, Any]:
        """The run as plain data (the history as lists)."""
        return {
            "result": self.result.to_dict(),
            "t": self.t.tolist(),
            "states": self.states.tolist(),
            "state_names": list(self.state_names),
            "signals": {k: v.tolist() for k, v in self.signals.items()},
        }


class PeriodicOrbit(Record):
    """An exact periodic orbit of the nonlinear loop (the library's ``PeriodicOrbit``): ``period``
    s, ``w`` rad/s, the amplitude, the Floquet ``multipliers``, ``spectral_radius`` and the
    ``stability`` they give."""

    @property
    def floquet(self) -> ComplexArray:
        """The Floquet multipliers as a complex array."""
        m = self.multipliers
        if isinstance(m, np.ndarray) and m.ndim == 2:
            return np.ascontiguousarray(m[:, 0] + 1j * m[:, 1])
        return np.array([complex(x.re, x.im) if isinstance(x, Record) else complex(x["re"], x["im"]) for x in m], dtype=np.complex128)


class LoopOrbit(PeriodicOrbit):
    """An exact periodic orbit of any loop (the library's ``LoopOrbit``, what :meth:`Loop.orbit`
    returns): the :class:`PeriodicOrbit` fields, the state on the section, and for an engine loop
    the engine's measured quantities (``sigma``, ``beta0_deg``, ``stop_fraction``, ...)."""
