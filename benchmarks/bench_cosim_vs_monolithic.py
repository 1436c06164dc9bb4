"""Co-simulation vs the monolithic scipy solution of the same system: time and error.

The system and the monolithic model are those of
``tests/integration/test_cosim_vs_monolithic.py`` (SUV quarter car, ISO class C road at
30 mph, retrofit rack-pinion absorber with its reflected inertia, and the same absorber
without it). For each case and each step it prints the wall time of the explicit and the
implicit coupling, their ratio to the monolithic solve, and the relative errors of
harvested energy and RMS body acceleration, all measured in this one process.
Run: ``python benchmarks/bench_cosim_vs_monolithic.py [--t-end 6] [--steps 1e-3 5e-4]``.
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "integration"))
import test_cosim_vs_monolithic as model  # noqa: E402  (the test owns the model)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--t-end", type=float, default=6.0)
    ap.add_argument("--steps", type=float, nargs="+", default=[1e-3, 5e-4])
    args = ap.parse_args()
    model.T_END = args.t_end
    for case, (absorber, _coupling) in model.CASES.items():
        model.cosim(absorber, "explicit", 1e-2)  # build the FMUs, warm caches, untimed
        t0 = time.perf_counter()
        mono = model.monolithic(absorber)
        t_mono = time.perf_counter() - t0
        print(f"{case}: monolithic (Radau) {t_mono:.2f} s wall, E = {mono['E']:.4f} J, "
              f"a_rms = {mono['a_rms']:.5f} m/s^2")
        print(f"  {'coupling':>9s} {'step [s]':>9s} {'cosim [s]':>10s} {'cosim/mono':>11s} "
              f"{'E error':>9s} {'a_rms error':>12s}")
        for coupling in ("explicit", "implicit"):
            for h in args.steps:
                t0 = time.perf_counter()
                co = model.cosim(absorber, coupling, h)
                t_co = time.perf_counter() - t0
                print(f"  {coupling:>9s} {h:9.1e} {t_co:10.2f} {t_co / t_mono:11.2f} "
                      f"{100 * (co['E'] / mono['E'] - 1):+8.3f}% "
                      f"{100 * (co['a_rms'] / mono['a_rms'] - 1):+11.3f}%")


if __name__ == "__main__":
    main()
