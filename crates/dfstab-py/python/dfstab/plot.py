"""Plots of dfstab results (matplotlib, optional), in the style of the report: they only draw what
the analyses computed and return the ``Axes``.

- :func:`boundaries`: the nonlinear stability boundaries ``sigma(a1)`` (figures 12-13), stable
  points solid, unstable dashed, linear crossings marked.
- :func:`nichols`: the gain-phase (Nichols) plot of ``L(jw)`` with the inverse describing function
  ``-1/N`` and the limit cycles (figure 10).
- :func:`inverse_df`: ``-1/N`` of an element on a gain-phase plane (figure 5 style), one curve per
  frequency for the engine.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from . import Boundaries, Engine, LoopCase, Loop, Nonlinearity, describing_function

__all__ = ["boundaries", "nichols", "inverse_df"]


def _axes(ax: Optional[Any]) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt  # noqa: PLC0415 (optional dependency)

    _, new = plt.subplots(figsize=(7.0, 4.5))
    return new


def _style(ax: Any, xlabel: str, ylabel: str, title: Optional[str]) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, color="#dddddd", linewidth=0.6)
    if title:
        ax.set_title(title)


def _gain_label(name: str) -> str:
    """The gain axis's label with its unit: the vehicle loop's rate gain ``a1`` is in seconds, a
    general loop's gain is dimensionless (the gain of ``L(s)``)."""
    return {"a1": "a1 (s)", "a0": "a0 (dimensionless)", "mu": "mu = a0/a1 (1/s)"}.get(name, f"{name} (loop gain)")


def _amplitude_label(scale: float) -> str:
    """The amplitude axis's label: ``sigma`` for the engine (amplitude over its stop angle),
    the input's own units otherwise (``scale = 1``). ``scale`` is ``beta_l`` in radians."""
    if scale != 1.0:
        return f"sigma = amplitude / beta_l (beta_l = {np.degrees(scale):g} deg)"
    return "amplitude (input units)"


def boundaries(curves: Boundaries, ax: Optional[Any] = None, label: Optional[str] = None, color: str = "C0") -> Any:
    """Draws every branch of ``curves`` as ``sigma`` against the gain: stable segments solid,
    unstable dashed; linear crossings as ticks on ``sigma = 0``; the axes with their units and a
    legend saying what solid, dashed and the ticks mean. Returns the ``Axes``."""
    from matplotlib.lines import Line2D  # noqa: PLC0415 (optional dependency)

    ax = _axes(ax)
    first = True
    styles: set[str] = set()
    for b in curves.branches:
        st = np.array([s == "stable" for s in b.stability])
        for want, ls in ((True, "-"), (False, "--")):
            y = np.where(st == want, b.sigma, np.nan)
            if np.all(np.isnan(y)):
                continue
            ax.plot(b.gain, y, ls, color=color, linewidth=1.4, label=label if first else None)
            styles.add(ls)
            first = False
    if curves.linear_gains:
        ax.plot(curves.linear_gains, np.zeros(len(curves.linear_gains)), "|", color=color, markersize=12)
    _style(ax, _gain_label(str(curves.gain_name)), _amplitude_label(float(curves.scale)), "Nonlinear stability boundaries")
    ax.set_ylim(bottom=0.0)
    keys: list[Any] = list(ax.get_legend_handles_labels()[0])
    if "-" in styles:
        keys.append(Line2D([], [], color="0.3", linestyle="-", label="stable cycle"))
    if "--" in styles:
        keys.append(Line2D([], [], color="0.3", linestyle="--", label="unstable cycle"))
    if curves.linear_gains:
        keys.append(Line2D([], [], color="0.3", linestyle="none", marker="|", markersize=10, label="linear crossing"))
    if keys:
        ax.legend(handles=keys, loc="best", fontsize="small")
    return ax


def _db_phase(
    z: npt.NDArray[np.complex128], near: Optional[float] = None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """dB and continuous phase (deg), the phase shifted by whole turns so that its median lies in
    [-360, 0) or, with ``near``, within half a turn of ``near``."""
    mag = 20.0 * np.log10(np.abs(z))
    ph = np.degrees(np.unwrap(np.angle(z)))
    mid = float(np.nanmedian(ph)) if ph.size else 0.0
    target = -180.0 if near is None else near
    ph = ph - 360.0 * np.round((mid - target) / 360.0)
    return mag, ph


def nichols(
    loop: Loop,
    w: Optional[Sequence[float]] = None,
    cycles: Optional[LoopCase] = None,
    sigma: Optional[Sequence[float]] = None,
    ax: Optional[Any] = None,
) -> Any:
    """The Nichols plot of ``L(jw)`` (dB against degrees) with ``-1/N`` of the loop's element
    (one curve per limit-cycle frequency for the engine, the amplitude curve otherwise) and the
    limit cycles ``cycles`` (default: :meth:`Loop.limit_cycles`) marked where ``L(jw) N = -1``,
    as figure 10. Returns the ``Axes``."""
    ax = _axes(ax)
    ww = np.logspace(-1.5, 1.5, 600) if w is None else np.asarray(w, dtype=np.float64)
    lm, lp = _db_phase(loop.frequency_response(ww))
    ax.plot(lp, lm, color="C0", linewidth=1.5, label="L(jw)")
    cyc = loop.limit_cycles() if cycles is None else cycles
    nl = loop.describing()
    sig = np.linspace(0.05, 4.0, 200) if sigma is None else np.asarray(sigma, dtype=np.float64)
    def l_phase(w0: float) -> float:
        return float(np.interp(np.log(w0), np.log(ww), lp))

    if isinstance(nl, Engine):
        for i, c in enumerate(cyc):
            inv_n = -1.0 / describing_function(nl, sig, c.w)
            m, p = _db_phase(inv_n, near=l_phase(c.w))
            ax.plot(p, m, "--", color=f"C{1 + i}", linewidth=1.0, label=f"-1/N, w = {c.w:.3g} rad/s")
    elif not isinstance(nl, Nonlinearity) or nl.to_dict().get("kind") != "rate-limit":
        amps = sig * max(c.amplitude for c in cyc) if len(cyc) else sig
        inv_n = -1.0 / describing_function(nl, amps)
        m, p = _db_phase(inv_n, near=l_phase(cyc[0].w) if len(cyc) else None)
        ax.plot(p, m, "--", color="C1", linewidth=1.0, label="-1/N")
    for c in cyc:
        m, p = _db_phase(loop.frequency_response([c.w]), near=l_phase(c.w))
        ax.plot(p, m, "o" if c.stability == "stable" else "x", color="C3", markersize=7)
    _style(ax, "phase, deg", "gain, dB", "Gain-phase plane")
    ax.legend(fontsize=8)
    return ax


def inverse_df(
    nonlinearity: Nonlinearity,
    amplitude: Optional[Sequence[float]] = None,
    w: Optional[Sequence[float]] = None,
    ax: Optional[Any] = None,
) -> Any:
    """``-1/N`` of ``nonlinearity`` on the gain-phase plane: one curve over ``amplitude`` (``sigma``
    for the engine), per frequency in ``w`` for the engine. Returns the ``Axes``."""
    ax = _axes(ax)
    a = np.linspace(0.1, 4.0, 200) if amplitude is None else np.asarray(amplitude, dtype=np.float64)
    if isinstance(nonlinearity, Engine):
        ws = [0.5 * nonlinearity.wn, nonlinearity.wn, 1.5 * nonlinearity.wn] if w is None else list(w)
        for wi in ws:
            m, p = _db_phase(-1.0 / describing_function(nonlinearity, a, wi))
            ax.plot(p, m, linewidth=1.2, label=f"w = {wi:.3g} rad/s")
        ax.legend(fontsize=8)
    else:
        m, p = _db_phase(-1.0 / describing_function(nonlinearity, a).astype(np.complex128))
        ax.plot(p, m, linewidth=1.2)
    _style(ax, "phase of -1/N, deg", "gain of -1/N, dB", "Inverse describing function")
    return ax
