"""Wall and CPU time of shockfmu's master against libcosim, both pinned to one core.

The same system file and the same FMUs (default ``ssp/quarter_car_mmr.ssd``,
10 s at the file's step) are run by

* the master that ``shockfmu cosim`` runs (:class:`shockfmu.cosim.Master`),
  fixed-step Jacobi and Gauss-Seidel with zero-order hold, from
  :func:`shockfmu.ssp.ssd.read_ssd`; and its Jacobi without feed-through
  re-reads (``feedthrough=False``, "jacobi, no ft"), which is libcosim's own
  algorithm and gives libcosim's results;
* libcosim's fixed-step algorithm (libcosimpy,
  ``CosimExecution.from_ssp_file``) with a last-value observer, which reads
  every variable after every step, as the master records every output
  (``--no-observer``: none, libcosim then records nothing).

Every run is a process of its own started as ``taskset -c 0 python ...``, so
both hosts get one core and the same start-up (interpreter, imports, loading
the FMUs, whose Python code runs in that process's interpreter).  The parent
measures each child's wall time with :func:`time.perf_counter` and its CPU time
(user + system) with ``resource.getrusage(RUSAGE_CHILDREN)``; the child
reports the time from reading the system file to the last step (``sim``),
which divided by the number of macro steps is the time per macro step
(loading and initialising the FMUs included, spread over all steps).  Runs are
interleaved (libcosim, Jacobi, Gauss-Seidel, repeated) so that a drift of the
machine's speed touches all three alike; medians are printed.

On a core that other processes load, compare the CPU ratios: the wall time
then measures mostly how the scheduler shared the core. In three sessions of
30 s at 25 us (load average 4 to 9 on two cores), wall time over CPU time was
1.05 to 1.9 for libcosim (which hands every step to a worker thread and waits
for it) and 1.04 to 3.9 for the master, in no fixed order from run to run.

``--ring N`` runs, instead of a system file, a ring of ``N`` do-nothing
pass-through units (the system of ``bench_master_overhead.py``, written as an
SSD file to a temporary folder): both hosts then pay almost nothing but their
own overhead and that of the FMI calls, so the ratio compares the hosts; on
the shipped quarter car both also pay the same physics of the same FMUs.

The table also gives each host's context switches per macro step (voluntary and
involuntary, from the same ``getrusage``). libcosim hands every unit's step to a
worker thread and waits for it; on one core that is two switches per unit and
step (6 on the quarter car), which the master, stepping in its own thread, does
not pay. Their cost is the machine's (its kernel and hypervisor), not the code's,
and it moves the ratio from machine to machine.

``--instructions`` counts instead of timing: each host runs under valgrind's
callgrind to ``T / 5`` and to ``T`` (``--stop-time``, default here 0.25 s), and
the difference of the two counts of executed instructions ("I refs") over the
difference of their macro steps is the instructions per macro step, start-up
and loading left out. The count does not depend on the machine's speed or its
load, so it compares two versions of the code where wall time cannot. The
children run with ``PYTHONHASHSEED=0``, so that string hashing is the same in
every run: two runs on the quarter car then differed by less than 0.01 % for
the master and 0.1 % for libcosim (without the fixed seed by up to 0.9 %),
where wall times of one host spread by 10 to 30 % on a shared machine. It does
not count the time a context switch or a cache miss costs, which wall time
does. A run takes about 50 times as long as without valgrind.

``--calls`` runs each host once (pinned, no timing table) with every
pythonfmu slave of the process instrumented: per unit, the FMI calls that
reach the slave per macro step (``fmi2SetReal``, ``fmi2GetReal``,
``fmi2DoStep``), the value references per call, and the wall time per macro
step inside the slave's ``set_real``/``get_real``/``do_step`` and inside the
core's ``step``/``evaluate`` (time in code both hosts share; the rest of a
step is the host's own loop, ctypes or libcosim, and pythonfmu's C layer).
The instrumentation costs time of its own, so its totals are not the timed
run's.

Run::

    python benchmarks/bench_cosim_vs_libcosim.py [SYSTEM.ssd] [--stop-time 10] [--repeat 5]
                                                 [--no-observer] [--ring N] [--calls]
                                                 [--instructions]
"""

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

DEFAULT_SSD = Path(__file__).resolve().parents[1] / "ssp" / "quarter_car_mmr.ssd"
RUNNERS = ("libcosim", "jacobi", "gauss-seidel", "as-libcosim")
CORE = "0"


# ----------------------------------------------------------------- children
def instrument_slaves():
    """Count and time the calls into every pythonfmu slave loaded later in this process.

    The FMUs' Python runs in this process's interpreter (both hosts), each
    under its bundled package ``shockfmu_rt_<hash>``; an import hook wraps
    the slave class of each when pythonfmu imports it, whatever thread calls.

    Returns
    -------
    dict
        ``(unit, what) -> [calls, value references, seconds]``, filled as the run goes.
    """
    import collections
    import importlib.abc
    import importlib.machinery

    stats = collections.defaultdict(lambda: [0, 0, 0.0])
    clock = time.perf_counter

    def timed(f, key, nvr):
        def wrapper(*args):
            t0 = clock()
            r = f(*args)
            row = stats[key(args[0])]
            row[0] += 1
            row[1] += len(args[1]) if nvr else 0
            row[2] += clock() - t0
            return r
        return wrapper

    def wrap(cls):
        for name in ("set_real", "get_real", "do_step"):
            setattr(cls, name, timed(getattr(cls, name), lambda self, n=name: (self._name, n),
                                     name != "do_step"))
        attach = cls._attach

        def _attach(self, core):
            unit = type(core)
            if "_bench_timed" not in vars(unit):
                for name in ("step", "evaluate"):
                    if hasattr(unit, name):
                        setattr(unit, name, timed(getattr(unit, name),
                                                  lambda c, n=name: (c.NAME, "core." + n), False))
                unit._bench_timed = True
            return attach(self, core)

        cls._attach = _attach

    class Finder(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if not (name.startswith("shockfmu_rt_") and name.endswith(".fmu.slave")):
                return None
            spec = importlib.machinery.PathFinder.find_spec(name, path)
            if spec is None:
                return None
            run = spec.loader.exec_module

            def exec_module(module):
                run(module)
                wrap(module.UnitSlave)

            spec.loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, Finder())
    return stats


def child_master(ssd, stop_time, algorithm):
    from shockfmu.cosim.master import Master
    from shockfmu.ssp.ssd import read_ssd

    t0 = time.perf_counter()
    system = read_ssd(ssd)
    # "as-libcosim": Jacobi reading every output only after its unit's step, the algorithm
    # libcosim's fixed-step runs (results equal to 1e-11, tests/integration/
    # test_libcosim_systems.py); the others also re-read feed-through outputs.
    same = algorithm == "as-libcosim"
    result = Master(system, "jacobi" if same else algorithm, step=system.step_size,
                    extrapolation=0, feedthrough=not same).run(stop_time, progress=False)
    sim = time.perf_counter() - t0
    return {"sim": sim, "steps": int(result.accepted_steps)}


def child_libcosim(ssd, stop_time, observe=True):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from shockfmu.ssp.ssd import read_ssd

    log_output_level(CosimLogLevel.ERROR)
    step = read_ssd(ssd).step_size  # the step libcosim reads from the same annotation
    n = round(stop_time / step)
    t0 = time.perf_counter()
    execution = CosimExecution.from_ssp_file(str(ssd))
    if observe:
        observer = CosimObserver.create_last_value()
        if not execution.add_observer(observer):
            raise RuntimeError("libcosim: cannot add the observer")
    if not execution.step(n):
        raise RuntimeError(f"libcosim: stepping {ssd} failed")
    sim = time.perf_counter() - t0
    return {"sim": sim, "steps": n}


def run_child(args):
    """In the pinned process: run once, print one JSON line."""
    affinity = sorted(os.sched_getaffinity(0))
    stats = instrument_slaves() if args.calls else None
    if args.child == "libcosim":
        out = child_libcosim(args.system, args.stop_time, observe=not args.no_observer)
    else:
        out = child_master(args.system, args.stop_time, args.child)
    out["affinity"] = affinity
    if stats is not None:
        out["calls"] = [[unit, what, *row] for (unit, what), row in sorted(stats.items())]
    print("RESULT " + json.dumps(out))
    return 0


# ------------------------------------------------------------------ parent
def timed_child(runner, system, stop_time, extra=(), prefix=(), env=None):
    """Run one pinned child; return its wall [s], CPU [s], context switches and its own report.

    ``prefix``: a command the child runs under (valgrind for ``--instructions``);
    its standard error is returned as ``stderr``. ``env``: its environment
    (default this process's).
    """
    cmd = ["taskset", "-c", CORE, *prefix, sys.executable, os.path.abspath(__file__),
           str(system), "--stop-time", repr(stop_time), "--child", runner, *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    line = next((x for x in proc.stdout.splitlines() if x.startswith("RESULT ")), None)
    if proc.returncode != 0 or line is None:
        raise RuntimeError(f"{runner} failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}")
    report = json.loads(line[len("RESULT "):])
    if report["affinity"] != [int(CORE)]:
        raise RuntimeError(f"{runner} ran on cores {report['affinity']}, not {CORE} alone")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    switches = (after.ru_nvcsw - before.ru_nvcsw) + (after.ru_nivcsw - before.ru_nivcsw)
    return {"wall": wall, "cpu": cpu, "switches": switches, "stderr": proc.stderr, **report}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("system", nargs="?", type=Path, default=DEFAULT_SSD, help="SSD file")
    ap.add_argument("--stop-time", type=float, default=None,
                    help="simulated time [s] (default 10; 0.25 with --instructions)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of each host")
    ap.add_argument("--no-observer", action="store_true",
                    help="run libcosim without an observer (it then records nothing)")
    ap.add_argument("--ring", type=int, default=0, metavar="N",
                    help="run a ring of N pass-through units instead of SYSTEM")
    ap.add_argument("--calls", action="store_true",
                    help="one instrumented run per host: FMI calls per step and time in the slaves")
    ap.add_argument("--instructions", action="store_true",
                    help="count the instructions per macro step under valgrind instead of timing")
    ap.add_argument("--child", choices=RUNNERS, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.stop_time is None:
        args.stop_time = 0.25 if args.instructions else 10.0
    if not args.stop_time > 0.0:
        ap.error(f"--stop-time {args.stop_time!r}: must be > 0")
    args.system = args.system.resolve()
    if args.child:
        return run_child(args)
    if args.ring:
        import tempfile

        with tempfile.TemporaryDirectory(prefix="shockfmu-ring-") as tmp:
            args.system = write_ring(Path(tmp), args.ring)
            return compare(args)
    return compare(args)


def write_ring(folder, n, step=1e-3):
    """Write the ring of ``n`` pass-through units as ``folder/ring.ssd``; returns its path."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "cosim"))
    from unit_fmus import build_test_fmus
    from shockfmu.ssp.model import Component, Connection, Connector, System
    from shockfmu.ssp.write import write_ssd

    fmu = build_test_fmus(folder / "fmus", ["passthrough"])["passthrough"]
    comps = [Component(f"p{i}", str(fmu), connectors=[
        Connector(name="u", kind="input", type="Real"),
        Connector(name="y", kind="output", type="Real")]) for i in range(n)]
    conns = [Connection(f"p{i}", "y", f"p{(i + 1) % n}", "u", offset=1.0) for i in range(n)]
    path = folder / "ring.ssd"
    write_ssd(System(f"ring of {n}", comps, conns, start_time=0.0, step_size=step), path)
    return path


def compare(args):
    """Run the hosts interleaved on ``args.system`` and print the table."""
    if shutil.which("taskset") is None:
        raise SystemExit("taskset (util-linux) is needed to pin the runs to one core")

    from shockfmu.fmu.build import ensure_built

    ensure_built()  # the system files name ../fmus/<name>.fmu of the registry
    if args.calls:
        return print_calls(args)
    if args.instructions:
        return print_instructions(args)
    runs = {r: [] for r in RUNNERS}
    total = args.repeat * len(RUNNERS)
    for k in range(args.repeat):
        for j, r in enumerate(RUNNERS):
            extra = _child_flags(r, args.no_observer)
            runs[r].append(timed_child(r, args.system, args.stop_time, extra))
            # Progress on stderr (the table on stdout stays clean): at --stop-time 30 a
            # run takes minutes and the table comes only after all of them.
            print(f"run {k * len(RUNNERS) + j + 1}/{total}: {_label(r, args.no_observer)} "
                  f"{runs[r][-1]['wall']:.1f} s", file=sys.stderr, flush=True)
    steps = {r: runs[r][0]["steps"] for r in RUNNERS}
    if len(set(steps.values())) != 1:
        raise RuntimeError(f"the hosts took different numbers of steps: {steps}")
    n = steps["libcosim"]

    def med(r, key):
        return statistics.median(x[key] for x in runs[r])

    print(f"{args.system.name}: {args.stop_time:g} s, {n} macro steps, "
          f"each run a process pinned to core {CORE}, medians of {args.repeat}")
    print(f"  {'host':<22} {'wall [s]':>9} {'CPU [s]':>9} {'sim [s]':>9} {'per step [us]':>14}"
          f" {'wall ratio':>11} {'CPU ratio':>10} {'step ratio':>11} {'switches/step':>14}")
    base = {k: med("libcosim", k) for k in ("wall", "cpu", "sim")}
    for r in RUNNERS:
        label = _label(r, args.no_observer)
        wall, cpu, sim = med(r, "wall"), med(r, "cpu"), med(r, "sim")
        print(f"  {label:<22} {wall:9.3f} {cpu:9.3f} {sim:9.3f} {1e6 * sim / n:14.1f}"
              f" {wall / base['wall']:11.2f} {cpu / base['cpu']:10.2f}"
              f" {sim / base['sim']:11.2f} {med(r, 'switches') / n:14.2f}")
    print("  ratios: master / libcosim (< 1: the master is faster)")
    return 0


def _child_flags(runner, no_observer):
    """The child's own options: ``--no-observer`` for libcosim when asked (none for the master)."""
    return ["--no-observer"] if no_observer and runner == "libcosim" else []


def _label(runner, no_observer=False):
    """The host's name in the tables."""
    if runner == "libcosim":
        return "libcosim (no observer)" if no_observer else "libcosim (fixed step)"
    return "master (jacobi, no ft)" if runner == "as-libcosim" else f"master ({runner})"


def instructions(stderr):
    """The executed instructions that callgrind reports on ``stderr`` ("I refs")."""
    for line in stderr.splitlines():
        _, sep, count = line.partition("I   refs:")
        if sep:
            return int(count.strip().replace(",", ""))
    raise RuntimeError(f"no instruction count from valgrind:\n{stderr[-2000:]}")


def print_instructions(args):
    """Instructions per macro step of each host under callgrind (two runs, start-up removed)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        raise SystemExit("--instructions needs valgrind (its callgrind tool) on the PATH")
    import tempfile

    short = args.stop_time / 5.0
    with tempfile.TemporaryDirectory(prefix="shockfmu-callgrind-") as tmp:
        prefix = [valgrind, "--tool=callgrind", f"--callgrind-out-file={tmp}/callgrind.%p"]
        env = dict(os.environ, PYTHONHASHSEED="0")
        per_step = {}
        for r in RUNNERS:
            extra = _child_flags(r, args.no_observer)
            runs = [timed_child(r, args.system, T, extra, prefix, env)
                    for T in (short, args.stop_time)]
            steps = runs[1]["steps"] - runs[0]["steps"]
            if steps <= 0:
                raise RuntimeError(f"{r}: {runs[1]['steps']} steps to {args.stop_time:g} s, "
                                   f"{runs[0]['steps']} to {short:g} s: choose a longer run")
            per_step[r] = (instructions(runs[1]["stderr"])
                           - instructions(runs[0]["stderr"])) / steps
    print(f"{args.system.name}: instructions per macro step under callgrind, from the runs to "
          f"{short:g} s and {args.stop_time:g} s")
    print(f"  {'host':<22} {'instructions/step':>18} {'ratio':>7}")
    for r in RUNNERS:
        print(f"  {_label(r, args.no_observer):<22} {per_step[r]:18,.0f}"
              f" {per_step[r] / per_step['libcosim']:7.2f}")
    print("  ratios: master / libcosim (instructions only: a context switch or a cache miss "
          "costs time they do not count)")
    return 0


def print_calls(args):
    """One instrumented run per host on ``args.system``: the table of calls and shared time."""
    print(f"{args.system.name}: {args.stop_time:g} s, one instrumented run per host, pinned to "
          f"core {CORE}; per macro step: calls, value references per call, time [us]")
    for r in RUNNERS:
        extra = ["--calls"] + _child_flags(r, args.no_observer)
        rep = timed_child(r, args.system, args.stop_time, extra)
        n = rep["steps"]
        label = _label(r, args.no_observer)
        print(f"  {label}: {1e6 * rep['sim'] / n:.1f} us per step (sim), CPU {rep['cpu']:.2f} s")
        shared = 0.0
        for unit, what, calls, nvr, sec in rep["calls"]:
            if not what.startswith("core."):
                shared += sec
            per = f"{nvr / calls:5.1f}" if nvr else "     "
            print(f"    {unit + '.' + what:<26} {calls / n:6.2f} {per} {1e6 * sec / n:8.2f}")
        print(f"    {'in the slaves':<26} {'':6} {'':5} {1e6 * shared / n:8.2f}"
              f"  ({100 * shared / rep['sim']:.0f} % of the step)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
