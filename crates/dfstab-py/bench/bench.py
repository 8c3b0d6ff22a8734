"""Speed of the Python package (timeit, medians of repeats; not a test: tests never assert on time).

- call overhead: a scalar describing function from Python against the same Rust function (measured
  in-process through a 10^4-point array call, whose per-point cost is the Rust function's);
- describing_function on a 100 x 100 grid (the engine and a saturation);
- limit_cycles of the paper's loop and of the saturation loop;
- the saturation loop against python-control's describing_function_response (same plant, same
  amplitudes), measured in one run, and the ratio.

Run: python crates/dfstab-py/bench/bench.py
"""

from __future__ import annotations

import statistics
import timeit
import warnings
from typing import Callable

import numpy as np

import dfstab


def median_s(f: Callable[[], object], number: int, repeat: int = 7) -> float:
    return statistics.median(timeit.repeat(f, number=number, repeat=repeat)) / number


def show(name: str, s: float) -> None:
    if s < 1e-3:
        print(f"{name:58s} {s * 1e6:10.2f} us")
    else:
        print(f"{name:58s} {s * 1e3:10.2f} ms")


def main() -> None:
    sat = dfstab.Saturation(limit=1)
    eng = dfstab.Engine(xi=0.4, wn=1, beta_limit_deg=90)
    # Call overhead: the Python scalar call minus the per-point cost inside Rust.
    a = np.full(10_000, 2.0)
    ones = np.ones_like(a)
    per_point = median_s(lambda: sat._native.df_array(a, ones), 20) / a.size
    scalar = median_s(lambda: sat.describing_function(2.0), 100_000)
    show("Saturation.describing_function(2.0), scalar call", scalar)
    show("  Rust per point (from a 10^4 array call)", per_point)
    show("  call overhead", scalar - per_point)
    native = median_s(lambda: sat._native.df(2.0, 1.0), 100_000)
    show("  native method alone (Element.df)", native)
    e_point = median_s(lambda: eng.describing_function(0.8, 1.2), 2_000)
    show("Engine.describing_function(0.8, 1.2), scalar call", e_point)

    amp = np.linspace(0.1, 3, 100)[:, None]
    w = np.linspace(0.2, 2, 100)
    show("describing_function(Engine, 100 x 100 grid)", median_s(lambda: dfstab.describing_function(eng, amp, w), 5))
    amp2 = np.linspace(0.1, 3, 10_000).reshape(100, 100)
    show("describing_function(Saturation, 100 x 100 grid)", median_s(lambda: dfstab.describing_function(sat, amp2), 50))

    lester = dfstab.Loop.lester(a0=20, a1=35, wn=2, xi=0.4, beta_limit_deg=90)
    show("Loop.lester(...).limit_cycles()", median_s(lester.limit_cycles, 5))
    show("Loop.lester(...).boundaries(a1_max=80)", median_s(lambda: lester.boundaries(a1_max=80), 3, 5))

    import control as ct  # type: ignore[import-untyped]

    plant = ct.tf([10], [1, 3, 2, 0])
    loop = dfstab.Loop(plant, sat)
    amps = np.linspace(1, 5, 50)
    omega = np.logspace(-1, 1, 400)
    t_ours = median_s(loop.limit_cycles, 20)
    t_build = median_s(lambda: dfstab.Loop(plant, sat).limit_cycles(), 20)
    t_same = median_s(lambda: dfstab.Loop(plant, sat).limit_cycles(amplitude=amps, w=omega), 20)
    t_same_a = median_s(lambda: dfstab.Loop(plant, sat).limit_cycles(amplitude=amps), 20)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_ct = median_s(lambda: ct.describing_function_response(plant, ct.saturation_nonlinearity(1), amps, omega=omega), 3, 5)
        t_ct_auto = median_s(lambda: ct.describing_function_response(plant, ct.saturation_nonlinearity(1), amps), 3, 5)
        t_ct_ours = median_s(lambda: ct.describing_function_response(plant, sat, amps, omega=omega), 3, 5)
    show("saturation loop: dfstab Loop.limit_cycles()", t_ours)
    show("saturation loop: dfstab Loop(plant, sat).limit_cycles()", t_build)
    show("saturation loop: dfstab Loop(plant, sat).limit_cycles(amplitude=A)", t_same_a)
    show("saturation loop: dfstab ... limit_cycles(amplitude=A, w=omega)", t_same)
    show("saturation loop: control.describing_function_response(A, omega)", t_ct)
    show("saturation loop: control.describing_function_response(A)", t_ct_auto)
    show("  the same with dfstab.Saturation as F", t_ct_ours)
    print(f"{'ratio, default search box (8 decades of amplitude)':58s} {t_ct / t_build:10.1f} x")
    print(f"{'ratio, same amplitudes A (dfstab frequencies: default)':58s} {t_ct / t_same_a:10.1f} x")
    print(f"{'ratio, same amplitudes A and frequencies omega':58s} {t_ct / t_same:10.1f} x")


if __name__ == "__main__":
    main()
