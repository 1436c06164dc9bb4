"""Run a sweep on dask.distributed: a local cluster of worker processes or an existing one.

The client sends the system and the bytes of its FMUs to every worker once,
as a worker plugin (:class:`SweepPlugin`; a worker that joins or restarts
later gets it too).  Each worker keeps the FMU files, the extracted FMUs and
their imported slave code for the whole sweep and runs one co-simulation at
a time; a run is a new instance of the already extracted FMUs.  Tasks carry
only the run's start values.

Rows reach ``DIR/runs.parquet`` as runs finish (:mod:`shockfmu.sweep.store`).
A run that raises is recorded as ``failed`` with its message; a run whose
worker dies (a crashed FMU, a killed process) is retried once on another
worker, then recorded as ``failed``.  Ctrl-C keeps every finished row;
rerunning the same command runs only what is missing.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import math
import os
import sys
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from distributed import WorkerPlugin

from shockfmu.errors import ParameterError, ShockFMUError
from shockfmu.outputs import replaced_atomically
from shockfmu.sweep.store import RunStore

__all__ = ["SweepOutcome", "SweepPlugin", "Progress", "run_scenario", "run_sweep"]

_NAN = float("nan")


# ======================================================== the cosim adapter
# Everything the sweep asks of shockfmu.cosim is in run_scenario(): building
# the master, running it, and reducing its result to the sweep's metrics.


def run_scenario(system, stop_time, step, settle=0.0, options=None, reuse_fmus=True,
                 time_limit=None):
    """Run one co-simulation of ``system`` and return its summary metrics.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        With the run's start values already set.
    stop_time, step, settle : float
        End time, communication step and the seconds left out of the RMS
        figures [s].
    options : dict, optional
        Further :class:`~shockfmu.cosim.master.Master` options
        (``algorithm``, ``coupling``).
    reuse_fmus : bool
        Keep each FMU extracted (and its Python slave code imported) in this
        process for the next run, instead of extracting it again (the master
        is given a pool that keeps the extraction).
    time_limit : float, optional
        Wall time the run may take [s]: beyond it the run stops at the end of
        its current step (:meth:`~shockfmu.cosim.master.Master.request_stop`).

    Returns
    -------
    dict
        Every metric of :data:`shockfmu.sweep.spec.METRICS` (NaN when the
        system has no such signal).

    Raises
    ------
    CouplingError
        When the run reached ``time_limit`` (the message says where it stopped).
    """
    from shockfmu.cosim.fmi import FMUPool
    from shockfmu.cosim.master import Master
    from shockfmu.scenarios.vehicles import static_tire_load

    options = dict(options or {})
    pool = FMUPool(keep=reuse_fmus)
    master = Master(system, step=step, pool=pool, **options)
    timer = None
    if time_limit is not None:
        timer = threading.Timer(time_limit, master.request_stop)
        timer.daemon = True
        timer.start()
    try:
        result = master.run(stop_time, progress=False)
    finally:
        if timer is not None:
            timer.cancel()
    if result.partial:  # only the timer asks this master to stop
        from shockfmu.errors import CouplingError

        where = result.partial.partition(";")[0].replace("interrupted", "stopped", 1)
        raise CouplingError(f"time_limit = {time_limit:g} s of wall time per run reached: "
                            f"{where}")
    s = result.summary(settle=settle, static_load=static_tire_load)

    def largest(values):
        values = [v for v in values if v is not None and math.isfinite(v)]
        return max(values) if values else _NAN

    absorbers = list(s.absorbers.values())
    return {"P_avg": float(s.P_avg_total) if absorbers else _NAN,
            "P_peak": float(s.P_peak_total) if absorbers else _NAN,
            "a_w": largest(s.a_w.values()),
            "tire_load": largest(s.tire_load.values()),
            "x_rms": largest(a["x_rms"] for a in absorbers),
            "x_peak": largest(a["x_peak"] for a in absorbers),
            "v_rms": largest(a["v_rms"] for a in absorbers)}
# ================================================== end of the cosim adapter


_WORKER_DIR = {}  # "tmp": this process's folder of FMU files when it is no dask worker
_RUN_LOCK = threading.Lock()  # one co-simulation per process: FMUs share the interpreter


def _set_start_values(system, start_values):
    for key, value in start_values.items():
        comp, _, var = key.partition(".")
        system.component(comp).parameters[var] = value
    return system


class SweepPlugin(WorkerPlugin):
    """What every worker of one sweep needs: the system and its FMU files.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        As read on the client (FMU paths of the client's machine).
    spec : shockfmu.sweep.spec.SweepSpec
        Stop time, step, settle, options and metrics of the runs.

    Notes
    -----
    ``setup`` (on the worker) writes the FMU files into the worker's
    directory, content-addressed, and points the system at them: the workers
    need shockfmu installed but not the client's files.
    """

    idempotent = True

    def __init__(self, system, spec):
        self.name = f"shockfmu-sweep-{uuid.uuid4().hex[:12]}"
        self.system = system
        self.stop_time, self.step, self.settle = spec.stop_time, spec.step, spec.settle
        self.options = dict(spec.options)
        self.time_limit = spec.time_limit
        self.metrics = list(spec.metrics)
        self.blobs = {}
        for c in system.components:
            data = Path(c.source).read_bytes()
            self.blobs[c.name] = (Path(c.source).name, data)
        self.worker_system = None
        self.address = "local"

    def setup(self, worker=None):
        """Materialise the FMU files on this worker (once).

        Parameters
        ----------
        worker : distributed.Worker, optional
            The worker (its ``local_directory`` holds the files); ``None`` in
            a plain process (a temporary folder, removed at exit).
        """
        from shockfmu.cosim.fmi import keep_fmus_in

        root = Path(getattr(worker, "local_directory", None) or _local_dir())
        keep_fmus_in(root)  # the runs' extractions too: the worker's folder goes with it
        system = copy.deepcopy(self.system)
        for c in system.components:
            name, data = self.blobs[c.name]
            digest = hashlib.sha256(data).hexdigest()[:16]
            path = root / "shockfmu-fmus" / digest / name
            if not path.is_file():
                path.parent.mkdir(parents=True, exist_ok=True)
                with replaced_atomically(path) as tmp:  # workers may share the folder
                    tmp.write_bytes(data)
            c.source = str(path)
        self.worker_system = system
        self.address = getattr(worker, "address", "local")

    def teardown(self, worker=None):
        """Nothing to undo: the worker's directory goes with the worker.

        Parameters
        ----------
        worker : distributed.Worker, optional
            The worker the plugin leaves.
        """

    def run(self, index, rid, values, start_values):
        """One run: the row of the results table (never raises for a failed run).

        Parameters
        ----------
        index : int
            Position of the run in the sweep.
        rid : str
            Its ``run_id``.
        values : dict
            Swept parameter -> value in the sweep file's unit (for the row).
        start_values : dict
            ``unit.variable`` -> start value in the FMU's unit, swept and fixed.

        Returns
        -------
        dict
            The row: ``run_id``, ``index``, the swept values, the metrics,
            ``status`` (``"ok"`` / ``"failed"``), ``error``, ``wall_time`` [s]
            and ``worker``.
        """
        if self.worker_system is None:
            self.setup(None)
        row = {"run_id": rid, "index": index, **values, "worker": self.address}
        with _RUN_LOCK:
            t0 = time.perf_counter()
            try:
                system = _set_start_values(copy.deepcopy(self.worker_system), start_values)
                metrics = run_scenario(system, self.stop_time, self.step, self.settle,
                                       self.options, time_limit=self.time_limit)
                row.update({m: metrics[m] for m in self.metrics}, status="ok", error=None)
            except Exception as exc:  # a failing run is a row, not the end of the sweep
                row.update({m: None for m in self.metrics}, status="failed",
                           error=f"{type(exc).__name__}: {exc}")
            row["wall_time"] = time.perf_counter() - t0
        return row


def _local_dir():
    import atexit
    import shutil
    import tempfile

    if "tmp" not in _WORKER_DIR:
        d = tempfile.mkdtemp(prefix="shockfmu-sweep-")
        _WORKER_DIR["tmp"] = d
        atexit.register(shutil.rmtree, d, ignore_errors=True)
    return _WORKER_DIR["tmp"]


class _IgnoreInterrupt(WorkerPlugin):
    """Ctrl-C is for the client: the local workers it started are closed by it.

    The worker's dask log shows errors only, as the client's does while it runs
    the sweep (:func:`_dask_errors_only`): a process group signalled at once
    (a batch scheduler's SIGTERM) would otherwise print the tracebacks of the
    connections it closes, which dask logs as information.
    """

    name = "shockfmu-sweep-ignore-sigint"
    idempotent = True

    def setup(self, worker=None):
        import logging
        import signal

        logging.getLogger("distributed").setLevel(logging.ERROR)
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the main thread: nothing to do
            pass


@contextlib.contextmanager
def _dask_errors_only():
    """Dask's log below ERROR is not shown in the block (restored after it)."""
    import logging

    log = logging.getLogger("distributed")
    old = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(old)


def _task(plugin_name, index, rid, values, start_values):
    """The dask task: find this sweep's plugin on the worker and run one point."""
    from distributed import get_worker

    plugin = get_worker().plugins[plugin_name]
    return plugin.run(index, rid, values, start_values)


# ==================================================================== progress
class Progress:
    """Runs done and failed, throughput and time left, on one line of ``stream``.

    Parameters
    ----------
    total : int
        Runs this invocation has to do.
    skipped : int
        Runs already in the results (not counted in the throughput).
    stream : file, optional
        Default ``sys.stderr``; redrawn in place on a terminal, else a line
        every ``every`` seconds.
    enabled : bool
        Draw at all (``False``: only count).
    every : float
        Seconds between lines when ``stream`` is not a terminal [s].
    width : int
        Characters of the bar.
    """

    def __init__(self, total, skipped=0, stream=None, enabled=True, every=10.0, width=24):
        self.total, self.skipped = total, skipped
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every, self.width = every, width
        self.ok = self.failed = 0
        self.t0 = time.perf_counter()
        self._last = -math.inf

    @property
    def done(self):
        return self.ok + self.failed

    def line(self):
        """The progress text.

        Returns
        -------
        str
            Bar, runs done of the total (ok, failed, done before), runs per
            second, elapsed time and estimated time left.
        """
        elapsed = time.perf_counter() - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 and left else ("0 s" if not left else "?")
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * self.width))
        return (f"sweep [{bar:<{self.width}}] {self.done}/{self.total} runs "
                f"({self.ok} ok, {self.failed} failed"
                + (f", {self.skipped} done before" if self.skipped else "")
                + f"), {rate:.3g} runs/s, {elapsed:.0f} s elapsed, ETA {eta}")

    def update(self, ok=0, failed=0):
        """Count finished runs and redraw.

        Parameters
        ----------
        ok : int
            Runs that just succeeded.
        failed : int
            Runs that just failed.
        """
        self.ok += ok
        self.failed += failed
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            self.stream.write("\r" + self.line())
            self.stream.flush()
        elif now - self._last >= self.every or self.done == self.total:
            self._last = now
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def close(self):
        """End the line on a terminal."""
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ====================================================================== sweep
@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    total : int
        Runs of the sweep.
    skipped : int
        Runs found finished in the folder and not run again.
    ok, failed : int
        Runs of this invocation that succeeded / failed.
    wall_time : float
        Seconds from submitting the first run to the last row [s].
    interrupted : bool
        Ctrl-C stopped the sweep (the finished rows are kept).
    results : Path or None
        ``DIR/runs.parquet``.
    """

    total: int
    skipped: int
    ok: int
    failed: int
    wall_time: float
    interrupted: bool = False
    results: Path | None = None

    @property
    def throughput(self):
        """Runs per second of this invocation."""
        n = self.ok + self.failed
        return n / self.wall_time if self.wall_time > 0 else _NAN

    def format(self):
        """One line for the terminal.

        Returns
        -------
        str
            Runs done (ok, failed), wall time, throughput, runs found done,
            the sweep's size and the results file.
        """
        head = "sweep interrupted" if self.interrupted else "sweep done"
        return (f"{head}: {self.ok + self.failed} runs ({self.ok} ok, {self.failed} failed) "
                f"in {self.wall_time:.3g} s ({self.throughput:.3g} runs/s), {self.skipped} "
                f"already done, {self.total} in the sweep; results: {self.results}")


# Settings of the local cluster's processes. dask's defaults sample every worker's stacks
# every 10 ms for its dashboard profile, check the event loop every 20 ms and the memory
# every 100 ms, and take system statistics every 500 ms. A run holds the worker's GIL for
# its whole length, so each of these wakes up against it: measured on the MMR quarter car
# (benchmarks/bench_sweep.py), the worker's own threads took 3 % of the sweep's wall time
# and the client's process (scheduler and nanny) another 3 %; with these settings 0.7 % and
# 1.5 %. The memory monitor still acts, once a second. Nothing here changes a result.
#
# One task at a time per worker thread (``worker-saturation`` 1.0; dask's default 1.1 gives a
# one-thread worker two): a task queued on a worker whose running FMU kills the process is
# counted as a suspect of that death, so a finished run whose result was lost with the
# worker, and was queued again behind a crashing run, was recorded as failed. With one
# task per thread only the run that was running when the process died is a suspect.
SWEEP_DASK_CONFIG = {
    "distributed.scheduler.allowed-failures": 1,
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}


def local_cluster(workers):
    """A :class:`distributed.LocalCluster` of ``workers`` single-threaded processes on 127.0.0.1.

    A task is retried once when its worker dies (``allowed-failures = 1``):
    a worker killed from outside costs the run a second try, an FMU that
    crashes its process is recorded as failed after two tries.  The
    processes run with :data:`SWEEP_DASK_CONFIG` (no stack sampling, fewer
    monitoring wake-ups).

    Parameters
    ----------
    workers : int
        Worker processes, one thread each (>= 1).

    Returns
    -------
    distributed.LocalCluster
        Started; the caller closes it.
    """
    import logging

    import dask
    from distributed import LocalCluster

    if not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers = {workers!r}: must be an integer >= 1")
    with dask.config.set(SWEEP_DASK_CONFIG):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            host="127.0.0.1", dashboard_address=None,
                            # No dashboard; the scheduler's HTTP routes on a free port of
                            # the loopback interface.
                            scheduler_kwargs={"dashboard": False,
                                              "dashboard_address": "127.0.0.1:0"},
                            silence_logs=logging.ERROR)


def run_sweep(spec, out_dir, workers=None, scheduler=None, client=None, progress=True,
              retry_failed=False, on_rows=None, stream=None):
    """Run the missing runs of ``spec`` and write their rows into ``out_dir``.

    Parameters
    ----------
    spec : shockfmu.sweep.spec.SweepSpec
        The sweep, as :func:`shockfmu.sweep.spec.load_sweep` reads it.
    out_dir : str or Path
        Results folder (``runs.parquet``, ``runs.parts/``, ``sweep.json``).
    workers : int, optional
        Worker processes of the local cluster (default: the CPUs available).
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:8786``); its
        workers need shockfmu installed.
    client : distributed.Client, optional
        Use this client (and its cluster) instead; it is not closed.
    progress : bool
        Progress bar on ``stream`` (default stderr).
    retry_failed : bool
        Run the runs recorded as failed again.
    on_rows : callable, optional
        Called with the list of rows of each finished batch, after they
        are on disk.
    stream : file, optional
        Where the progress bar goes (default ``sys.stderr``).

    Returns
    -------
    SweepOutcome
        Runs done, skipped, failed, the wall time and the results file.
    """
    # The local cluster is ours: its log of closed connections is not the user's.
    own = client is None and scheduler is None
    with _dask_errors_only() if own else contextlib.nullcontext():
        return _run_sweep(spec, out_dir, workers, scheduler, client, progress, retry_failed,
                          on_rows, stream)


def _run_sweep(spec, out_dir, workers, scheduler, client, progress, retry_failed, on_rows,
               stream):
    from distributed import Client, as_completed

    from shockfmu.ssp.ssd import read_ssd

    store = RunStore(out_dir, spec)
    runs = spec.runs()
    done = store.finished()
    keep = {rid for rid, status in done.items() if status == "ok" or not retry_failed}
    todo = [r for r in runs if r.run_id not in keep]
    skipped = len(runs) - len(todo)
    bar = Progress(len(todo), skipped, stream=stream, enabled=progress)
    outcome = SweepOutcome(total=len(runs), skipped=skipped, ok=0, failed=0, wall_time=0.0)
    if not todo:
        outcome.results = store.consolidate()
        return outcome
    own_cluster = own_client = None
    if client is None:
        if scheduler is not None:
            client = own_client = Client(scheduler)
        else:
            own_cluster = local_cluster(workers or len(os.sched_getaffinity(0)))
            client = own_client = Client(own_cluster)
            client.register_plugin(_IgnoreInterrupt())
    system = read_ssd(spec.system)
    for key, value in spec.fixed.items():
        _set_start_values(system, {key: value})
    plugin = SweepPlugin(system, spec)
    by_key = {}
    t0 = time.perf_counter()
    try:
        client.register_plugin(plugin, name=plugin.name)
        tag = plugin.name.rpartition("-")[2]
        futures = []
        for r in todo:
            f = client.submit(_task, plugin.name, r.index, r.run_id, r.values, r.start_values,
                              key=f"shockfmu-run-{r.run_id}-{tag}", pure=False)
            by_key[f.key] = r
            futures.append(f)
        bar.t0 = time.perf_counter()  # throughput of the runs, not of the cluster's start
        try:
            for batch in as_completed(futures).batches():
                rows = [_row_of(f, by_key[f.key], spec) for f in batch]
                store.append(rows)
                ok = sum(row["status"] == "ok" for row in rows)
                outcome.ok += ok
                outcome.failed += len(rows) - ok
                bar.update(ok, len(rows) - ok)
                if on_rows is not None:
                    on_rows(rows)
        except KeyboardInterrupt:
            outcome.interrupted = True
            client.cancel(futures)
    finally:
        outcome.wall_time = time.perf_counter() - t0
        bar.close()
        try:
            if own_client is None:
                client.unregister_worker_plugin(plugin.name)
        except Exception:  # a plugin left on a shared cluster only costs its memory
            pass
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
        outcome.results = store.consolidate()
    return outcome


def _row_of(future, run, spec):
    """The row of a finished future; a task that did not return (its worker died) fails."""
    try:
        return future.result()
    except Exception as exc:  # KilledWorker, a lost connection, ...
        from distributed import KilledWorker

        error = f"{type(exc).__name__}: {exc}"
        if isinstance(exc, KilledWorker):
            error = ("the worker process died each time it ran this run (an FMU that "
                     "crashes its process?); " + error)
        return {"run_id": run.run_id, "index": run.index, **run.values,
                **{m: None for m in spec.metrics}, "status": "failed", "error": error,
                "wall_time": None, "worker": None}


def check_scheduler(address):
    """Refuse an address that does not name a protocol (``tcp://host:8786``).

    Parameters
    ----------
    address : str
        The ``--scheduler`` argument.

    Returns
    -------
    str
        ``address``, unchanged.

    Raises
    ------
    ShockFMUError
        When it is not a string with ``://``.
    """
    if not isinstance(address, str) or "://" not in address:
        raise ShockFMUError(f"--scheduler {address!r}: expected an address like "
                            "tcp://host:8786")
    return address
