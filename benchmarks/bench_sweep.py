"""Sweep throughput at 1 and 2 workers, and the sweep machinery's cost per run.

::

    python benchmarks/bench_sweep.py [--runs 12] [--stop-time 10] [--repeat 3] [--short 0.5]
                                     [--dask-defaults]

The scenario: the MMR quarter car (``ssp/quarter_car_mmr.ssd``) at a 2 ms
step, ``--stop-time`` seconds long (10 s, the scenario the issue's target
names), swept over ``--runs`` load resistances.

* *alone*: the sweep's own runs (every load resistance once, after one
  warm-up run) in this process, one after another; ``fresh`` builds a new
  master that extracts the FMUs again (what one ``shockfmu cosim`` does),
  ``kept`` keeps them extracted as a sweep worker does
  (:func:`shockfmu.sweep.run.run_scenario`).
* *sweep*: :func:`shockfmu.sweep.run.run_sweep` on a local cluster of 1 and
  of 2 worker processes (:func:`shockfmu.sweep.run.local_cluster`), after one
  warm-up run per worker (imports, FMU extraction).  Per run: the sweep's wall
  time over the runs, scheduling, transfers and Parquet writes included.

Each repetition measures the runs alone, then the 1-worker sweep, then the
2-worker sweep, so that a change of the machine's other load between them
shows as a spread of the per-repetition ratios rather than as a bias; the
medians are the figures.

The overhead of the machinery is the 1-worker sweep's time per run less the
``kept`` run alone, relative to the ``kept`` run.  The issue's targets: below
5 % of a 10 s scenario's wall time, and at least 1.8 x the throughput at 2
workers on a 2-core machine.  Wall times depend on what else the machine runs,
so the CPU times are printed too (``/proc`` through psutil, 10 ms resolution):
the run's own thread in the worker against the run alone, the worker's other
threads (event loop, monitors), and the client's process (scheduler, nanny,
client), each per run.

``--dask-defaults`` runs the clusters with dask's own monitoring settings
instead of :data:`shockfmu.sweep.run.SWEEP_DASK_CONFIG`, for comparison.

``--short`` repeats the 1-worker comparison with runs of that many seconds: the
part of the overhead that does not grow with the run (scheduling, transfers,
Parquet) is the difference per run there, printed as a share of the 10 s run
alone.
"""

from __future__ import annotations

import argparse
import os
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
name = "{name}"
system = "{SYSTEM.as_posix()}"
stop_time = {stop_time}
step = 2e-3
settle = {min(1.0, stop_time / 2)}
[parameters."absorber.R_load"]
start = {lo}
stop = {hi}
num = {runs}
scale = "log"
unit = "ohm"
""")
    return path


def alone(spec, reuse):
    """Mean wall time and thread CPU time [s] of the sweep's runs, each once, in this process.

    The same runs as the sweep: the run time depends on the load (the clutch's
    events), so a few of them would not stand for the sweep's mean.
    """
    from shockfmu.ssp.ssd import read_ssd
    from shockfmu.sweep.run import run_scenario

    walls, cpus = [], []
    runs = spec.runs()
    for i, r in enumerate([runs[0]] + runs):  # the first one warms up imports and caches
        system = read_ssd(spec.system)
        for key, value in r.start_values.items():
            comp, _, var = key.partition(".")
            system.component(comp).parameters[var] = value
        t0, c0 = time.perf_counter(), time.thread_time()
        run_scenario(system, spec.stop_time, spec.step, spec.settle, reuse_fmus=reuse)
        if i:
            walls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
    return statistics.fmean(walls), statistics.fmean(cpus)


def _cpu(proc):
    """User + system CPU time [s] of a process, and of each of its threads by id."""
    t = proc.cpu_times()
    return t.user + t.system, {th.id: th.user_time + th.system_time for th in proc.threads()}


class Cluster:
    """A warmed-up local cluster of ``workers`` processes and its CPU accounting."""

    def __init__(self, workers, tmp):
        import psutil
        from distributed import Client

        from shockfmu.sweep.run import local_cluster, run_sweep
        from shockfmu.sweep.spec import load_sweep

        t0 = time.perf_counter()
        self.cluster = local_cluster(workers)
        self.client = Client(self.cluster)
        self.start = time.perf_counter() - t0
        self.workers = [psutil.Process(pid) for pid in self.client.run(os.getpid).values()]
        self.me = psutil.Process()
        self.tmp, self.n = Path(tmp), 0
        warm = load_sweep(sweep_file(self.tmp, workers, 2.0, lo=1000.0, hi=2000.0,
                                     name=f"warm{workers}"))
        run_sweep(warm, self.tmp / f"warm{workers}-{id(self)}", client=self.client,
                  progress=False)

    def sweep(self, spec):
        """Run ``spec``; wall time [s], mean in-worker run time [s] and CPU per run [s]."""
        from shockfmu.sweep.run import run_sweep
        from shockfmu.sweep.store import read_runs

        self.n += 1
        out_dir = self.tmp / f"sweep-{id(self)}-{self.n}"
        me0, w0 = _cpu(self.me), [_cpu(w) for w in self.workers]
        out = run_sweep(spec, out_dir, client=self.client, progress=False)
        me1, w1 = _cpu(self.me), [_cpu(w) for w in self.workers]
        runs = len(spec.runs())
        assert out.ok == runs, out.format()
        task = other = 0.0
        for (_, th0), (_, th1) in zip(w0, w1):
            used = sorted((th1[k] - th0.get(k, 0.0) for k in th1), reverse=True)
            task += used[0]  # the thread that ran the co-simulations
            other += sum(used[1:])
        in_worker = statistics.fmean(read_runs(out_dir).column("wall_time").to_pylist())
        return {"wall": out.wall_time, "in_worker": in_worker, "task_cpu": task / runs,
                "other_cpu": other / runs, "client_cpu": (me1[0] - me0[0]) / runs}

    def close(self):
        self.client.close()
        self.cluster.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=12)
    ap.add_argument("--stop-time", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--short", type=float, default=0.5,
                    help="stop time [s] of the fixed-cost comparison (0: skip it)")
    ap.add_argument("--dask-defaults", action="store_true",
                    help="dask's own monitoring settings on the clusters, for comparison")
    args = ap.parse_args(argv)

    from shockfmu.sweep import run as sweep_run
    from shockfmu.sweep.spec import load_sweep

    if args.dask_defaults:
        sweep_run.SWEEP_DASK_CONFIG = {"distributed.scheduler.allowed-failures": 1}

    n = args.runs
    print(f"scenario: MMR quarter car, {args.stop_time:g} s at 2 ms, {n} load resistances, "
          f"{args.repeat} repetitions, "
          + ("dask's monitoring defaults" if args.dask_defaults else "SWEEP_DASK_CONFIG")
          + f", load average {os.getloadavg()[0]:.2f} at the start")
    over, speedup = [], []
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        spec = load_sweep(sweep_file(tmp, n, args.stop_time))
        fresh, _ = alone(spec, False)
        print(f"alone, fresh master (FMUs extracted per run): {fresh:.3f} s per run")
        for rep in range(args.repeat):
            kept, kept_cpu = alone(spec, True)
            one = Cluster(1, tmp)
            try:
                s1 = one.sweep(spec)
            finally:
                one.close()
            two = Cluster(2, tmp)
            try:
                s2 = two.sweep(spec)
            finally:
                two.close()
            per1 = s1["wall"] / n
            over.append(per1 / kept - 1)
            speedup.append(s1["wall"] / s2["wall"])
            print(f"[{rep + 1}] alone, FMUs kept: {kept:.3f} s per run (CPU {kept_cpu:.3f} s); "
                  f"sweep, 1 worker: {per1:.3f} s per run ({n / s1['wall']:.3f} runs/s, "
                  f"in the worker {s1['in_worker']:.3f} s) = {100 * over[-1]:+.1f} %; "
                  f"2 workers: {n / s2['wall']:.3f} runs/s = {speedup[-1]:.2f} x "
                  f"(cluster start {one.start:.2f} s / {two.start:.2f} s)")
            print(f"    CPU per run, 1 worker: the run {s1['task_cpu']:.3f} s (alone "
                  f"{kept_cpu:.3f} s), the worker's other threads {s1['other_cpu']:.4f} s, "
                  f"the client's process {s1['client_cpu']:.4f} s; machinery "
                  f"{100 * (s1['other_cpu'] + s1['client_cpu']) / kept_cpu:.1f} % of the run's "
                  "CPU")
        fixed = None
        if args.short > 0:
            short = load_sweep(sweep_file(tmp, n, args.short, name="short"))
            s_kept, _ = alone(short, True)
            one = Cluster(1, tmp)
            try:
                s1 = one.sweep(short)
            finally:
                one.close()
            fixed = s1["wall"] / n - s_kept
            print(f"runs of {args.short:g} s: alone {s_kept:.4f} s, sweep 1 worker "
                  f"{s1['wall'] / n:.4f} s per run: {1000 * fixed:+.1f} ms per run that does "
                  f"not grow with the run, {100 * fixed / kept:+.2f} % of the "
                  f"{args.stop_time:g} s run alone")
    print(f"throughput 2 workers / 1 worker: median {statistics.median(speedup):.2f} x "
          f"(range {min(speedup):.2f}-{max(speedup):.2f})")
    print(f"sweep machinery per run: median {100 * statistics.median(over):+.1f} % of the "
          f"{args.stop_time:g} s run alone with FMUs kept (range {100 * min(over):+.1f} to "
          f"{100 * max(over):+.1f} %); load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
