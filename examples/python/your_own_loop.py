"""Your own loop: a python-control plant G(s) = 10 / (s (s + 1) (s + 2)) with a unit saturation,
analysed by dfstab and by python-control's describing_function_response, and checked by dfstab's
exact periodic orbit.

Run: python examples/python/your_own_loop.py [OUT_DIR]
"""

from __future__ import annotations

import sys
from pathlib import Path

import control as ct  # type: ignore[import-untyped]
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dfstab  # noqa: E402
import dfstab.plot  # noqa: E402


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    plant = ct.tf([10], [1, 3, 2, 0])
    sat = dfstab.Saturation(limit=1)
    loop = dfstab.Loop(plant, sat)

    # dfstab: every limit cycle, its stability and the verdict.
    cycles = loop.limit_cycles()
    print("dfstab:", cycles.verdict)
    for c in cycles:
        print(f"  amplitude = {c.amplitude:.6f}, w = {c.w:.6f} rad/s, {c.stability}")

    # python-control on the same plant, the same nonlinearity (dfstab's element works there too).
    amp = np.linspace(1, 5, 50)
    resp = ct.describing_function_response(plant, ct.saturation_nonlinearity(1), amp, omega=np.logspace(-1, 1, 400))
    print("python-control:", resp.intersections)
    resp2 = ct.describing_function_response(plant, sat, amp, omega=np.logspace(-1, 1, 400))
    a_ct, w_ct = resp2.intersections[0]
    stable = [c for c in cycles if c.stability == "stable"]
    assert stable, "dfstab finds the stable limit cycle"
    assert abs(stable[0].amplitude / a_ct - 1) < 1e-3 and abs(stable[0].w / w_ct - 1) < 1e-3

    # The exact periodic orbit of the nonlinear loop: how far the describing function is off.
    orb = loop.orbit(t_end=200)
    print(
        f"exact orbit: amplitude = {orb.amplitude:.6f}, w = {orb.w:.6f} rad/s, {orb.stability}, "
        f"largest |multiplier| = {orb.spectral_radius:.4f}"
    )

    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    dfstab.plot.nichols(loop, cycles=cycles, ax=ax)
    fig.savefig(out / "your_own_loop.png", dpi=110)
    print(f"plot: {out / 'your_own_loop.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("your_own_loop_out")))
