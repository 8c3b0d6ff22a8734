"""The feedback loop (:class:`Loop`): a linear part affine in a gain and a nonlinear element, with
every analysis of it."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dfstab
from ._checks import ArrayLike, ComplexArray, _flag, _near_cycle, _opt_real, _positive, _real, _text, _x0
from ._describing import describing_function
from ._elements import (
    AsymmetricSaturation,
    Backlash,
    ControlNonlinearity,
    DeadZone,
    Engine,
    Nonlinearity,
    Polynomial,
    RateLimit,
    Relay,
    RelayHysteresis,
    Saturation,
    Sine,
    Table,
    ThreeLevelRelay,
)
from ._plant import _plant, _ss_to_tf
from ._record import Record
from ._results import Boundaries, GainStability, LoopCase, PeriodicOrbit, Simulation
from ._ring import _ring_entry
from ._vehicle import Vehicle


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
            import control  # type: ignore[import-untyped]  # noqa: PLC0415 (optional dependency)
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
