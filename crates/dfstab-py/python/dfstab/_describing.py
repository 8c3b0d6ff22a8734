"""Describing functions of an element or a chain at given amplitudes (and frequencies):
:func:`describing_function` and the dual-input :func:`biased_describing_function`."""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Optional, Sequence, Union

import numpy as np

from . import _dfstab
from ._checks import ArrayLike, ComplexArray, FloatArray, _flag, _positive, _reals
from ._elements import ControlNonlinearity, Engine, Nonlinearity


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
