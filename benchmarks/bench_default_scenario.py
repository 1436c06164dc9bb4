"""The built-in scenario (``shockfmu cosim`` without a system): speed and step convergence.

Part 1, speed: the default system (quarter car, MMR absorber, ISO 8608 class C
road at 30 mph, 60 s, default 2 ms step) run by the master as ``shockfmu cosim``
runs it, timed from building the system to the end of the last step (FMUs
loaded, instantiated and initialised inside the timing; importing Python
packages, the summary, CSV and plots outside it). Three runs, interleaved and
repeated: the default (its quarter car is the unit written in C when a C
compiler is at hand), the same with the pythonfmu quarter car, and the
baseline: the pythonfmu quarter car at 1 ms. Printed: wall time, real-time
factor (simulated / wall seconds), time per macro step, ratio to the baseline.

Part 2, convergence: the same system over ``--converge`` seconds (default 20)
at several steps, each figure against the finest step: mean harvested power,
ISO 2631-1 Wk-weighted RMS body acceleration, RMS travel and RMS absorber
velocity (transient of the first second left out).

Run with one core, as the issue measures it::

    taskset -c 0 python benchmarks/bench_default_scenario.py [--repeat 3] [--converge 20]
"""

import argparse
import statistics
import time

from shockfmu.cosim import Master
from shockfmu.scenarios.builtin import default_system, vehicle_fmu
from shockfmu.scenarios.vehicles import static_tire_load
from shockfmu.cosim.results import summarize


def timed_run(duration, step, vehicle="auto"):
    """(wall seconds, Result) of the default system with ``step``."""
    t0 = time.perf_counter()
    system = default_system(duration=duration, step=step, vehicle=vehicle)
    result = Master(system, "gauss-seidel", step=step).run(duration, progress=False)
    return time.perf_counter() - t0, result


def figures(result):
    s = summarize(result, settle=1.0, static_load=static_tire_load)
    m = s.absorbers["absorber"]
    return {"P_avg [W]": s.P_avg_total, "a_w [m/s2]": next(iter(s.a_w.values())),
            "x_rms [mm]": 1e3 * m["x_rms"], "v_rms [m/s]": m["v_rms"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing (median)")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--converge", type=float, default=20.0,
                    help="seconds simulated per step of the convergence table (0: skip)")
    ap.add_argument("--steps", type=float, nargs="+", default=[2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3])
    args = ap.parse_args()

    default = default_system(duration=1.0)
    default_step = default.step_size
    runs = {"default": (default_step, "auto"), "pythonfmu car": (default_step, "python"),
            "baseline": (1e-3, "python")}
    for h, vehicle in runs.values():
        timed_run(1.0, h, vehicle)  # build the FMUs and warm the caches, untimed
    walls = {k: [] for k in runs}
    for _ in range(args.repeat):
        for k, (h, vehicle) in runs.items():  # interleaved: a drift touches all alike
            walls[k].append(timed_run(args.duration, h, vehicle)[0])
    base = statistics.median(walls["baseline"])
    print(f"{default.name}: {args.duration:g} s simulated, "
          f"median of {args.repeat}")
    print(f"  {'run':<16}{'vehicle':>10}{'step [ms]':>10}{'wall [s]':>10}{'x real time':>13}"
          f"{'us/step':>9}{'/ baseline':>12}")
    for k, (h, vehicle) in runs.items():
        w = statistics.median(walls[k])
        kind = vehicle_fmu(vehicle)[1]
        print(f"  {k:<16}{kind:>10}{h * 1e3:10.3g}{w:10.2f}{args.duration / w:13.1f}"
              f"{1e6 * w * h / args.duration:9.0f}{w / base:12.2f}")

    if args.converge <= 0:
        return
    rows = {}
    for h in sorted(args.steps):
        try:
            rows[h] = figures(timed_run(args.converge, h)[1])
        except Exception as exc:  # an unstable step is a result, not a crash
            rows[h] = str(exc).splitlines()[0][:90]
    ref = rows[min(rows)]
    keys = list(ref)
    print(f"step convergence over {args.converge:g} s (relative to {min(rows) * 1e3:g} ms):")
    print("  " + f"{'step [ms]':>9s}" + "".join(f"{k:>22s}" for k in keys))
    for h, row in rows.items():
        if isinstance(row, str):
            print(f"  {h * 1e3:9.3g}  failed: {row}")
            continue
        print(f"  {h * 1e3:9.3g}" + "".join(
            f"{row[k]:12.5g} ({100 * (row[k] / ref[k] - 1):+6.2f}%)" for k in keys))


if __name__ == "__main__":
    main()
