"""Cost of one communication step of each absorber: core alone and through its FMU (fmpy).

Prints microseconds per step and ratios against the viscous core (the simplest
unit), all measured in this one process, so the ratios hold when the machine's
speed drifts. Run: ``python benchmarks/bench_absorber_step.py [--steps N]``.
"""

import argparse
import math
import time
import warnings

from shockfmu.fmu.build import ensure_built
from shockfmu.fmu.hosts import HostWarning, run_fmpy
from shockfmu.physics import registry

CASES = {
    # name: (parameters, frequency [Hz], amplitude [m], R_load [ohm])
    "viscous": ({}, 1.5, 0.005, 10.0),
    "rack_pinion (rigid)": ({"K_b": 0.0, "B": 0.0}, 0.25, 0.05, 1.0),
    "rack_pinion (backlash)": ({}, 0.25, 0.05, 1.0),
    # no coil: the contact's two-state loop, identify's backlash and compliance fits
    "rack_pinion (backlash, L = 0)": ({"L": 0.0}, 0.25, 0.05, 1.0),
    "mmr (ideal clutch)": ({}, 1.5, 0.005, 23.4),
    "mmr (inductance)": ({"L": 1e-3}, 1.5, 0.005, 23.4),
    "mmr (clutch lag)": ({"K_c": 2e7, "C_c": 2e3, "d_clutch": 2e-4}, 1.5, 0.005, 23.4),
    "ball_screw_mmr": ({}, 1.5, 0.005, 23.4),
}


def motion(f, X, h, n):
    w = 2 * math.pi * f
    return ([X * math.sin(w * k * h) for k in range(n)],
            [X * w * math.cos(w * k * h) for k in range(n)])


def time_core(name, params, f, X, R, h, n):
    core = registry.make(name.split(" ")[0], **params)
    xs, vs = motion(f, X, h, n)
    core.inputs[core.IN.R_load] = R
    inp = core.inputs
    t0 = time.perf_counter()
    for k in range(n):
        inp[core.IN.x] = xs[k]
        inp[core.IN.v] = vs[k]
        core.check_inputs(k * h)
        core.step(k * h, h)
    return (time.perf_counter() - t0) / n


def time_fmu(name, params, f, X, R, h, n, path):
    xs, vs = motion(f, X, h, n)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # The rectifiers' generators pass their speed rating at this motion's peaks: one
        # logged warning per excursion, which is the FMU's business here, not the timing's.
        warnings.simplefilter("ignore", HostWarning)
        run_fmpy(path, {"x": xs, "v": vs, "R_load": [R] * n}, ["F"], h, parameters=params)
    return (time.perf_counter() - t0) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=4000)
    args = ap.parse_args()
    h = 1e-3
    paths = ensure_built(["viscous", "rack_pinion", "mmr", "ball_screw_mmr"])
    base = None
    print(f"{'absorber':30s} {'core us/step':>12s} {'x viscous':>10s} "
          f"{'FMU us/step':>12s} {'FMU/core':>9s}")
    for label, (params, f, X, R) in CASES.items():
        name = label.split(" ")[0]
        tc = min(time_core(label, params, f, X, R, h, args.steps) for _ in range(3))
        tf = min(time_fmu(label, params, f, X, R, h, args.steps, paths[name]) for _ in range(2))
        base = base or tc
        print(f"{label:30s} {tc * 1e6:12.2f} {tc / base:10.2f} {tf * 1e6:12.2f} {tf / tc:9.2f}")


if __name__ == "__main__":
    main()
