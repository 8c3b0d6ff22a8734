"""The paper's worked example (Lester, NASA TN D-3035, figures 10-11): the launch vehicle at
maximum dynamic pressure with attitude gain a0 = 20, engine wn = 2 rad/s, xi = 0.4, stops at
beta_l = 90 deg, for the rate gains a1 = 12 s and 35 s.

1. harmonic balance: the limit cycles of 1 + N G = 0 with their stability and the verdict;
2. figure 10: the gain-phase plot of G(jw) with -1/N at the cycles' frequencies (figure10.png);
3. the check in the time domain: each prediction simulated (stable ones from their linearised
   cycle, unstable ones bisected for the threshold) with its exact periodic orbit.

Run: python examples/python/worked_example.py [OUT_DIR]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dfstab  # noqa: E402
import dfstab.plot  # noqa: E402


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.5))
    for ax, a1 in zip(axes, (12.0, 35.0)):
        loop = dfstab.Loop.lester(a0=20, a1=a1, wn=2, xi=0.4, beta_limit_deg=90)
        cycles = loop.limit_cycles()
        print(f"a1 = {a1:g} s: linearly stable {cycles.linearly_stable}, verdict {cycles.verdict}")
        for c in cycles:
            print(f"  sigma = {c.sigma:.4f}, w = {c.w:.4f} rad/s, {c.stability} ({c.branch})")
        dfstab.plot.nichols(loop, cycles=cycles, ax=ax)
        ax.set_title(f"a0 = 20, a1 = {a1:g} s, wn = 2 rad/s, xi = 0.4")
    fig.tight_layout()
    fig.savefig(out / "figure10.png", dpi=110)
    print(f"figure 10: {out / 'figure10.png'}")

    # The predictions checked by simulation (300 s runs) and exact orbits.
    loop = dfstab.Loop.lester(a0=20, a1=12, wn=2, xi=0.4, beta_limit_deg=90)
    rows = loop.verify(a1=[12, 35])
    for r in rows:
        sim, orb = r.simulated, r.orbit
        kind = "stable" if r.predicted_stable else "unstable"
        seen = sim.sigma if sim is not None else r.threshold_sigma
        print(
            f"a1 = {r.gain:g}: predicted {kind} sigma = {r.predicted_sigma:.4f}, w = {r.predicted_w:.4f}; "
            f"{r.verdict}, simulated/threshold sigma = {seen}; exact orbit sigma = "
            f"{orb.sigma if orb else None}, {orb.stability if orb else None}"
        )
    # The describing function places the stable cycles well: the simulated fundamental is close.
    for r in rows:
        sim = r.simulated
        if r.predicted_stable and sim is not None and sim.sigma is not None:
            assert abs(sim.sigma / r.predicted_sigma - 1.0) < 0.1, r
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("worked_example_out")))
