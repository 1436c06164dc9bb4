"""Sweep throughput at 1 and 2 workers, and the sweep machinery's cost per run.

::

    python benchmarks/bench_sweep.py [--runs 10] [--stop-time 10]

The scenario: the MMR quarter car (``ssp/quarter_car_mmr.ssd``) at a 2 ms
step, ``--stop-time`` seconds long, swept over ``--runs`` load resistances.

* *alone*: the sweep's own runs (every load resistance once, after one warm-up run)
  in this process, one run after another;
  ``fresh`` builds a new master that extracts the FMUs again (what one
  ``shockfmu cosim`` does), ``kept`` keeps them extracted as a sweep worker
  does (:func:`shockfmu.sweep.run.run_scenario`).
* *sweep*: :func:`shockfmu.sweep.run.run_sweep` on a local cluster of 1 and of
  2 worker processes, after one warm-up run per worker (imports, FMU
  extraction); the cluster's start is printed separately.  Per run: the
  sweep's wall time over the runs, scheduling, transfers and Parquet writes
  included.

The overhead of the machinery is the sweep's time per run at 1 worker less
the ``kept`` run alone, relative to the ``kept`` run.  The issue's targets:
below 5 % of a 10 s scenario's wall time, and at least 1.8 x the
throughput at 2 workers on a 2-core machine (other load on the machine
lowers the second figure).  *Runs in progress on average* (the runs' summed
wall time over the sweep's) tells how well the workers are kept busy,
whatever else the machine runs: 1 and 2 when nothing waits for the
scheduler.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "ssp" / "quarter_car_mmr.ssd"


def sweep_file(directory, runs, stop_time, lo=5.0, hi=500.0, name="bench"):
    path = Path(directory) / f"{name}.toml"
    path.write_text(f"""
[sweep]
name = "bench"
system = "{SYSTEM.as_posix()}"
stop_time = {stop_time}
step = 2e-3
settle = 1.0
[parameters."absorber.R_load"]
start = {lo}
stop = {hi}
num = {runs}
scale = "log"
unit = "ohm"
""")
    return path


def alone(spec, reuse):
    """Mean wall time [s] of the sweep's runs, each once, in this process.

    The same runs as the sweep: the run time depends on the load (the clutch's
    events), so a few of them would not stand for the sweep's mean.
    """
    from shockfmu.ssp.ssd import read_ssd
    from shockfmu.sweep.run import run_scenario

    times = []
    runs = spec.runs()
    for i, r in enumerate([runs[0]] + runs):  # the first one warms up imports and caches
        system = read_ssd(spec.system)
        for key, value in r.start_values.items():
            comp, _, var = key.partition(".")
            system.component(comp).parameters[var] = value
        t0 = time.perf_counter()
        run_scenario(system, spec.stop_time, spec.step, spec.settle, reuse_fmus=reuse)
        if i:
            times.append(time.perf_counter() - t0)
    return statistics.fmean(times), times


def sweep(spec, workers, tmp):
    from distributed import Client

    from shockfmu.sweep.run import local_cluster, run_sweep
    from shockfmu.sweep.spec import load_sweep
    from shockfmu.sweep.store import read_runs

    t0 = time.perf_counter()
    cluster = local_cluster(workers)
    client = Client(cluster)
    start = time.perf_counter() - t0
    try:
        warm = load_sweep(sweep_file(Path(tmp), workers, 2.0, lo=1000.0, hi=2000.0,
                                     name=f"warm{workers}"))
        run_sweep(warm, Path(tmp) / f"warm{workers}", client=client, progress=False)
        out = run_sweep(spec, Path(tmp) / f"w{workers}", client=client, progress=False)
    finally:
        client.close()
        cluster.close()
    assert out.ok == len(spec.runs()), out.format()
    busy = sum(read_runs(Path(tmp) / f"w{workers}").column("wall_time").to_pylist())
    return out.wall_time, start, busy / out.wall_time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--stop-time", type=float, default=10.0)
    args = ap.parse_args(argv)

    from shockfmu.sweep.spec import load_sweep

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        spec = load_sweep(sweep_file(tmp, args.runs, args.stop_time))
        fresh, _ = alone(spec, False)
        kept, _ = alone(spec, True)
        wall1, start1, busy1 = sweep(spec, 1, tmp)
        wall2, start2, busy2 = sweep(spec, 2, tmp)
    n = args.runs
    per1 = wall1 / n
    print(f"scenario: MMR quarter car, {args.stop_time:g} s at 2 ms, {n} load resistances")
    print(f"alone, fresh master (FMUs extracted per run): {fresh:.3f} s per run")
    print(f"alone, FMUs kept extracted:                   {kept:.3f} s per run")
    print(f"sweep, 1 worker:  {wall1:.2f} s, {n / wall1:.3f} runs/s, {per1:.3f} s per run, "
          f"runs in progress on average {busy1:.2f} (cluster start {start1:.2f} s)")
    print(f"sweep, 2 workers: {wall2:.2f} s, {n / wall2:.3f} runs/s, "
          f"runs in progress on average {busy2:.2f} (cluster start {start2:.2f} s)")
    print(f"throughput 2 workers / 1 worker: {wall1 / wall2:.2f} x")
    print(f"sweep machinery per run: {per1 - kept:+.3f} s = {100 * (per1 - kept) / kept:+.1f} % "
          f"of the run alone with FMUs kept; {100 * (per1 - fresh) / fresh:+.1f} % against a "
          "fresh master")


if __name__ == "__main__":
    main()
