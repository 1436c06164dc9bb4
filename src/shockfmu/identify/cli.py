"""Command line of ``shockfmu identify``.

``shockfmu identify DATA.csv [MORE.csv ...] [--variant V] [--out DIR]
[--set NAME=VALUE ...]`` fits the baseline, ranks the effects, writes
``report.json``, ``report.html`` and ``<variant>.ssv`` into ``DIR`` and prints
a short verdict. Exit status 0 on success, 2 on unusable data or options.
"""

import argparse
import math
import os
import sys
import tempfile

from shockfmu.errors import ShockFMUError
from shockfmu.identify.data import VARIANTS


def build_parser(prog="shockfmu identify"):
    """The argument parser (also used by the top-level ``shockfmu`` command)."""
    p = argparse.ArgumentParser(prog=prog, description="From measured absorber data to a "
                                "better model: baseline fit, ranked effects, extended model.")
    p.add_argument("data", nargs="+", help="CSV file(s) of one device (JSON sidecar beside)")
    p.add_argument("--variant", choices=VARIANTS, help="absorber variant (overrides sidecar)")
    p.add_argument("--out", default="identify-out", help="output folder (default %(default)s)")
    p.add_argument("--R-external", type=float, dest="R_external", help="external load [ohm]")
    p.add_argument("--R-internal", type=float, dest="R_internal", help="coil resistance [ohm]")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="known parameter (SI), overrides the sidecar; repeatable")
    p.add_argument("--penalty", type=float, default=None,
                   help="score penalty per added parameter (default 0.02)")
    return p


def _check_out(out):
    """``None`` when ``out`` is (or can be made) a writable folder, else the problem."""
    if os.path.exists(out) and not os.path.isdir(out):
        return "is a file, not a folder"
    try:
        os.makedirs(out, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        return f"cannot write there ({exc.strerror})"
    return None


def main(argv=None):
    """Run ``shockfmu identify``; returns the exit status."""
    from shockfmu.identify import identify

    args = build_parser().parse_args(argv)
    overrides = {}
    for item in args.set:
        name, sep, val = item.partition("=")
        try:
            if not sep:
                raise ValueError
            overrides[name.strip()] = float(val)
        except ValueError:
            print(f"error: --set {item!r}: expected NAME=NUMBER", file=sys.stderr)
            return 2
    for k in ("R_external", "R_internal"):
        if getattr(args, k) is not None:
            overrides[k] = getattr(args, k)
    if args.penalty is not None and not (math.isfinite(args.penalty) and args.penalty >= 0):
        print(f"error: --penalty {args.penalty!r}: must be a finite number >= 0",
              file=sys.stderr)
        return 2
    problem = _check_out(args.out)
    if problem:
        print(f"error: --out {args.out!r}: {problem}", file=sys.stderr)
        return 2
    try:
        rep = identify(args.data, variant=args.variant, out=args.out, penalty=args.penalty,
                       **overrides)
    except ShockFMUError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for w in rep.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(rep.summary())
    print(f"report: {args.out}/report.html, parameter set: {args.out}/{rep.variant}.ssv")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
