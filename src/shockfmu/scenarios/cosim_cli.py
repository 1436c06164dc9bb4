"""``shockfmu cosim``: run a system (an SSD/SSP file, a shipped system, or the built-in one).

::

    shockfmu cosim [SYSTEM.ssd|.ssp] [--stop-time T] [--step H]
                   [--algorithm gauss-seidel|jacobi|adaptive] [--extrapolation 0|1|2]
                   [--coupling explicit|implicit] [--no-feedthrough] [--tol TOL]
                   [--param unit.var=value ...] [--out DIR] [--csv-every N]
                   [--settle S] [--no-plots] [--timings]

Without a system file it runs the built-in default
(:func:`shockfmu.scenarios.builtin.default_system`: quarter car + MMR absorber
on an ISO 8608 class C road at 30 mph, 60 s) and prints the summary.  A
SYSTEM that is not a file but the name of a shipped system
(``quarter_car_mmr``, see :func:`shockfmu.scenarios.systems.shipped_systems`)
runs that one, so the shipped systems run from any folder and from an
installed package.  With
``--out`` it also writes ``results.csv`` (units in the header),
``summary.txt`` and ``cosim_signals.png``.

The results stream: the communication points go to the CSV file and into
the summary figures in chunks while the run goes on, so memory does not grow
with the length of the run.  Every file is written to a temporary name in
the output folder and renamed when complete, and a lock on the folder makes
a second run on the same ``--out`` stop with a message instead of mixing its
files with the first one's.  The folder is checked (a folder, writable, not
in use) before the run starts.

Ctrl-C (SIGINT) or SIGTERM stops the run at the end of its current step; the
files are written with what was done, the summary says they are partial, the
FMUs are freed and the temporary folders removed; the exit status is 130
(SIGINT) or 143 (SIGTERM).  A second signal ends the process at once.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from pathlib import Path

from shockfmu.errors import ShockFMUError
from shockfmu.outputs import OutputLock, replaced_atomically

__all__ = ["MAX_STEPS", "build_parser", "main"]

#: Most communication steps a run may have; beyond it the run is refused.
MAX_STEPS = 10**9

def _param(item):
    name, sep, value = item.partition("=")
    if not sep or "." not in name:
        raise argparse.ArgumentTypeError(f"{item!r}: expected unit.var=value")
    value = value.strip()
    try:
        return name.strip(), float(value)
    except ValueError:
        return name.strip(), value  # a String parameter (e.g. a profile file)


def _finite_float(text, strict):
    """``float(text)``, finite and > 0 (``strict``) or >= 0, for argparse."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a number") from None
    if not (math.isfinite(x) and (x > 0 if strict else x >= 0)):
        raise argparse.ArgumentTypeError(
            f"{text!r}: must be a finite number {'>' if strict else '>='} 0")
    return x


def _positive_float(text):
    return _finite_float(text, strict=True)


def _non_negative_float(text):
    return _finite_float(text, strict=False)


def _positive_int(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 1")
    return n


def build_parser(prog="shockfmu cosim"):
    """The argument parser of ``shockfmu cosim``.

    Parameters
    ----------
    prog : str
        Program name in the usage line.

    Returns
    -------
    argparse.ArgumentParser
        The parser; ``system`` is an SSD/SSP path or a shipped system's name.
    """
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    ap.add_argument("system", nargs="?",
                    help="SSD or SSP file, or the name of a shipped system (quarter_car_mmr, "
                         "...; default: built-in quarter car)")
    ap.add_argument("--stop-time", type=_positive_float,
                    help="end time [s] (default: the system's, 60 s for the built-in one)")
    ap.add_argument("--step", type=_positive_float,
                    help="communication step [s] (initial step for adaptive; default: the "
                         "system's, else 1 ms; 2 ms for the built-in one)")
    ap.add_argument("--algorithm", default="gauss-seidel",
                    choices=["gauss-seidel", "jacobi", "adaptive"])
    ap.add_argument("--extrapolation", type=int, default=0, choices=[0, 1, 2],
                    help="order of the input extrapolation (the summary names a source "
                         "that a straight line predicted worse than holding its value)")
    ap.add_argument("--coupling", default="explicit", choices=["explicit", "implicit"],
                    help="implicit: every unit steps with its inputs' end-of-step values "
                         "(Newton with rollback), for reflected inertia that is always "
                         "engaged (behind a one-way clutch the explicit step is the more "
                         "accurate)")
    ap.add_argument("--no-feedthrough", action="store_true",
                    help="read each output only right after its unit's step (libcosim's "
                         "fixed-step algorithm; with --algorithm jacobi the results match it)")
    ap.add_argument("--tol", type=_positive_float, default=1e-3,
                    help="relative tolerance (adaptive)")
    ap.add_argument("--error-estimate", default="doubling", choices=["doubling", "energy", "both"],
                    help="what the adaptive step control measures: step doubling (default), "
                         "the bonds' energy residual, or both")
    ap.add_argument("--vehicle", default="auto", choices=["auto", "c", "python"],
                    help="quarter car FMU of the built-in system: written in C, pythonfmu, or "
                         "C when a compiler is at hand (auto)")
    ap.add_argument("--param", action="append", type=_param, default=[], metavar="UNIT.VAR=VALUE",
                    help="start value of a parameter or input (repeatable)")
    ap.add_argument("--out", type=Path, default=Path("out/cosim"),
                    help="directory for results.csv, summary.txt and plots (default out/cosim)")
    ap.add_argument("--csv-every", type=_positive_int, default=1, metavar="N",
                    help="write every N-th communication point to the CSV (and the last one)")
    ap.add_argument("--settle", type=_non_negative_float, default=0.0,
                    help="seconds at the start left out of the RMS figures")
    ap.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar (on a terminal it redraws in place; in a log, a "
                         "line every 10 s)")
    ap.add_argument("--timings", action="store_true",
                    help="print the wall time of each phase on stderr")
    return ap


def _load(args, workdir):
    from shockfmu.scenarios.builtin import apply_parameters, default_system
    from shockfmu.scenarios.systems import find_system, prebuild_fmus

    if args.system is None:
        return default_system(vehicle=args.vehicle, parameters=dict(args.param))
    path = find_system(args.system)
    if path.suffix.lower() == ".ssp":
        from shockfmu.ssp.ssd import read_ssp

        system = read_ssp(path, Path(workdir) / "ssp")
    else:
        from shockfmu.ssp.ssd import read_ssd  # the SSP reader is only needed for files

        prebuild_fmus(path)
        system = read_ssd(path)
    apply_parameters(system, dict(args.param))
    return system


class _Interrupts:
    """SIGINT/SIGTERM: the first asks the run to stop after its step, a second ends at once."""

    def __init__(self):
        self.signum = None
        self.master = None
        self._old = {}

    def install(self):
        import threading

        if threading.current_thread() is not threading.main_thread():
            return self  # signal handlers can only be set in the main thread
        for sig in (signal.SIGINT, signal.SIGTERM):
            # A signal the command was started to ignore (a background job's SIGINT,
            # nohup) stays ignored, as for every other command.
            if signal.getsignal(sig) is not signal.SIG_IGN:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def restore(self):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    def _handle(self, signum, frame):
        if self.signum is not None:
            os.write(2, b"\nshockfmu cosim: interrupted again: ending now\n")
            os._exit(128 + signum)
        self.signum = signum
        os.write(2, b"\nshockfmu cosim: interrupted: stopping after the current step and "
                    b"writing what was done (interrupt again to end at once)\n")
        if self.master is not None:
            self.master.request_stop()

    @property
    def status(self):
        return 128 + self.signum


def main(argv=None, interrupted=None):
    """Run ``shockfmu cosim`` with the arguments ``argv``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``shockfmu cosim`` (default ``sys.argv[1:]``).
    interrupted : int, optional
        A signal (SIGINT, SIGTERM) that arrived before this was called: nothing
        is run.

    Returns
    -------
    int
        0 on success, 1 when the run fails (the error is printed on stderr),
        2 for invalid arguments, 130 / 143 when SIGINT / SIGTERM stopped it.
    """
    import tempfile

    interrupts = _Interrupts().install()
    interrupts.signum = interrupted
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # argparse reports and exits; give the status back
            return int(exc.code or 0)
        try:
            if interrupts.signum is not None:
                raise ShockFMUError("interrupted before the run started; nothing was written")
            with tempfile.TemporaryDirectory(prefix="shockfmu-cosim-") as workdir:
                status = _run(args, workdir, interrupts)
        except ShockFMUError as exc:
            print(f"shockfmu cosim: {exc}", file=sys.stderr)
            status = 1
        if interrupts.signum is not None:
            return interrupts.status
        return status
    finally:
        interrupts.restore()


def _atomic_write_text(path, text):
    with replaced_atomically(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _check_run(args, system, master):
    """Refuse, before the run, what cannot be run: a settle longer than the run, too many steps."""
    t0 = float(system.start_time or 0.0)
    t_end = args.stop_time if args.stop_time is not None else system.stop_time
    if t_end is None or not t_end > t0:
        return  # the master reports it
    duration = t_end - t0
    if args.settle >= duration:
        raise ShockFMUError(f"--settle {args.settle:g} s: not shorter than the run "
                            f"({duration:g} s); nothing would be left for the RMS figures")
    steps = duration / master.step
    if steps > MAX_STEPS:
        raise ShockFMUError(
            f"--step {master.step:g} s: {steps:.3g} communication steps for {duration:g} s; "
            f"more than {MAX_STEPS:.0e} are refused (use a larger --step or a shorter "
            "--stop-time)")


def _run(args, workdir, interrupts):
    """Load, run, report; ``workdir`` holds an unpacked ``.ssp`` during the run."""
    clock = [time.perf_counter(), time.process_time()]
    timings, cpu = {}, {}

    def phase(name):
        now = time.perf_counter(), time.process_time()
        timings[name] = timings.get(name, 0.0) + now[0] - clock[0]
        cpu[name] = cpu.get(name, 0.0) + now[1] - clock[1]
        clock[:] = now

    from shockfmu.cosim.fmi import FMUPool
    from shockfmu.cosim.master import Master
    from shockfmu.cosim.results import Recorder, plot_result
    from shockfmu.scenarios.vehicles import static_tire_load

    phase("imports")
    out = Path(args.out) if args.out is not None else None
    lock = OutputLock(out) if out is not None else None
    try:
        system = _load(args, workdir)
        # One run: nothing to keep for a next one, and the command ends without the
        # interpreter's exit handlers (cli.py), so the pool removes its files itself.
        master = Master(system, algorithm=args.algorithm, step=args.step,
                        extrapolation=args.extrapolation, tol=args.tol,
                        error_estimate=args.error_estimate, coupling=args.coupling,
                        feedthrough=not args.no_feedthrough, pool=FMUPool())
        _check_run(args, system, master)
        phase("load")
        if interrupts.signum is not None:
            raise ShockFMUError("interrupted before the run started; nothing was written")
        interrupts.master = master
        rec = Recorder(keep=False, csv=out / "results.csv" if out is not None else None,
                       csv_every=args.csv_every, settle=args.settle,
                       envelope=0 if args.no_plots or out is None else 1000)
        try:
            result = master.run(args.stop_time, progress=not args.no_progress, recorder=rec)
        except BaseException:
            rec.discard()
            raise
        finally:
            interrupts.master = None
        phase("run")
        text = result.summary(static_load=static_tire_load).format()
        phase("summary")
        lines = [text]
        if out is not None:
            # Files first: a reader of stdout that goes away cannot cost them.
            csv = rec.close()
            phase("csv")
            _atomic_write_text(out / "summary.txt", text + "\n")
            lines += [f"  results: {csv}", f"  summary: {out / 'summary.txt'}"]
            if not args.no_plots:
                lines += [f"  plot ({kind}): {path}"
                          for kind, path in plot_result(result, out).items()]
            phase("plots")
    finally:
        if lock is not None:
            lock.release()
    print("\n".join(lines))
    if args.timings:
        timings["master"] = result.wall_time
        timings["recording (in master)"] = rec.seconds
        print("timings [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in timings.items()),
              file=sys.stderr)
        print("cpu [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in cpu.items()),
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
