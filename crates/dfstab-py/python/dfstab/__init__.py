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

# The package is split along its jobs into private modules; this one gathers the public API.
from . import _dfstab
from ._checks import ArrayLike, ComplexArray, FloatArray
from ._dfstab import ConvergenceError, InternalError
from ._describing import BiasedDf, biased_describing_function, describing_function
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
from ._loop import Loop
from ._record import Record
from ._report import report
from ._results import (
    Boundaries,
    Branch,
    GainStability,
    LimitCycles,
    LinearStability,
    LoopCase,
    LoopOrbit,
    PeriodicOrbit,
    Simulation,
)
from ._ring import Linear
from ._vehicle import Vehicle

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

# The public names are documented, printed and pickled as `dfstab.X`, wherever they are defined.
for _name in __all__:
    _obj = globals()[_name]
    if getattr(_obj, "__module__", "") in ("dfstab._elements", "dfstab._describing", "dfstab._vehicle", "dfstab._loop", "dfstab._report"):
        _obj.__module__ = "dfstab"
del _name, _obj

from . import plot  # noqa: E402 (needs the names above; matplotlib is imported only when drawing)
