"""``shockfmu doctor``: what another FMI tool needs to load shockfmu's FMUs.

shockfmu's FMUs are pythonfmu FMUs. Built with a C compiler at hand, their
linux64 binary is shockfmu's C front (see :mod:`shockfmu.fmu.build`): it
loads the libpython recorded in the FMU and starts that interpreter itself,
so the FMU runs as it is in any FMI tool on the machine that built it. The
doctor reports, per FMU in the FMU folder, whether it is self-contained and
whether what its record names still exists.

pythonfmu's own binary (an FMU built without a C compiler) runs Python code
in the interpreter of the process that loads it and does not link libpython:
a Python host (fmpy, libcosimpy) provides that interpreter; any other tool
must be started with libpython preloaded and the interpreter's home and
site-packages set. The doctor prints those values for the *running*
interpreter, ready to paste, and checks that the pieces exist.

Examples
--------
Set the environment of the current shell::

    eval "$(shockfmu doctor --shell)"
"""

from __future__ import annotations

import argparse
import importlib
import shlex
import sys
import sysconfig
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from shockfmu.fmu.hosts import (
    HostError,
    _is_shared_library,
    find_c_compiler,
    find_libpython,
    host_environment,
)

__all__ = ["FMUStatus", "check", "export_block", "fmu_status", "main", "one_liner"]


@dataclass
class FMUStatus:
    """Whether one FMU runs in an FMI tool as it is.

    Attributes
    ----------
    name : str
        File name without ``.fmu``.
    kind : str
        ``"pythonfmu with the shockfmu front"``, ``"pythonfmu binary only"``
        or ``"native"`` (no Python inside, e.g. the C quarter car).
    self_contained : bool
        True when the FMU needs no environment from the host: native, or the
        front with every piece its record names present.
    problems : list of str
        What is missing, one line each.
    """

    name: str
    kind: str
    self_contained: bool
    problems: list = field(default_factory=list)


def _read_record(zf):
    from shockfmu.fmu.build import RECORD_ARCNAME

    try:
        text = zf.read(RECORD_ARCNAME).decode("utf-8")
    except KeyError:
        return None
    return dict(line.split("=", 1) for line in text.splitlines()
                if "=" in line and not line.startswith("#"))


def fmu_status(fmu_dir=None):
    """Report every ``*.fmu`` of `fmu_dir` (default the FMU folder of ``shockfmu build``).

    Parameters
    ----------
    fmu_dir : path-like, optional
        Folder of the FMUs.

    Returns
    -------
    list of FMUStatus
        One per FMU, sorted by name.
    """
    from shockfmu.fmu.build import INNER_LIBRARY, default_fmu_dir

    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    rows = []
    for path in sorted(fmu_dir.glob("*.fmu")):
        try:
            with zipfile.ZipFile(path) as zf:
                names = set(zf.namelist())
                record = _read_record(zf)
        except (OSError, zipfile.BadZipFile) as exc:
            rows.append(FMUStatus(path.stem, "unreadable", False, [f"{path}: {exc}"]))
            continue
        pythonfmu = "resources/slavemodule.txt" in names
        if not pythonfmu:
            rows.append(FMUStatus(path.stem, "native", True))
        elif f"binaries/linux64/{INNER_LIBRARY}" not in names or record is None:
            rows.append(FMUStatus(path.stem, "pythonfmu binary only", False, [
                "built without the C front (no C compiler at build time): a non-Python "
                "host needs the environment below; rebuild with a C compiler: "
                "shockfmu build --force"]))
        else:
            problems = []
            lib = record.get("libpython", "")
            if not lib:
                problems.append("built by a Python without a shared libpython")
            elif not Path(lib).is_file():
                problems.append(f"libpython {lib} does not exist")
            stdlib = Path(record.get("stdlib", ""))
            if not (stdlib / "os.py").is_file():
                problems.append(f"standard library {stdlib} does not exist")
            rows.append(FMUStatus(path.stem, "pythonfmu with the shockfmu front",
                                  not problems, problems))
    return rows


def export_block(env):
    """Format `env` as ``export NAME=value`` lines for a POSIX shell.

    Parameters
    ----------
    env : mapping of str to str
        Variables to export, e.g. :func:`shockfmu.fmu.hosts.host_environment`.

    Returns
    -------
    str
        One ``export`` line per variable, values shell-quoted.

    Examples
    --------
    >>> print(export_block({"PYTHONHOME": "/opt/python 3"}))
    export PYTHONHOME='/opt/python 3'
    """
    return "\n".join(f"export {k}={shlex.quote(v)}" for k, v in env.items())


def one_liner(env, tool="<tool>"):
    """Format `env` as an ``env NAME=value ... <tool>`` command line.

    Parameters
    ----------
    env : mapping of str to str
        Variables to set for the one command.
    tool : str, optional
        The command to run; left as a placeholder by default.

    Returns
    -------
    str

    Examples
    --------
    >>> one_liner({"A": "1"}, tool="fmu_host")
    'env A=1 fmu_host'
    """
    return " ".join(["env", *(f"{k}={shlex.quote(v)}" for k, v in env.items()), tool])


def _module_version(name):
    module = importlib.import_module(name)
    version = getattr(module, "__version__", None)
    if version is None:
        from importlib.metadata import PackageNotFoundError, version as dist_version

        try:
            version = dist_version(name)
        except PackageNotFoundError:
            version = "unknown version"
    return module, version


def check():
    """Check that a foreign FMI host can run pythonfmu FMUs from this interpreter.

    Returns
    -------
    oks : list of str
        What was found, one line each.
    problems : list of str
        What is missing, one line each, saying what and where.
    """
    oks, problems = [], []

    try:
        lib = find_libpython()
    except HostError as e:
        problems.append(str(e))
    else:
        if _is_shared_library(lib):
            oks.append(f"libpython is a shared library: {lib}")
        else:
            problems.append(f"libpython {lib}: not an ELF shared library")

    stdlib = Path(sysconfig.get_path("stdlib"))  # below sys.base_prefix, also in a venv
    if (stdlib / "os.py").is_file():
        oks.append(f"standard library under PYTHONHOME: {stdlib}")
    else:
        problems.append(f"standard library not found at {stdlib} (PYTHONHOME = {sys.base_prefix})")

    try:
        module, version = _module_version("pythonfmu")
    except ImportError as e:
        problems.append(f"pythonfmu not importable by {sys.executable}: {e}")
    else:
        binaries = Path(module.__file__).parent / "resources" / "binaries"
        oks.append(f"pythonfmu {version} importable: {Path(module.__file__).parent}")
        if sys.platform.startswith("linux") and not (
            binaries / "linux64" / "libpythonfmu-export.so"
        ).is_file():
            problems.append(f"pythonfmu has no linux64 binary under {binaries}")

    compiler = find_c_compiler()
    if compiler is None:
        problems.append("no C compiler (set CC or install cc/gcc/clang): the C test host, the C "
                        "quarter car and the FMU front cannot be built, and the master takes "
                        "its fixed steps in Python (the same results, slower)")
    else:
        oks.append(f"C compiler for the test host, the C quarter car, the FMU front and the "
                   f"master's step kernel: {shlex.join(compiler)}")

    try:
        _, version = _module_version("libcosimpy")
        from libcosimpy._internal import libcosimc

        libcosimc()  # loads the bundled C++ engine, not only the wrapper
    except (ImportError, OSError) as e:
        problems.append(f"libcosimpy not usable by {sys.executable}: {e}")
    else:
        oks.append(f"libcosimpy {version} importable, libcosimc loads")

    return oks, problems


def main(argv=None):
    """Run ``shockfmu doctor``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``doctor``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 if every needed piece exists, 1 otherwise.
    """
    parser = argparse.ArgumentParser(
        prog="shockfmu doctor",
        description="Print what another FMI tool needs to load shockfmu's pythonfmu FMUs "
        "with this Python, and check that it exists.",
    )
    parser.add_argument(
        "--shell",
        action="store_true",
        help="print only the export block, for eval \"$(shockfmu doctor --shell)\"",
    )
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)

    oks, problems = check()
    try:
        env = host_environment()
    except HostError:
        env = None  # already reported by check()

    if args.shell:
        if env is not None:
            print(export_block(env))
        for p in problems:
            print(f"problem: {p}", file=sys.stderr)
        return 1 if problems else 0

    print(f"Python      {sys.executable} ({sys.version.split()[0]})")
    if env is not None:
        print(f"libpython   {env['LD_PRELOAD']}  (preload it: LD_PRELOAD)")
        print(f"PYTHONHOME  {env['PYTHONHOME']}")
        print(f"PYTHONPATH  {env['PYTHONPATH']}")
        print()
        print("# Needed only by FMUs that are NOT self-contained (see the list below),")
        print("# before starting an FMI tool that is not Python, in the same shell")
        print("# (LD_PRELOAD then applies to every program that shell starts):")
        print(export_block(env))
        print()
        print("# or for one command:")
        print(one_liner(env))
    rows = fmu_status()
    if rows:
        print()
        print("FMUs (a self-contained FMU needs none of the above in any FMI tool):")
        for row in rows:
            state = "self-contained" if row.self_contained else "NOT self-contained"
            print(f"  {row.name:<16} {state:<19} {row.kind}")
            for p in row.problems:
                print(f"  {'':<16} problem: {p}")
                problems.append(f"{row.name}.fmu: {p}")
    print()
    for line in oks:
        print(f"ok: {line}")
    for line in problems:
        print(f"problem: {line}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
