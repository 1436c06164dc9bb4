"""The ``shockfmu`` command: build, bench, cosim, sweep, pack, reproduce, identify, doctor."""

import argparse
import contextlib
import os
import sys
from pathlib import Path

from shockfmu.errors import ShockFMUError


def _parse_params(items):
    """``["k_h=12", "B=0"]`` -> ``{"k_h": 12.0, "B": 0.0}`` with a clear error."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ShockFMUError(f"--param {item!r}: expected name=value")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ShockFMUError(f"--param {item!r}: value {value!r} is not a number") from None
    return out


def _cmd_build(args):
    from quarter_car.c_build import MODEL_IDENTIFIER, ensure_c_quarter_car
    from shockfmu.errors import BuildError
    from shockfmu.fmu.build import build_all, default_fmu_dir

    def report(name, path, built):
        print(f"{'built' if built else 'up to date'}: {name} -> {path}")

    names = [n for n in args.names if n != MODEL_IDENTIFIER]
    if names or not args.names:
        build_all(force=args.force, names=names or None, report=report)
    if not args.names or MODEL_IDENTIFIER in args.names:
        # The quarter car written in C (not a pythonfmu unit): the built-in scenario's
        # vehicle when a C compiler is at hand.
        try:
            path, built = ensure_c_quarter_car(default_fmu_dir(), force=args.force)
        except BuildError as exc:
            if MODEL_IDENTIFIER in args.names:
                raise
            print(f"skipped: {MODEL_IDENTIFIER} ({exc}); the built-in scenario uses the "
                  "pythonfmu quarter car")
        else:
            report(MODEL_IDENTIFIER, path, built)
    if not args.names:
        _pack_shipped_systems(default_fmu_dir(), args.force)
    return 0


def _pack_shipped_systems(fmu_dir, force):
    """Pack the shipped ``*.ssd`` into ``<fmu_dir>/systems/*.ssp`` (stale ones only).

    The files are the checkout's ``ssp/``, or for an installed package the
    copies of its package data (:func:`shockfmu.scenarios.systems.shipped_dir`).
    """
    from shockfmu.scenarios.systems import shipped_dir
    from shockfmu.ssp.pack import pack_system
    from shockfmu.ssp.ssd import read_ssd

    ssp_dir = shipped_dir()
    dest = Path(fmu_dir) / "systems"
    for ssd in sorted(ssp_dir.glob("*.ssd")):
        out = dest / f"{ssd.stem}.ssp"
        system = read_ssd(ssd)
        inputs = [ssd, *(Path(c.source) for c in system.components),
                  *(Path(s) for c in system.components for s in c.parameter_sources)]
        stale = force or not out.is_file() or any(
            p.stat().st_mtime >= out.stat().st_mtime for p in inputs)
        if stale:
            pack_system(ssd, out)
        print(f"{'packed' if stale else 'up to date'}: {ssd.name} -> {out}")


def _cmd_pack(args):
    from shockfmu.scenarios.systems import prebuild_fmus
    from shockfmu.ssp.pack import pack_system

    system = args.system
    if Path(system).suffix.lower() != ".ssd":
        raise ShockFMUError(f"shockfmu pack {system}: expected a system description (.ssd)")
    prebuild_fmus(system)  # the project's FMUs it names in fmus/: built if stale
    out = pack_system(system, args.output)
    print(f"packed: {system} -> {out}")
    return 0


def _cmd_bench(args):
    from shockfmu.bench import plot_bench, run_bench

    params = _parse_params(args.param)
    res = run_bench(args.variant, args.frequency, args.amplitude, args.R_load, args.cycles,
                    args.step, params, driver="core" if args.core else "fmu")
    print(res.report())
    paths = plot_bench(res, args.out)
    for kind, path in paths.items():
        print(f"  plot ({kind.replace('_', ' ')}): {path}")
    return 0


def _cmd_reproduce(args):
    from shockfmu.outputs import sigterm_as_interrupt
    from shockfmu.reproduce import write_validation

    with sigterm_as_interrupt() as interruption:
        try:
            path = write_validation(args.out, duration=args.duration)
        except KeyboardInterrupt:
            print(f"interrupted: {args.out} and its figures are as they were", file=sys.stderr)
            return interruption.status
    print(Path(path).read_text())
    print(f"written: {path}")
    return 0


def _cmd_doctor(args):
    from shockfmu.fmu import doctor

    return doctor.main(args.rest)


def _cmd_cosim(args):
    import signal
    import threading

    # Ctrl-C while the co-simulation stack is imported (about 0.3 s): remembered and
    # handed on, instead of a KeyboardInterrupt traceback from inside an import.
    early, old = [], {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:  # ignored stays ignored
                old[sig] = signal.signal(sig, lambda signum, frame: early.append(signum))
    try:
        from shockfmu.scenarios import cosim_cli
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    status = cosim_cli.main(args.rest, interrupted=early[0] if early else None)
    if args.as_program:
        # Everything is written and closed: end without the interpreter's teardown of the
        # FMUs' modules and numpy/matplotlib (0.1-0.2 s of a 1.5 s command).
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(status)
    return status


def _cmd_sweep(args):
    from shockfmu.sweep import cli as sweep_cli

    return sweep_cli.main(args.rest)


def _cmd_identify(args):
    from shockfmu.identify import cli as identify_cli

    return identify_cli.main(args.rest)


def build_parser():
    """The argument parser of ``shockfmu``.

    Returns
    -------
    argparse.ArgumentParser
        The parser with one sub-command per command of the README.
    """
    ap = argparse.ArgumentParser(prog="shockfmu", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build the stale FMUs into fmus/ and pack the shipped "
                                     "systems into fmus/systems/*.ssp")
    b.add_argument("--force", action="store_true", help="rebuild even when up to date")
    b.add_argument("names", nargs="*", help="FMU names (default: all)")
    b.set_defaults(func=_cmd_build)

    be = sub.add_parser("bench", help="sine test on a simulated displacement-controlled machine "
                                      "(default: thesis ch. 2 test, Table 2.1, 0.25 Hz, "
                                      "+-50 mm, 1 ohm)")
    be.add_argument("--variant", default="rack_pinion",
                    choices=["rack_pinion", "mmr", "ball_screw_mmr", "viscous"])
    be.add_argument("--frequency", type=float, default=0.25, help="Hz")
    be.add_argument("--amplitude", type=float, default=0.05, help="m")
    be.add_argument("--R-load", dest="R_load", type=float, default=1.0, help="ohm")
    be.add_argument("--cycles", type=int, default=3)
    be.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    be.add_argument("--param", action="append", metavar="NAME=VALUE",
                    help="override an FMU parameter (repeatable)")
    be.add_argument("--out", default="out/bench", help="directory of the plots")
    be.add_argument("--core", action="store_true",
                    help="call the physics core directly instead of the FMU")
    be.set_defaults(func=_cmd_bench)

    pk = sub.add_parser("pack", help="pack a system description, its FMUs and parameter sets "
                                     "into a standard .ssp archive")
    pk.add_argument("system", metavar="SYSTEM.ssd")
    pk.add_argument("-o", "--output", metavar="SYSTEM.ssp",
                    help="the archive (default: SYSTEM.ssp beside SYSTEM.ssd)")
    pk.set_defaults(func=_cmd_pack)

    r = sub.add_parser("reproduce", help="the thesis's numbers side by side with shockfmu's "
                                         "(writes docs/validation.md and .json)")
    r.add_argument("--out", default="docs/validation.md")
    r.add_argument("--duration", type=float, default=30.0,
                   help="seconds of road per speed for Table 1.1")
    r.set_defaults(func=_cmd_reproduce)

    # These hand their own arguments to the subcommand's parser (see main()).
    d = sub.add_parser("doctor", help="what another FMI tool needs to load these FMUs",
                       add_help=False)
    d.set_defaults(func=_cmd_doctor, passthrough=True)

    c = sub.add_parser("cosim", help="run a system (SSD/SSP file or shipped system name); "
                                     "default: quarter car, MMR absorber, ISO class C road at "
                                     "30 mph, 60 s",
                       add_help=False)
    c.set_defaults(func=_cmd_cosim, passthrough=True)

    sw = sub.add_parser("sweep", help="design sweep: many co-simulations of one system on a "
                                      "dask cluster; --plot DIR draws the trade-offs",
                        add_help=False)
    sw.set_defaults(func=_cmd_sweep, passthrough=True)

    i = sub.add_parser("identify", help="from measured data to a better model", add_help=False)
    i.set_defaults(func=_cmd_identify, passthrough=True)
    return ap


def main(argv=None):
    """Entry point of the ``shockfmu`` console script.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``shockfmu``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 success, 2 a shockfmu error (printed to stderr), else the
        sub-command's own status.
    """
    as_program = argv is None
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    args.as_program = as_program
    if getattr(args, "passthrough", False):
        args.rest = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        return args.func(args)
    except ShockFMUError as exc:
        print(f"shockfmu {args.command}: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of stdout went away (``shockfmu cosim | head``): what was written to
        # files is complete; stop quietly instead of a traceback at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
