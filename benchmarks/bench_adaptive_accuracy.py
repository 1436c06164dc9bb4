"""Accuracy and step count of the adaptive master against fixed 0.1 ms Gauss-Seidel.

For every shipped vehicle system (default: all of ``ssp/`` that has a vehicle
unit) the script runs

* fixed-step Gauss-Seidel at 0.1 ms (the target to beat), 12.5 us and 6.25 us;
* the adaptive algorithm at each ``--tol``.

The reference is the 6.25 us run; how far it is converged is printed first
(the 12.5 us run against it: a first-order coupling error halves with the
step, so the reference's own error is about that difference).  A Richardson
extrapolation ``2 y(h/2) - y(h)`` is not used: in the clutch chatter of the
motion-rectifier systems the energies do not converge at first order
(ball screw E_mech over 1 s at 0.1 ms, 50, 25, 12.5, 6.25 us: 69.998, 70.119,
70.173, 70.208, 70.206 J; differences 0.121, 0.054, 0.035, -0.002 J).

Printed per run: the relative errors of the absorbers' ``E_mech`` and
``E_harvested`` at the end (worst absorber), the largest error of ``E_mech``
over the run relative to its final value ("E_m sup"), of the travel ``x``
(``max |x - x_ref| / max |x_ref|``) over the first half and over the whole
run, the accepted (and rejected) steps, the macro steps the FMUs took (an
adaptive step with step doubling costs three: one of ``H`` and two of
``H/2``; a rejected one three as well) and the wall time.  "beats" says
whether every error is at or below the fixed 0.1 ms run's, with fewer
accepted steps ("acc") and with fewer macro steps ("macro").

Run::

    python benchmarks/bench_adaptive_accuracy.py [SYSTEM.ssd ...] [--stop-time 1]
                                                 [--tol 1e-3 1e-4]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

SSP = Path(__file__).resolve().parents[1] / "ssp"
VEHICLE_SYSTEMS = ("quarter_car_mmr", "quarter_car_rack_pinion", "quarter_car_ball_screw_mmr",
                   "quarter_car_semiactive", "quarter_car_viscous", "full_car_mmr")
X_SIGNALS = ("vehicle.x", "car.x_fl")
REFERENCE_STEP = 6.25e-6
"""Step of the reference run [s]."""
CHECK_STEP = 1.25e-5
"""Step of the run that shows how far the reference is converged [s]."""
ERRORS = ("E_mech", "E_mech_sup", "E_harvested", "x_half", "x")


def run(ssd, algorithm, step, stop_time, **options):
    """One run of the master; returns the result and its wall time [s]."""
    from shockfmu.cosim.master import Master
    from shockfmu.ssp.ssd import read_ssd

    t = time.perf_counter()
    result = Master(read_ssd(ssd), algorithm, step=step, **options).run(stop_time,
                                                                        progress=False)
    return result, time.perf_counter() - t


def energies(result):
    """Names and values of every absorber's ``E_mech`` and ``E_harvested`` gained [J]."""
    keys = sorted(k for k in result.values
                  if k.rsplit(".", 1)[-1] in ("E_mech", "E_harvested"))
    return keys, np.array([result[k][-1] - result[k][0] for k in keys])


def errors(result, ref, name):
    """Relative errors of ``result`` against ``ref`` (dict over :data:`ERRORS`) [-]."""
    keys, e_ref = energies(ref)
    _, e = energies(result)
    out = {}
    for kind in ("E_mech", "E_harvested"):
        idx = [i for i, k in enumerate(keys) if k.endswith(kind) and e_ref[i] != 0.0]
        out[kind] = float(max(abs(e[i] / e_ref[i] - 1.0) for i in idx)) if idx else float("nan")
    # The cumulative work's error oscillates through zero in the clutch chatter, so its
    # value at the end alone can flatter a run: also its largest error over the run.
    sup = []
    for k in (k for k in keys if k.endswith("E_mech")):
        e_t = np.interp(ref.time, result.time, result[k] - result[k][0])
        sup.append(np.max(np.abs(e_t - (ref[k] - ref[k][0]))) / abs(ref[k][-1] - ref[k][0]))
    out["E_mech_sup"] = float(max(sup))
    x = np.interp(ref.time, result.time, result[name])
    dx = np.abs(x - ref[name])
    half = ref.time <= ref.time[0] + 0.5 * (ref.time[-1] - ref.time[0])
    out["x_half"] = float(dx[half].max() / np.abs(ref[name][half]).max())
    out["x"] = float(dx.max() / np.abs(ref[name]).max())
    return out


def macro_steps(result):
    """doStep calls of each unit: three per adaptive attempt, one per fixed step."""
    if result.algorithm == "adaptive":
        return 3 * (result.accepted_steps + result.rejected_steps)
    return result.accepted_steps


def measure(ssd, stop_time, tols, out=sys.stdout):
    """Print the table of one system; returns its rows (dicts)."""
    ref, _ = run(ssd, "gauss-seidel", REFERENCE_STEP, stop_time)
    name = next(k for k in X_SIGNALS if k in ref.values)
    check, _ = run(ssd, "gauss-seidel", CHECK_STEP, stop_time)
    conv = errors(check, ref, name)
    print(f"{Path(ssd).stem}: {stop_time:g} s; errors against fixed {REFERENCE_STEP * 1e6:g} us "
          f"(x: {name}); the {CHECK_STEP * 1e6:g} us run against it: "
          + ", ".join(f"{k} {v:.1e}" for k, v in conv.items()), file=out)
    print(f"  {'run':<20}{'E_mech':>10}{'E_m sup':>10}{'E_harv':>10}{'x 1st half':>11}{'x':>10}"
          f"{'accepted':>10}{'rejected':>10}{'macro':>10}{'wall [s]':>10}  beats (acc, macro)",
          file=out)
    runs = [("fixed 0.1 ms", "gauss-seidel", 1e-4, {})]
    runs += [(f"adaptive tol {tol:g}", "adaptive", 1e-3, {"tol": tol}) for tol in tols]
    rows = []
    for label, alg, h, opts in runs:
        r, wall = run(ssd, alg, h, stop_time, **opts)
        row = {"run": label, **errors(r, ref, name), "accepted": r.accepted_steps,
               "rejected": r.rejected_steps, "macro": macro_steps(r), "wall": wall}
        beats = ""
        if rows:
            base = rows[0]
            accurate = all(not (row[k] > base[k]) for k in ERRORS)
            row["beats"] = (accurate and row["accepted"] < base["accepted"],
                            accurate and row["macro"] < base["macro"])
            beats = ", ".join("yes" if b else "no" for b in row["beats"])
        rows.append(row)
        print(f"  {label:<20}{row['E_mech']:10.2e}{row['E_mech_sup']:10.2e}"
              f"{row['E_harvested']:10.2e}"
              f"{row['x_half']:11.2e}{row['x']:10.2e}{row['accepted']:10d}{row['rejected']:10d}"
              f"{row['macro']:10d}{wall:10.2f}  {beats}", file=out)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("systems", nargs="*", type=Path,
                    default=[SSP / f"{n}.ssd" for n in VEHICLE_SYSTEMS])
    ap.add_argument("--stop-time", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--tol", type=float, nargs="+", default=[1e-3, 1e-4])
    args = ap.parse_args(argv)
    for ssd in args.systems:
        measure(ssd, args.stop_time, args.tol)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
