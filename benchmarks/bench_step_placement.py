"""Where the adaptive master's steps fall, and what that costs against uniform steps.

The adaptive run of a vehicle system records every half step it took. This script steps
fixed-step Gauss-Seidel over lists of steps built from them and prints the signed
relative errors of the absorbers' energies at the end and the largest travel error,
against a fixed 12.5 us run:

* ``adaptive`` - the adaptive run itself;
* ``its steps`` - fixed-step Gauss-Seidel over the adaptive run's own half steps (the
  same communication points without step doubling or rollback);
* ``its steps after 10 ms`` - the same steps from 10 ms on; before, 10 us steps (the
  adaptive's start, held to microsecond steps by the energies that start at zero, is
  left out);
* ``... smoothed over N`` - those steps replaced by their moving average over N steps
  (scaled to the same span), which keeps their level over the run and drops their
  correlation with the motion on shorter scales;
* ``... shuffled`` - the same steps in a random order (seeded);
* ``uniform`` - uniform steps of the adaptive run's mean half step, and of 95, 99, 100,
  101 and 105 us (the span divided into a whole number of them).

A step size that costs accuracy wherever it falls gives the same error for the steps
in any order; an error that changes with the order comes from where the steps fall.

Run::

    python benchmarks/bench_step_placement.py [SYSTEM.ssd ...] [--stop-time 0.25]
                                              [--tol 1e-4]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

SSP = Path(__file__).resolve().parents[1] / "ssp"
REFERENCE_STEP = 1.25e-5
"""Step of the reference run [s] (as ``tests/cosim/test_adaptive_target.py``)."""
START = 0.01
"""End of the start that ``its steps after 10 ms`` replaces [s]."""
START_STEP = 1e-5
"""Step of that start [s]."""
X_SIGNALS = ("vehicle.x", "car.x_fl")
NEAR = (9.5e-5, 9.9e-5, 1e-4, 1.01e-4, 1.05e-4)
"""Uniform steps around the fixed run's 0.1 ms [s]: how much its errors owe to that one step."""


def master(ssd, algorithm="gauss-seidel", step=1e-4, steps=None, **options):
    """A master for ``ssd``; with ``steps``, fixed-step Gauss-Seidel over that list."""
    from shockfmu.cosim.master import Master
    from shockfmu.ssp.ssd import read_ssd

    class Scheduled(Master):
        """Gauss-Seidel over the given steps: the fixed-step loop, with the list for the grid."""

        def _run_fixed(self, plan, stepper, t0, t_end, bar):
            t = t0
            for h in steps:
                stepper.step(t, h)
                t += h
                self._record(t)
                if plan.ledger is not None:
                    plan.ledger.step(h)
            return len(steps), 0

    cls = Master if steps is None else Scheduled
    if steps is not None:
        step = float(np.mean(steps))
    return cls(read_ssd(ssd), algorithm, step=step, **options)


def fit_span(steps, span):
    """``steps`` with the last one adjusted so that they cover ``span`` [s]."""
    steps = np.array(steps, dtype=float)
    steps[-1] += span - steps.sum()
    if steps[-1] <= 0.0:
        raise ValueError("the steps overrun the span")
    return steps


def signed_errors(result, ref):
    """Signed relative errors of each absorber's energies at the end, and the travel's [-]."""
    out = {}
    for k in ref.values:
        kind = k.rsplit(".", 1)[-1]
        total = ref[k][-1] - ref[k][0]
        if kind in ("E_mech", "E_harvested", "E_loss") and total != 0.0:
            out[k] = (result[k][-1] - result[k][0]) / total - 1.0
    name = next(k for k in X_SIGNALS if k in ref.values)
    x = np.interp(ref.time, result.time, result[name])
    out["travel"] = float(np.max(np.abs(x - ref[name])) / np.max(np.abs(ref[name])))
    return out


def schedules(adaptive_times, stop_time, windows, seed=0):
    """(label, steps) of the lists described in the module docstring."""
    t0 = adaptive_times[0]
    span = stop_time - t0
    half = np.diff(adaptive_times)
    late = half[adaptive_times[1:] > t0 + START]
    start = [START_STEP] * int(round((span - late.sum()) / START_STEP))
    rows = [("its steps", half), ("its steps after 10 ms", start + list(late))]
    for w in windows:
        smooth = np.convolve(late, np.ones(w) / w, mode="same")
        smooth *= late.sum() / smooth.sum()
        rows.append((f"... smoothed over {w}", start + list(smooth)))
    rows.append(("... shuffled", start + list(np.random.default_rng(seed).permutation(late))))
    mean = span / len(half)
    rows.append((f"uniform {mean * 1e6:.3g} us", [mean] * len(half)))
    for h in NEAR:
        n = int(round(span / h))
        rows.append((f"uniform {span / n * 1e6:.4g} us", [span / n] * n))
    return [(label, fit_span(steps, span)) for label, steps in rows]


def measure(ssd, stop_time, tol, windows=(5, 21, 101), out=sys.stdout):
    """Print the table of one system; returns its rows ``(label, steps, errors)``."""
    ref = master(ssd, step=REFERENCE_STEP).run(stop_time, progress=False)
    adaptive = master(ssd, "adaptive", 1e-3, tol=tol).run(stop_time, progress=False)
    rows = [("adaptive", len(adaptive.time) - 1, signed_errors(adaptive, ref))]
    for label, steps in schedules(adaptive.time, stop_time, windows):
        r = master(ssd, steps=steps).run(stop_time, progress=False)
        rows.append((label, len(steps), signed_errors(r, ref)))
    keys = list(rows[0][2])
    print(f"{Path(ssd).stem}: {stop_time:g} s, adaptive tol {tol:g} "
          f"({adaptive.accepted_steps} accepted steps); signed errors against fixed "
          f"{REFERENCE_STEP * 1e6:g} us", file=out)
    print(f"  {'steps of':<26}{'count':>7}" + "".join(f"{k:>24}" for k in keys), file=out)
    for label, n, e in rows:
        print(f"  {label:<26}{n:7d}" + "".join(f"{e[k]:+24.2e}" for k in keys), file=out)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("systems", nargs="*", type=Path, default=[SSP / "quarter_car_mmr.ssd"])
    ap.add_argument("--stop-time", type=float, default=0.25, help="simulated time [s]")
    ap.add_argument("--tol", type=float, default=1e-4, help="the adaptive run's tolerance")
    args = ap.parse_args(argv)
    for ssd in args.systems:
        measure(ssd, args.stop_time, args.tol)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
