"""Command line of ``shockfmu identify``.

``shockfmu identify DATA.csv [MORE.csv ...] [--variant V] [--out DIR]
[--set NAME=VALUE ...]`` fits the baseline, ranks the effects, writes
``report.json``, ``report.html`` and ``<variant>.ssv`` into ``DIR`` and prints
a short verdict. Exit status 0 on success, 2 on unusable data or options.

One identification at a time writes to a folder: a second one on the same
``--out`` stops at once with a message that names the first one's process, so
a ``report.json`` and a ``.ssv`` in one folder always come from the same fit.
Every file is written under a temporary name and renamed when complete.
Ctrl-C or SIGTERM ends the identification with a message instead of a
traceback (exit status 130 or 143); the report is written only at the end, so
an earlier report in the folder stays as it was.
"""

import argparse
import math
import os
import sys
import tempfile
import time

from shockfmu.errors import ShockFMUError
from shockfmu.identify.data import VARIANTS
from shockfmu.outputs import OutputLock, sigterm_as_interrupt


def build_parser(prog="shockfmu identify"):
    """The argument parser (also used by the top-level ``shockfmu`` command).

    Parameters
    ----------
    prog : str
        Program name shown in the usage line.

    Returns
    -------
    argparse.ArgumentParser
        The parser.
    """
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
    p.add_argument("--no-progress", action="store_true",
                   help="no status line (it is drawn only on a terminal)")
    p.add_argument("--check-fmu", action="store_true",
                   help="load the variant's FMU in fmpy, apply the written .ssv, drive it "
                   "with the data and print how well it reproduces data and prediction")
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


class _Status:
    """One status line on a terminal: the stage, candidates ranked of all, seconds so far."""

    def __init__(self, stream, enabled):
        self.stream = stream
        self.enabled = enabled and stream.isatty()
        self.start = time.perf_counter()
        self.drawn = False

    def __call__(self, stage, done, total):
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        self.stream.write(f"\r\x1b[Kidentify: {stage} ({done}/{total} effects ranked), "
                          f"{elapsed:.0f} s")
        self.stream.flush()
        self.drawn = True

    def note(self, text):
        """Print a line of its own (a warning) where the status line stands."""
        self.close()
        print(text, file=self.stream, flush=True)

    def close(self):
        """Clear the line, so that what follows starts on a clean one."""
        if self.drawn:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self.drawn = False


def main(argv=None):
    """Run ``shockfmu identify``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default the command line).

    Returns
    -------
    int
        Exit status (0 success, 2 refused input or a folder in use, 130 Ctrl-C, 143
        SIGTERM).
    """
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
    status = _Status(sys.stderr, not args.no_progress)
    with sigterm_as_interrupt() as interruption:
        try:
            with OutputLock(args.out, holder="shockfmu identify"):
                rep = identify(args.data, variant=args.variant, out=args.out,
                               penalty=args.penalty, progress=status,
                               warn=lambda w: status.note(f"warning: {w}"), **overrides)
        except ShockFMUError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("interrupted: the identification did not finish; no new report was "
                  f"written to {args.out}", file=sys.stderr)
            return interruption.status
        finally:
            status.close()
    print(rep.summary())
    ssv = os.path.join(args.out, f"{rep.variant}.ssv")
    print(f"report: {args.out}/report.html, parameter set: {ssv}")
    if args.check_fmu:
        try:
            chk = check_fmu(rep, ssv)
        except ShockFMUError as exc:
            print(f"error: --check-fmu: {exc}", file=sys.stderr)
            return 2
        print(f"FMU check ({rep.variant}.fmu in fmpy + {rep.variant}.ssv, driven by the data): "
              f"force NRMSE {chk['force_nrmse']:.4f} against the data, "
              f"{chk['max_deviation']:.1e} of the force range from identify's prediction")
    return 0


def check_fmu(rep, ssv_path):
    """Run the variant's FMU in fmpy with the ``.ssv`` over each record.

    The FMU's inputs at the start time are sample 0, at step ``k`` sample
    ``k + 1`` of the displacement and of the velocity identify derived from it
    (the convention of :mod:`shockfmu.physics.trajectory`); outputs are read
    after each step.

    Parameters
    ----------
    rep : Report
        The identification.
    ssv_path : str
        The ``.ssv`` it wrote.

    Returns
    -------
    dict
        ``force_nrmse`` of the FMU against the measured force (pooled, without
        the first step from rest) and ``max_deviation`` from identify's extended
        prediction, as a fraction of the force range.
    """
    import numpy as np

    from shockfmu.errors import DataError
    from shockfmu.fmu import hosts
    from shockfmu.fmu.build import ensure_built
    from shockfmu.identify.calibrate import SETTLE
    from shockfmu.identify.ssv import read_ssv

    fmu = ensure_built([rep.variant])[rep.variant]
    vals = {k.split(".", 1)[1]: v for k, (v, _) in read_ssv(ssv_path).items()}
    inputs = {k: vals.pop(k) for k in ("R_load", "R_jounce", "R_rebound") if k in vals}
    num = den = 0.0
    dev = 0.0
    for rec, pred in zip(rep.records, rep.calib["extended"]["preds"]):
        if rec.force is None:
            raise DataError("needs a measured force")
        series = {"x": rec.x[1:].tolist(), "v": rec.v[1:].tolist()}
        for k, val in inputs.items():
            series[k] = [val] * (len(rec) - 1)
        initial = dict(inputs, x=float(rec.x[0]), v=float(rec.v[0]))  # sample 0 at t_0
        # Stepped at the record's own time stamps (even or not), as identify drove the core.
        F = np.asarray(hosts.run_fmpy(fmu, series, ["F"], parameters=vals, initial=initial,
                                      times=rec.t.tolist())["F"])
        dev = max(dev, float(np.max(np.abs(F - pred["F"][1:]))) / float(np.ptp(rec.force)))
        F = F[SETTLE - 1:]  # from rest: the first step takes the jump to the measured speed
        y = rec.force[SETTLE:]
        num += float((F - y) @ (F - y))
        den += float(y @ y)
    return {"force_nrmse": math.sqrt(num / den), "max_deviation": dev}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
