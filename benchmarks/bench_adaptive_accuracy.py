"""Accuracy and step count of the adaptive master against fixed 0.1 ms Gauss-Seidel.

For every shipped vehicle system (default: all of ``ssp/`` that has a vehicle
unit) the script runs

* fixed-step Gauss-Seidel at 0.1 ms (the target to beat), 50 us and 25 us;
* the adaptive algorithm at each ``--tol``.

The reference is the Richardson extrapolation ``2 y(25 us) - y(50 us)`` of
the fixed runs (their coupling error is first order: zero-order hold), for
the absorbers' ``E_mech`` and ``E_harvested`` at the end, and the 25 us run
for the body travel ``x`` (``max |x - x_ref| / max |x_ref|`` over the run, on
the reference's grid).  Printed per run: those three relative errors, the
accepted (and rejected) steps, the macro steps the FMUs took (an adaptive
step with step doubling costs three: one of ``H`` and two of ``H/2``) and
the wall time.  "beats" says whether the run has every error at or below the
fixed 0.1 ms run's with fewer accepted steps.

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


def run(ssd, algorithm, step, stop_time, **options):
    """One run of the master; returns the result and its wall time [s]."""
    from shockfmu.cosim.master import Master
    from shockfmu.ssp.ssd import read_ssd

    t = time.perf_counter()
    result = Master(read_ssd(ssd), algorithm, step=step, **options).run(stop_time,
                                                                        progress=False)
    return result, time.perf_counter() - t


def energies(result):
    """``E_mech`` and ``E_harvested`` of every absorber at the end [J]."""
    keys = sorted(k for k in result.values
                  if k.rsplit(".", 1)[-1] in ("E_mech", "E_harvested"))
    return keys, np.array([result[k][-1] - result[k][0] for k in keys])


def x_error(result, ref, name):
    """``max |x - x_ref| / max |x_ref|`` on the reference's grid [-]."""
    x = np.interp(ref.time, result.time, result[name])
    return float(np.max(np.abs(x - ref[name])) / np.max(np.abs(ref[name])))


def measure(ssd, stop_time, tols, out=sys.stdout):
    """Print the table of one system; returns its rows (dicts)."""
    fine, _ = run(ssd, "gauss-seidel", 5e-5, stop_time)
    finer, _ = run(ssd, "gauss-seidel", 2.5e-5, stop_time)
    keys, e_fine = energies(fine)
    _, e_finer = energies(finer)
    ref_e = 2.0 * e_finer - e_fine
    name = next(k for k in X_SIGNALS if k in finer.values)
    runs = [("fixed 0.1 ms", "gauss-seidel", 1e-4, {})]
    runs += [(f"adaptive tol {tol:g}", "adaptive", 1e-3, {"tol": tol}) for tol in tols]
    rows = []
    print(f"{Path(ssd).stem}: {stop_time:g} s; errors against 2 E(25 us) - E(50 us) "
          f"({', '.join(keys)}) and x(25 us) ({name})", file=out)
    print(f"  {'run':<20}{'E_mech':>10}{'E_harv':>10}{'x':>10}{'accepted':>10}"
          f"{'rejected':>10}{'macro':>10}{'wall [s]':>10}  beats", file=out)
    for label, alg, h, opts in runs:
        r, wall = run(ssd, alg, h, stop_time, **opts)
        _, e = energies(r)
        with np.errstate(divide="ignore", invalid="ignore"):  # no harvest: E = 0
            rel = np.abs(e / ref_e - 1.0)
        err_mech = float(max(rel[[i for i, k in enumerate(keys) if k.endswith("E_mech")]]))
        harv = [i for i, k in enumerate(keys) if k.endswith("E_harvested") and ref_e[i] != 0]
        err_harv = float(max(rel[harv])) if harv else float("nan")
        row = {"run": label, "E_mech": err_mech, "E_harvested": err_harv,
               "x": x_error(r, finer, name), "accepted": r.accepted_steps,
               "rejected": r.rejected_steps,
               "macro": r.accepted_steps * (3 if alg == "adaptive" else 1) + r.rejected_steps * 3
               if alg == "adaptive" else r.accepted_steps, "wall": wall}
        if rows:
            base = rows[0]
            row["beats"] = (row["accepted"] < base["accepted"] and all(
                not (row[k] > base[k]) for k in ("E_mech", "E_harvested", "x")))
        rows.append(row)
        print(f"  {label:<20}{row['E_mech']:10.2e}{row['E_harvested']:10.2e}{row['x']:10.2e}"
              f"{row['accepted']:10d}{row['rejected']:10d}{row['macro']:10d}{wall:10.2f}  "
              f"{'' if 'beats' not in row else ('yes' if row['beats'] else 'no')}", file=out)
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
