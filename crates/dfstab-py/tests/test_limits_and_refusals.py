"""The Python bad-input corpus (issue 22 item 10): every case raises exactly one typed exception
(``TypeError`` for a value of the wrong kind, ``ValueError`` for a wrong value, shape or too much
work) whose message names the parameter; the library's work limits apply, and ``force=True``
goes past them.

Before this corpus, ``a0='20'`` was read as 20, complex amplitudes lost their imaginary part, a
discrete-time python-control system was analysed as continuous, a MIMO one was cut to its first
element, and 5e7 amplitudes aborted the interpreter on a 14.7 GB allocation."""

from __future__ import annotations

from typing import Any, Callable, List, Tuple, Type

import numpy as np
import pytest

import dfstab

control = pytest.importorskip("control")

PLANT = ([1.0], [1.0, 3.0, 2.0, 0.0])  # 1/(s (s + 1) (s + 2))


def lester() -> dfstab.Loop:
    return dfstab.Loop.lester()


def sat_loop() -> dfstab.Loop:
    return dfstab.Loop(PLANT, dfstab.Saturation(limit=1.0), gain=8.0)


# (id, call, exception, text the message must contain)
CASES: List[Tuple[str, Callable[[], Any], Type[Exception], str]] = [
    # strings, complex numbers and bools where real numbers belong
    ("a0 as a string", lambda: dfstab.Loop.lester(a0="20"), TypeError, "`a0`"),  # type: ignore[arg-type]
    ("a1 complex", lambda: dfstab.Loop.lester(a1=35 + 1j), TypeError, "`a1`"),  # type: ignore[arg-type]
    ("wn a bool", lambda: dfstab.Loop.lester(wn=True), TypeError, "`wn`"),
    ("vehicle not a Vehicle", lambda: dfstab.Loop.lester(vehicle="max-q"), TypeError, "`vehicle`"),  # type: ignore[arg-type]
    ("element field a string", lambda: dfstab.Saturation(limit="1"), TypeError, "`limit`"),  # type: ignore[arg-type]
    ("engine coupling not text", lambda: dfstab.Engine(coupling=3), TypeError, "`coupling`"),  # type: ignore[arg-type]
    ("vehicle field a string", lambda: dfstab.Vehicle(**{**dfstab.Vehicle.max_q().to_dict(), "control_force": "1"}), TypeError, "`control_force`"),
    ("complex amplitudes", lambda: dfstab.describing_function(dfstab.Saturation(), [1 + 1j, 2.0]), TypeError, "`amplitude`"),
    ("complex scalar amplitude", lambda: dfstab.Saturation().describing_function(2 + 0j), TypeError, "`amplitude`"),
    ("string amplitudes", lambda: dfstab.describing_function(dfstab.Saturation(), ["1", "2"]), TypeError, "`amplitude`"),
    ("mixed object amplitudes", lambda: dfstab.describing_function(dfstab.Saturation(), np.array([1.0, "2"], dtype=object)), TypeError, "`amplitude`"),
    ("a string for amplitude", lambda: dfstab.describing_function(dfstab.Saturation(), "1.5"), TypeError, "`amplitude`"),
    ("complex w", lambda: dfstab.describing_function(dfstab.Engine(), 0.5, 1 + 2j), TypeError, "`w`"),
    ("gain a string", lambda: dfstab.Loop(PLANT, dfstab.Saturation(), gain="8"), TypeError, "`gain`"),  # type: ignore[arg-type]
    ("coefficients as strings", lambda: dfstab.Loop((["1"], ["1", "1"]), dfstab.Saturation()), TypeError, "`num`"),
    ("complex coefficients", lambda: dfstab.Loop(([1.0], [1.0, 1j]), dfstab.Saturation()), TypeError, "`den`"),
    ("plant a string", lambda: dfstab.Loop("1/s", dfstab.Saturation()), TypeError, "`plant`"),
    ("plant a frequency response", lambda: dfstab.Loop(control.frd([1.0, 0.5], [1.0, 2.0]), dfstab.Saturation()), TypeError, "`plant`"),
    ("nonlinearity without a describing function", lambda: dfstab.Loop(PLANT, object()), TypeError, "`nonlinearity`"),
    ("t_end a string", lambda: lester().simulate(t_end="300"), TypeError, "`t_end`"),  # type: ignore[arg-type]
    ("theta0 complex", lambda: lester().simulate(theta0_deg=5j), TypeError, "`theta0_deg`"),  # type: ignore[arg-type]
    ("every_branch a string", lambda: lester().limit_cycles("yes"), TypeError, "`every_branch`"),  # type: ignore[arg-type]
    ("force a string", lambda: lester().simulate(force="no"), TypeError, "`force`"),  # type: ignore[arg-type]
    ("gain None", lambda: lester().with_gain(None), TypeError, "`a1`"),  # type: ignore[arg-type]
    ("x0 strings", lambda: sat_loop().simulate(x0=["a", "b", "c"]), TypeError, "`x0`"),
    ("element input a string", lambda: dfstab.Saturation()("1"), TypeError, "`x`"),
    ("report beta a string", lambda: dfstab.report(beta_limit_deg="90"), TypeError, "`beta_limit_deg`"),  # type: ignore[arg-type]
    # NaN, infinities, values out of range
    ("a0 NaN", lambda: dfstab.Loop.lester(a0=float("nan")), ValueError, "`a0`"),
    ("a0 negative", lambda: dfstab.Loop.lester(a0=-20), ValueError, "`a0`"),
    ("a1 zero", lambda: dfstab.Loop.lester(a1=0), ValueError, "`a1`"),
    ("a1 infinite", lambda: dfstab.Loop.lester(a1=float("inf")), ValueError, "`a1`"),
    ("with_gain a1 zero", lambda: lester().with_gain(0.0), ValueError, "`a1`"),
    ("element limit NaN", lambda: dfstab.Saturation(limit=float("nan")), ValueError, "`limit`"),
    # shaped elements (issue 24 item 5), each refused naming its key
    ("table empty", lambda: dfstab.Table(points=[]), ValueError, "`points`"),
    ("table not increasing", lambda: dfstab.Table(points=[(0, 0), (1, 1), (0.5, 2)]), ValueError, "increasing"),
    ("table too many points", lambda: dfstab.Table(points=[(i, 0) for i in range(17)]), ValueError, "`points`"),
    ("table point NaN", lambda: dfstab.Table(points=[(0, float("nan")), (1, 1)]), ValueError, "`points`"),
    ("polynomial empty", lambda: dfstab.Polynomial(coefficients=[]), ValueError, "`coefficients`"),
    ("polynomial degree 16", lambda: dfstab.Polynomial(coefficients=[1.0] * 17), ValueError, "`coefficients`"),
    ("polynomial coefficient inf", lambda: dfstab.Polynomial(coefficients=[0.0, float("inf")]), ValueError, "`coefficients`"),
    ("asymmetric lower >= upper", lambda: dfstab.AsymmetricSaturation(lower=1.0, upper=0.5), ValueError, "`lower`"),
    ("three-level half-width 0", lambda: dfstab.ThreeLevelRelay(half_width=0.0), ValueError, "`half_width`"),
    ("offset NaN", lambda: dfstab.ThreeLevelRelay(input_offset=float("nan")), ValueError, "`input_offset`"),
    ("amplitude NaN", lambda: dfstab.describing_function(dfstab.Saturation(), [1.0, float("nan")]), ValueError, "`amplitude`"),
    ("amplitude negative", lambda: dfstab.describing_function(dfstab.Saturation(), [1.0, -1.0]), ValueError, "`amplitude`"),
    ("t_end infinite", lambda: lester().simulate(t_end=float("inf")), ValueError, "`t_end`"),
    ("t_end negative", lambda: lester().simulate(t_end=-1.0), ValueError, "`t_end`"),
    ("sample_dt zero", lambda: lester().simulate(sample_dt=0.0), ValueError, "`sample_dt`"),
    ("engine wn above the describing function's domain", lambda: dfstab.Loop.lester(wn=100.0).limit_cycles(), ValueError, "`wn`"),
    ("verify gains NaN", lambda: lester().verify([35.0, float("nan")]), ValueError, "`gains`"),
    # python-control systems: continuous-time SISO only
    ("discrete-time tf", lambda: dfstab.Loop(control.tf([1.0], [1.0, -0.5], 0.1), dfstab.Saturation()), ValueError, "discrete-time"),
    ("discrete-time ss", lambda: dfstab.Loop(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True), dfstab.Saturation()), ValueError, "discrete-time"),
    ("MIMO ss", lambda: dfstab.Loop(control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))), dfstab.Saturation()), ValueError, "SISO"),
    ("MIMO tf", lambda: dfstab.Loop(control.tf([[[1.0]], [[2.0]]], [[[1.0, 1.0]], [[1.0, 2.0]]]), dfstab.Saturation()), ValueError, "SISO"),
    # wrong shapes
    ("num 2-d", lambda: dfstab.Loop(([[1.0, 2.0], [3.0, 4.0]], [1.0, 2.0, 3.0]), dfstab.Saturation()), ValueError, "`num`"),
    ("A not square", lambda: dfstab.Loop((np.ones((2, 3)), [1.0, 1.0], [1.0, 1.0], 0.0), dfstab.Saturation()), ValueError, "`A`"),
    ("B two inputs", lambda: dfstab.Loop((-np.eye(2), np.eye(2), [1.0, 0.0], 0.0), dfstab.Saturation()), ValueError, "`B`"),
    ("D not 1 x 1", lambda: dfstab.Loop((-np.eye(2), [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]), dfstab.Saturation()), ValueError, "`D`"),
    ("empty den", lambda: dfstab.Loop(([1.0], []), dfstab.Saturation()), ValueError, "`den`"),
    ("ragged coefficients", lambda: dfstab.Loop(([1.0], [[1.0], [1.0, 2.0]]), dfstab.Saturation()), ValueError, "`den`"),
    ("x0 2-d", lambda: sat_loop().simulate(x0=np.zeros((3, 1))), ValueError, "`x0`"),
    ("x0 wrong length", lambda: sat_loop().simulate(x0=[0.1]), ValueError, "`x0`"),
    ("amplitude grid 2-d", lambda: lester().limit_cycles(amplitude=np.ones((3, 3))), ValueError, "`amplitude`"),
    ("near_cycle one number", lambda: lester().simulate(near_cycle=(1.0,)), ValueError, "`near_cycle`"),  # type: ignore[arg-type]
    ("w does not broadcast", lambda: dfstab.describing_function(dfstab.Engine(), np.ones(3), np.ones(4)), ValueError, "`w`"),
    ("paper-loop start on another loop", lambda: sat_loop().simulate(theta0_deg=1.0), ValueError, "`theta0_deg`"),
    ("paper-loop x0", lambda: lester().orbit(x0=[0.1]), ValueError, "`x0`"),
    # work over the library's limits (counted before anything is allocated)
    ("5e7 amplitudes", lambda: dfstab.describing_function(dfstab.Saturation(), np.broadcast_to(1.0, (5 * 10**7,))), ValueError, "over the limit"),
    ("broadcast grid of 10^8 points", lambda: dfstab.describing_function(dfstab.Engine(), np.ones((10**4, 1)), np.ones(10**4)), ValueError, "10000 x 10000"),
    ("element output of 2e7 inputs", lambda: dfstab.Saturation()(np.broadcast_to(0.5, (2 * 10**7,))), ValueError, "over the limit"),
    ("frequency response of 2e7 points", lambda: sat_loop().frequency_response(np.broadcast_to(1.0, (2 * 10**7,))), ValueError, "over the limit"),
    ("engine grid of 1.1e7 nodes", lambda: lester().limit_cycles(amplitude=np.geomspace(0.01, 5, 10**5)), ValueError, "limit_cycles grid"),
    ("simulated time of 5e8 engine periods", lambda: lester().simulate(t_end=1.5e9), ValueError, "engine periods"),
    ("history of 3e9 samples", lambda: lester().simulate(t_end=3e5, sample_dt=1e-4), ValueError, "samples"),
    ("orbit of a 1e9 s run", lambda: lester().orbit(t_end=1e9), ValueError, "engine periods"),
    ("verify at 2000 gains", lambda: lester().verify(np.linspace(1.0, 50.0, 2000)), ValueError, "over the limit"),
    # Every coexisting engine branch costs steady-state scans growing with wn (issue 22 item 16's
    # fuzz input: `--all-branches` at a large wn ran for minutes); refused as the CLI does.
    ("every branch of a fast engine", lambda: dfstab.Loop.lester(a0=20, a1=35, wn=20, xi=0.4, beta_limit_deg=90).limit_cycles(every_branch=True), ValueError, "steady-state scans"),
]


@pytest.mark.parametrize("call,exc,text", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_raises_one_typed_exception_naming_it(call: Callable[[], Any], exc: Type[Exception], text: str) -> None:
    with pytest.raises(Exception) as info:
        call()
    # Exactly the expected type (a ValueError is not a TypeError, nor the reverse).
    assert type(info.value) is exc, f"{type(info.value).__name__}: {info.value}"
    msg = str(info.value)
    assert text in msg, msg
    assert "\n" not in msg.strip(), msg


def test_refusals_over_a_limit_say_how_to_force() -> None:
    with pytest.raises(ValueError, match=r"force=True"):
        lester().simulate(t_end=1.5e9)


def test_force_goes_past_a_work_limit() -> None:
    # A python-control describing function costs an unknown time per call, so its grid is held to
    # the limit of slow points (10^5): 317 x 317 nodes are refused, and run with force=True. The
    # loop 8/(s (s + 1) (s + 2)) with a unit saturation has its cycle where N(A) = 6/8 (the
    # phase crossover at w = sqrt(2), |L| = 8/6 there), the same with and without forcing.
    lp = dfstab.Loop(PLANT, control.saturation_nonlinearity(1.0), gain=8.0)
    grid = dict(amplitude=np.geomspace(0.05, 50.0, 317), w=np.geomspace(0.1, 10.0, 317))
    with pytest.raises(ValueError, match="over the limit"):
        lp.limit_cycles(**grid)
    case = lp.limit_cycles(**grid, force=True)
    cycles = list(case)
    assert len(cycles) == 1
    assert abs(cycles[0].w - np.sqrt(2.0)) < 1e-6
    n = complex(dfstab.Saturation(limit=1.0).describing_function(cycles[0].amplitude))
    assert abs(n.real - 6.0 / 8.0) < 1e-6 and abs(n.imag) < 1e-12
    assert dfstab.describing_function(dfstab.Saturation(), np.ones(4), force=True).shape == (4,)


def test_numpy_scalars_and_integer_arrays_are_real_numbers() -> None:
    # The checks refuse the wrong kinds of value, not the right ones in another dress.
    a = dfstab.Loop.lester(a0=np.float32(20.0), a1=np.int64(35), wn=np.array(2.0))
    assert a.gain == 35.0 and a.a0 == 20.0
    assert dfstab.describing_function(dfstab.Relay(), np.array([1, 2, 4])).dtype == np.complex128
    assert dfstab.Loop((np.array([1]), [1, 3, 2, 0]), dfstab.Saturation(), gain=np.float64(8)).gain == 8.0


def test_exceptions_are_ordinary_exceptions() -> None:
    # A panic inside the library becomes dfstab.InternalError, which `except Exception` catches
    # (pyo3's PanicException is a BaseException); Ctrl-C stays a KeyboardInterrupt.
    assert issubclass(dfstab.InternalError, RuntimeError)
    assert not issubclass(dfstab.InternalError, dfstab.ConvergenceError)
    assert "InternalError" in dfstab.__all__


def test_shaped_elements_match_the_library() -> None:
    # A table through a saturation's corners is that saturation; the biased cycle carries its bias.
    import math

    t = dfstab.Table(points=[(-2, -1), (-1, -1), (1, 1), (2, 1)])
    for a in (0.5, 1.5, 4.0):
        assert abs(t.describing_function(a) - dfstab.Saturation().describing_function(a)) < 1e-12
    r = dfstab.ThreeLevelRelay(level=1.5, half_width=0.4)
    assert abs(r.describing_function(2.0).real - 4 * 1.5 / (math.pi * 2.0) * math.sqrt(1 - 0.04)) < 1e-13
    assert abs(dfstab.Polynomial([0, 0, 0, 1]).describing_function(2.0).real - 3.0) < 1e-13
    lp = dfstab.Loop(([7.0], [1.0, 3.0, 2.0, 0.0]), dfstab.AsymmetricSaturation(lower=-0.5, upper=1.0))
    rows = list(lp.limit_cycles())
    assert len(rows) == 1 and abs(rows[0].bias + 0.0574875784) < 1e-8


def test_the_default_start_is_scaled_to_the_loop() -> None:
    # A realisation with a large output matrix (as a high-order Pade delay's companion form, whose
    # C is near 1e16) put e(0) at 0.01 |c_1| from the old fixed start x0 = 0.01 (issue 22 item 4):
    # the default start is now the library's TimeLoop::default_start, |e(0)| = 0.01.
    control = pytest.importorskip("control")
    sys = control.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1e6, 0.0]], [[0.0]])
    sim = dfstab.Loop(sys, dfstab.Saturation(limit=1.0), gain=1.0).simulate(t_end=1.0)
    assert sim.states[0, 0] == pytest.approx(0.01 / 1e6, rel=1e-15)
    assert abs(sim.signals["e"][0]) == pytest.approx(0.01, rel=1e-15)
