"""``shockfmu cosim``: run a system (an SSD/SSP file, or the built-in quarter car).

::

    shockfmu cosim [SYSTEM.ssd|.ssp] [--stop-time T] [--step H]
                   [--algorithm gauss-seidel|jacobi|adaptive] [--extrapolation 0|1|2]
                   [--coupling explicit|implicit] [--no-feedthrough] [--tol TOL]
                   [--param unit.var=value ...] [--out DIR]

Without a system file it runs the built-in default
(:func:`shockfmu.cosim.defaults.default_system`: quarter car + MMR absorber
on an ISO 8608 class C road at 30 mph, 60 s) and prints the summary.  With
``--out`` it also writes ``results.csv`` (units in the header),
``summary.txt`` and ``cosim_signals.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shockfmu.errors import ShockFMUError

__all__ = ["build_parser", "main"]


def _param(item):
    name, sep, value = item.partition("=")
    if not sep or "." not in name:
        raise argparse.ArgumentTypeError(f"{item!r}: expected unit.var=value")
    value = value.strip()
    try:
        return name.strip(), float(value)
    except ValueError:
        return name.strip(), value  # a String parameter (e.g. a profile file)


def build_parser(prog="shockfmu cosim"):
    """The argument parser of ``shockfmu cosim``."""
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    ap.add_argument("system", nargs="?", help="SSD or SSP file (default: built-in quarter car)")
    ap.add_argument("--stop-time", type=float, help="end time [s] (default: the system's, "
                                                    "60 s for the built-in one)")
    ap.add_argument("--step", type=float, help="communication step [s] (initial step for "
                                               "adaptive; default: the system's, else 1 ms; "
                                               "2 ms for the built-in one)")
    ap.add_argument("--algorithm", default="gauss-seidel",
                    choices=["gauss-seidel", "jacobi", "adaptive"])
    ap.add_argument("--extrapolation", type=int, default=0, choices=[0, 1, 2],
                    help="order of the input extrapolation")
    ap.add_argument("--coupling", default="explicit", choices=["explicit", "implicit"],
                    help="implicit: every unit steps with its inputs' end-of-step values "
                         "(Newton with rollback), for absorbers with reflected inertia")
    ap.add_argument("--no-feedthrough", action="store_true",
                    help="read each output only right after its unit's step (libcosim's "
                         "fixed-step algorithm; with --algorithm jacobi the results match it)")
    ap.add_argument("--tol", type=float, default=1e-3, help="relative tolerance (adaptive)")
    ap.add_argument("--error-estimate", default="doubling", choices=["doubling", "energy", "both"],
                    help="what the adaptive step control measures")
    ap.add_argument("--vehicle", default="auto", choices=["auto", "c", "python"],
                    help="quarter car FMU of the built-in system: written in C, pythonfmu, or "
                         "C when a compiler is at hand (auto)")
    ap.add_argument("--param", action="append", type=_param, default=[], metavar="UNIT.VAR=VALUE",
                    help="start value of a parameter or input (repeatable)")
    ap.add_argument("--out", type=Path, default=Path("out/cosim"),
                    help="directory for results.csv, summary.txt and plots (default out/cosim)")
    ap.add_argument("--csv-every", type=int, default=1,
                    help="write every n-th communication point to the CSV")
    ap.add_argument("--settle", type=float, default=0.0,
                    help="seconds at the start left out of the RMS figures")
    ap.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def _ensure_fmus(system):
    """Build the registry FMUs a system file names in the default FMU folder (if stale)."""
    from shockfmu.fmu import registry
    from shockfmu.fmu.build import default_fmu_dir, ensure_built

    fmu_dir = Path(default_fmu_dir()).resolve()
    names = []
    for comp in system.components:
        p = Path(comp.source)
        if p.suffix == ".fmu" and p.parent.resolve() == fmu_dir and p.stem in registry.UNITS:
            names.append(p.stem)
    if names:
        ensure_built(sorted(set(names)))


def _load(args, workdir):
    from shockfmu.cosim.defaults import apply_parameters, default_system

    if args.system is None:
        system = default_system(vehicle=args.vehicle)
    else:
        path = Path(args.system)
        if path.suffix.lower() == ".ssp":
            from shockfmu.ssp.ssd import read_ssp

            system = read_ssp(path, Path(workdir) / "ssp")
        else:
            from shockfmu.ssp.ssd import read_ssd  # the SSP reader is only needed for files

            system = read_ssd(path)
            _ensure_fmus(system)
    apply_parameters(system, dict(args.param))
    return system


def main(argv=None):
    """Run ``shockfmu cosim`` with the arguments ``argv``; returns the exit status.

    Returns
    -------
    int
        0 on success, 1 when the run fails (the error is printed on stderr),
        2 for invalid arguments.
    """
    import tempfile

    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse reports and exits; give the status back
        return int(exc.code or 0)
    try:
        with tempfile.TemporaryDirectory(prefix="shockfmu-cosim-") as workdir:
            return _run(args, workdir)
    except ShockFMUError as exc:
        print(f"shockfmu cosim: {exc}", file=sys.stderr)
        return 1


def _run(args, workdir):
    """Load, run, report; ``workdir`` holds an unpacked ``.ssp`` during the run."""
    from shockfmu.cosim.master import Master
    from shockfmu.cosim.results import plot_result, write_csv

    system = _load(args, workdir)
    master = Master(system, algorithm=args.algorithm, step=args.step,
                    extrapolation=args.extrapolation, tol=args.tol,
                    error_estimate=args.error_estimate, coupling=args.coupling,
                    feedthrough=not args.no_feedthrough)
    result = master.run(args.stop_time, progress=not args.no_progress)
    text = result.summary(settle=args.settle).format()
    lines = [text]
    if args.out is not None:
        # Files first: a reader of stdout that goes away cannot cost them.
        out = Path(args.out)
        csv = write_csv(result, out / "results.csv", every=args.csv_every)
        (out / "summary.txt").write_text(text + "\n", encoding="utf-8")
        lines += [f"  results: {csv}", f"  summary: {out / 'summary.txt'}"]
        if not args.no_plots:
            lines += [f"  plot ({kind}): {path}"
                      for kind, path in plot_result(result, out).items()]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
