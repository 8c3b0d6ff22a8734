"""A loop's plant as the native module takes it: a python-control system, ``(num, den)`` or
``(A, B, C, D)``, checked (real, finite, SISO)."""

from __future__ import annotations

from typing import Any, List, Tuple

import numpy as np

from ._checks import _reals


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
