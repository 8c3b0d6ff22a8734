"""The dual-input (biased) describing function from Python (issue 24 item 5,
``dfstab.biased_describing_function``): a memoryless element's closed form against a quadrature
written here; a chain's exact steady state (a rate limit then a saturation) against a fixed-step
run written here; a chain of one memoryless element by its steady state against its closed form;
broadcasting and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dfstab


def quadrature(f, bias: float, amplitude: float, m: int = 200_000):  # type: ignore[no-untyped-def]
    """``(N_A, F0)`` of the memoryless map ``f`` under ``bias + amplitude sin(theta)``: the
    midpoint rule on ``m`` equal steps of one period (spectral for smooth ``f``; for a kinked
    ``f``, second order: about ``1e-10`` at ``m = 2e5``)."""
    th = (np.arange(m) + 0.5) * (2.0 * math.pi / m)
    y = f(bias + amplitude * np.sin(th))
    mean = float(np.mean(y))
    g = 2.0 * float(np.mean(y * np.sin(th))) / amplitude
    h = 2.0 * float(np.mean(y * np.cos(th))) / amplitude
    return complex(g, h), mean


def test_an_asymmetric_saturation_is_its_quadrature() -> None:
    el = dfstab.AsymmetricSaturation(lower=-0.5, upper=1.0)
    bias = np.array([-0.3, 0.0, 0.2, 0.7])
    amplitude = np.array([0.4, 1.5, 2.0, 3.0])
    r = dfstab.biased_describing_function(el, bias, amplitude)
    assert r.n.shape == (4,) and r.n.dtype == np.complex128 and r.mean.dtype == np.float64
    for i in range(4):
        n, mean = quadrature(lambda x: np.clip(x, -0.5, 1.0), bias[i], amplitude[i])
        assert abs(r.n[i] - n) < 1e-9, (i, r.n[i], n)
        assert abs(r.mean[i] - mean) < 1e-9, (i, r.mean[i], mean)
    # Unbiased and symmetric: the ordinary describing function, no mean.
    sat = dfstab.Saturation(limit=1.0)
    s = dfstab.biased_describing_function(sat, 0.0, 2.0)
    assert s.n.shape == ()
    assert abs(complex(s.n) - complex(dfstab.describing_function(sat, 2.0))) < 1e-15
    assert abs(float(s.mean)) < 1e-15


def fine_chain(bias: float, amplitude: float, w: float, rate: float, limit: float):  # type: ignore[no-untyped-def]
    """A rate limit ``rate`` then a saturation ``limit`` under ``bias + amplitude sin(w t)`` from
    rest, by exact steps of the rate limiter on a fine grid (the limiter's output moves towards
    its input by at most ``rate dt`` a step): the last of 12 periods' ``(N_A, F0)`` by the
    midpoint rule."""
    m = 100_000
    period = 2.0 * math.pi / w
    dt = period / m
    step = rate * dt
    y = 0.0
    for k in range(12):
        t = (k * m + np.arange(m) + 1.0) * dt
        xs = (bias + amplitude * np.sin(w * t)).tolist()
        ys = [0.0] * m
        for i, x in enumerate(xs):
            y += min(max(x - y, -step), step)
            ys[i] = y
        out = np.array(ys)
    tm = t - 0.5 * dt
    u = np.clip(out, -limit, limit)
    # `out` holds the limiter's output at the step ends: the midpoint rule on them is second order.
    mean = float(np.mean(u))
    g = 2.0 * float(np.mean(u * np.sin(w * tm))) / amplitude
    h = 2.0 * float(np.mean(u * np.cos(w * tm))) / amplitude
    return complex(g, h), mean


def test_a_chain_is_its_fixed_step_run() -> None:
    chain = [dfstab.RateLimit(0.5), dfstab.Saturation(limit=1.0)]
    r = dfstab.biased_describing_function(chain, 0.3, 1.2, 0.8)
    n, mean = fine_chain(0.3, 1.2, 0.8, 0.5, 1.0)
    # The fixed-step run's error: about rate dt = 4e-5 per kink.
    assert abs(complex(r.n) - n) < 2e-4, (r.n, n)
    assert abs(float(r.mean) - mean) < 2e-4, (r.mean, mean)
    # The limiter slews (A w = 0.96 > 0.5): the fundamental lags.
    assert complex(r.n).imag < -0.1


def test_a_chain_of_one_memoryless_element_by_its_steady_state_is_the_closed_form() -> None:
    # A rate limit far above any reachable rate before the saturation: the steady state's value
    # is the saturation's closed form (biased) to the settling tolerance.
    sat = dfstab.Saturation(limit=1.0)
    far = dfstab.biased_describing_function([dfstab.RateLimit(1e6), sat], 0.2, 2.0, 1.0)
    closed = dfstab.biased_describing_function(sat, 0.2, 2.0)
    assert abs(complex(far.n) - complex(closed.n)) < 1e-8
    assert abs(float(far.mean) - float(closed.mean)) < 1e-8


def test_broadcasting_and_bad_input() -> None:
    sat = dfstab.Saturation(limit=1.0)
    r = dfstab.biased_describing_function(sat, np.array([[0.0], [0.5]]), np.array([1.0, 2.0, 3.0]))
    assert r.n.shape == (2, 3) and r.mean.shape == (2, 3)
    one = dfstab.biased_describing_function(sat, 0.5, 3.0)
    assert complex(r.n[1, 2]) == complex(one.n) and float(r.mean[1, 2]) == float(one.mean)
    with pytest.raises(ValueError, match="amplitude"):
        dfstab.biased_describing_function(sat, 0.0, 0.0)
    with pytest.raises(ValueError, match="bias"):
        dfstab.biased_describing_function(sat, math.nan, 1.0)
    with pytest.raises(ValueError, match="`w`"):
        dfstab.biased_describing_function(dfstab.RateLimit(1.0), 0.0, 1.0)
    with pytest.raises(ValueError, match="`w`"):
        dfstab.biased_describing_function([dfstab.RateLimit(1.0), sat], 0.0, 1.0, -1.0)
    with pytest.raises(TypeError, match=r"nonlinearity\[1\]"):
        dfstab.biased_describing_function([sat, "relay"], 0.0, 1.0, 1.0)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="points"):
        dfstab.biased_describing_function([dfstab.RateLimit(1.0), sat], np.zeros(200_001), 1.0, 1.0)
