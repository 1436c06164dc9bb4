"""``shockfmu sweep``: many co-simulations of one system, on dask.

::

    shockfmu sweep SWEEP.toml [--workers N] [--scheduler ADDRESS] [--out DIR]
                   [--retry-failed] [--no-plots] [--no-progress]
    shockfmu sweep --plot DIR

The first form runs the runs of the sweep file that ``DIR/runs.parquet``
does not hold yet (all of them the first time) on a local cluster of ``N``
worker processes (default: the CPUs available), or on the dask cluster whose
scheduler is at ``ADDRESS``; then it draws the plots.  The second form only
draws them: ``DIR/pareto.png``, ``DIR/parameters.png`` and ``DIR/best.md``.

Ctrl-C (SIGINT) or SIGTERM (a batch scheduler's time limit, ``kill``) stops the
sweep the same way: the runs in flight are cancelled, every finished run is
merged into ``DIR/runs.parquet``, the local cluster is closed, and the exit
status is 130 or 143; the same command then runs the rest.  A second SIGTERM
while that happens is ignored, so the finished runs are merged.  One sweep at a
time writes to a folder: a second one on the same ``--out`` stops with a
message that names the first one's process (:mod:`shockfmu.outputs`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shockfmu.errors import ShockFMUError
from shockfmu.outputs import OutputLock, sigterm_as_interrupt

__all__ = ["build_parser", "main"]


def build_parser(prog="shockfmu sweep"):
    """The argument parser of ``shockfmu sweep``.

    Parameters
    ----------
    prog : str
        Program name shown in the usage line.

    Returns
    -------
    argparse.ArgumentParser
        The parser of the sweep command's arguments.
    """
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    ap.add_argument("sweep", nargs="?", type=Path, help="sweep file (TOML)")
    ap.add_argument("--workers", type=int, help="worker processes of the local cluster "
                                                "(default: the CPUs available)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on an existing dask cluster, e.g. tcp://10.0.0.5:8786")
    ap.add_argument("--out", type=Path, help="results folder (default out/sweep/NAME)")
    ap.add_argument("--plot", type=Path, metavar="DIR", help="only draw the plots of DIR")
    ap.add_argument("--retry-failed", action="store_true",
                    help="run the runs recorded as failed again")
    ap.add_argument("--no-plots", action="store_true", help="do not draw the plots")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def _plot(out_dir):
    from shockfmu.sweep.plot import plot_sweep

    paths = plot_sweep(out_dir)
    print(paths.pop("table"))
    for kind, path in paths.items():
        print(f"  {kind}: {path}")


def main(argv=None):
    """Run ``shockfmu sweep`` with the arguments ``argv``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``shockfmu sweep`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every run succeeded, 1 when some failed or the sweep could not
        run, 2 for invalid arguments, 130 when interrupted (Ctrl-C), 143 when
        ended by SIGTERM.
    """
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    # SIGTERM takes the sweep's Ctrl-C path (run_sweep cancels, merges and closes).
    with sigterm_as_interrupt() as interruption:
        try:
            return _main(ap, args, interruption)
        except KeyboardInterrupt:  # before or after the runs (run_sweep handles it in them)
            print("interrupted", file=sys.stderr)
            return interruption.status


def _main(ap, args, interruption):
    try:
        if args.plot is not None:
            if args.sweep is not None:
                ap.print_usage(sys.stderr)
                print("shockfmu sweep: give a sweep file or --plot DIR, not both",
                      file=sys.stderr)
                return 2
            _plot(args.plot)
            return 0
        if args.sweep is None:
            ap.print_usage(sys.stderr)
            print("shockfmu sweep: a sweep file (or --plot DIR) is required", file=sys.stderr)
            return 2
        if args.workers is not None and args.workers < 1:
            print(f"shockfmu sweep: --workers {args.workers}: must be >= 1", file=sys.stderr)
            return 2
        if args.workers is not None and args.scheduler is not None:
            print("shockfmu sweep: --workers sizes the local cluster; an existing cluster "
                  "(--scheduler) has its own workers", file=sys.stderr)
            return 2
        from shockfmu.sweep.run import check_scheduler, run_sweep
        from shockfmu.sweep.spec import load_sweep

        if args.scheduler is not None:
            check_scheduler(args.scheduler)
        spec = load_sweep(args.sweep)
        out = args.out if args.out is not None else Path("out/sweep") / spec.name
        print(f"sweep {spec.name}: {len(spec.runs())} runs of {spec.system.name} "
              f"({spec.stop_time:g} s at {spec.step:g} s), results in {out}", flush=True)
        with OutputLock(out, holder="shockfmu sweep"):
            outcome = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                                progress=not args.no_progress, retry_failed=args.retry_failed)
            print(outcome.format())
            if outcome.interrupted:
                print("interrupted: every finished run is kept; run the same command again "
                      "to run the rest", file=sys.stderr)
                return interruption.status
            if not args.no_plots and outcome.results is not None:
                try:
                    _plot(out)
                except ShockFMUError as exc:
                    print(f"shockfmu sweep: no plots: {exc}", file=sys.stderr)
        return 1 if outcome.failed else 0
    except ShockFMUError as exc:
        print(f"shockfmu sweep: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
