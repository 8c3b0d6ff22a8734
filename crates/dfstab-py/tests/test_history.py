"""A user's initial history of a delayed loop (issue 23): ``Loop(..., delay=..., history=...)`` with
samples ``(t, v)`` or a callable, against the closed-form first interval of a delayed first-order
loop; the callable is sampled in Rust to its stated tolerance; bad histories are refused naming
``history``, and the analyses whose runs start from their own states refuse one."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dfstab

# x' = -x + u, e = -x, u = e(t - tau) (a saturation that never saturates): over [0, tau] the
# delayed input is the history h(t - tau), so x(t) = x0 e^{-t} + int_0^t e^{-(t - s)} h(s - tau) ds.
TAU = 0.5
X0 = 0.2


def _loop(history: object) -> dfstab.Loop:
    return dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Saturation(100.0), delay=TAU, history=history)


def test_samples_drive_the_first_interval_as_the_closed_form() -> None:
    # h linear from 1 at -tau to -1 at 0: h(s - tau) = 1 - 4 s on [0, tau].
    loop = _loop(([-TAU, 0.0], [1.0, -1.0]))
    r = loop.simulate(t_end=TAU, x0=[X0], sample_dt=0.05)
    t = r.t
    # int_0^t e^{-(t-s)} (1 - 4 s) ds = (1 - e^{-t}) - 4 (t - 1 + e^{-t}).
    exact = X0 * np.exp(-t) + (1.0 - np.exp(-t)) - 4.0 * (t - 1.0 + np.exp(-t))
    np.testing.assert_allclose(r.states[:, 0], exact, atol=1e-9)
    # The held start is another run.
    held = dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Saturation(100.0), delay=TAU)
    assert abs(held.simulate(t_end=TAU, x0=[X0], sample_dt=0.05).states[-1, 0] - exact[-1]) > 0.02


def test_a_callable_is_sampled_to_its_tolerance() -> None:
    # h(t) = cos(2 t): int_0^t e^{-(t-s)} cos(2 (s - tau)) ds in closed form.
    calls = []

    def h(t: float) -> float:
        calls.append(t)
        return math.cos(2.0 * t)

    loop = _loop(h)
    # Sampled once, before any run: no callback during the integration.
    n = len(calls)
    assert n > 65 and min(calls) == -TAU and max(calls) == 0.0
    r = loop.simulate(t_end=TAU, x0=[X0], sample_dt=0.05)
    assert len(calls) == n
    t = r.t

    def conv(t: np.ndarray) -> np.ndarray:
        # int e^{s} cos(2 s - 2 tau) ds = e^{s} (cos(2s - 2tau) + 2 sin(2s - 2tau)) / 5.
        f = lambda s: np.exp(s) * (np.cos(2 * s - 2 * TAU) + 2 * np.sin(2 * s - 2 * TAU)) / 5.0
        return np.exp(-t) * (f(t) - f(0.0))

    exact = X0 * np.exp(-t) + conv(t)
    # The interpolant is within 1e-9 of h (relative to max(1, |h|)): so is the response.
    np.testing.assert_allclose(r.states[:, 0], exact, atol=2e-9)


def test_bad_histories_are_refused_naming_history() -> None:
    for h in [
        ([-0.2, 0.0], [0.0, 1.0]),  # does not cover [-tau, 0]
        ([-TAU, 0.0], [0.0]),  # lengths
        ([-TAU, -0.3, -0.4, 0.0], [0.0, 1.0, 2.0, 3.0]),  # not increasing
        ([-TAU, 0.5], [0.0, 1.0]),  # after the start
        ([-TAU, 0.0], [0.0, math.nan]),  # not finite
        (lambda t: 0.0 if t < -0.2 else 1.0),  # a jump: give it as samples
        (lambda t: math.nan),
        "soon",
    ]:
        with pytest.raises(ValueError, match="history"):
            _loop(h)
    # A history needs a delay.
    with pytest.raises(ValueError, match="history"):
        dfstab.Loop(([1.0], [1.0, 1.0]), dfstab.Saturation(1.0), history=([-1.0, 0.0], [0.0, 1.0]))
    # The callable's own exception comes through.
    def boom(t: float) -> float:
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        _loop(boom)


def test_analyses_with_their_own_starts_refuse_a_history() -> None:
    loop = _loop(([-TAU, 0.0], [1.0, -1.0]))
    with pytest.raises(ValueError, match="history"):
        loop.margins(time=True)
    with pytest.raises(ValueError, match="history"):
        loop.verify()
    # The frequency-domain margins do not run the time domain: no refusal.
    assert "linear" in loop.margins()
    # The paper's loop takes the engine command's history in rad.
    lp = dfstab.Loop.lester(delay=0.02, history=([-0.02, 0.0], [0.0, 0.01]))
    assert lp.simulate(t_end=5.0).result.t_final == pytest.approx(5.0)
