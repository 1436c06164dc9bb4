"""Run one FMU in three FMI 2.0 importers with the same inputs.

A pythonfmu FMU is only portable if it gives the same outputs in every
importer.  This module steps an FMU through the same input sequence in

* fmpy (:func:`run_fmpy`), the Python importer the shockfmu master uses,
* libcosim (:func:`run_libcosim`), DNV's C++ co-simulation engine, through
  ``libcosimpy``,
* a small C importer, ``fmu/c_host/fmu_host.c`` (:func:`run_c_host`), which
  runs in its own process and so proves that the FMU loads in a host that is
  not Python.

All three share one signature and one communication grid (FMPy's
``t_k = start + k*step``): input value ``k`` is set at ``t_k``, the FMU steps
from ``t_k`` to ``t_k + step`` with that value held constant (zero-order
hold), and outputs are read after the step.  Parameters are set after
``fmi2SetupExperiment`` and before ``fmi2EnterInitializationMode``.

Notes
-----
pythonfmu's shared library does not link libpython: it uses the interpreter
of the process that loads it.  In a Python host (fmpy, libcosimpy) that is the
running interpreter.  shockfmu's FMUs built with a C compiler carry a C front
(:mod:`shockfmu.fmu.build`) that loads the recorded libpython itself, so the
C host runs them with :data:`BARE_ENVIRONMENT` (``run_c_host(..., bare=True)``);
pythonfmu's own binary needs a non-Python host to preload libpython and point
the embedded interpreter at its home and site-packages, which is what
:func:`host_environment` computes.

Because every pythonfmu FMU of a process shares that one interpreter, two FMUs
whose slave modules have the same name would share the first one's code
through ``sys.modules``.  The in-process runners therefore import each FMU's
slave module afresh and forget what the FMU imported once it is freed.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import numbers
import os
import shlex
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import warnings
import zipfile
from pathlib import Path

from shockfmu.errors import ParameterError, ShockFMUError
from shockfmu.fmu.callbacks import logging_callbacks

__all__ = [
    "BARE_ENVIRONMENT",
    "C_HOST_SOURCE",
    "HostError",
    "HostWarning",
    "communication_points",
    "compile_c_host",
    "compile_cached",
    "find_c_compiler",
    "find_libpython",
    "host_environment",
    "merged_environment",
    "run_c_host",
    "run_fmpy",
    "run_libcosim",
    "site_packages",
]

#: Flags for the C host: C99, every warning, and libdl for dlopen/dlsym.
C_HOST_CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra")
C_HOST_LIBS = ("-ldl",)

#: Exit codes of ``fmu_host`` (see the header of ``fmu_host.c``).
C_HOST_EXIT_CODES = {
    1: "usage, file or CSV error",
    2: "the FMU's shared library or an FMI function could not be loaded",
    3: "an FMI call returned a status worse than fmi2Warning",
    4: "completed, but an FMI call returned fmi2Warning",
}

#: The C importer's source, package data beside this module (so an installed package has it).
C_HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "fmu_host.c"

_INSTANCE_NAME = "dut"

#: The environment of a host started by ``env -i PATH=/usr/bin:/bin``.
BARE_ENVIRONMENT = {"PATH": "/usr/bin:/bin"}

#: Line ``fmu_host`` prints on stdout once its output file is complete.
_OUTPUTS_COMPLETE = "fmu_host: outputs complete"


class HostError(ShockFMUError, RuntimeError):
    """An FMI host could not load or step an FMU.

    Parameters
    ----------
    message : str
        What failed, where, and the host's own messages.
    host : str, optional
        ``"fmpy"``, ``"libcosim"``, ``"c_host"`` or ``"environment"``.
    stderr : str, optional
        What the host printed on its standard error, if it is a process.
    """

    def __init__(self, message, host=None, stderr=""):
        super().__init__(message)
        self.host = host
        self.stderr = stderr


class HostWarning(UserWarning):
    """An FMU returned ``fmi2Warning`` but the run completed."""


# ---------------------------------------------------------------- environment


def _is_shared_library(path):
    """Tell whether `path` is an ELF shared object (``ET_DYN``)."""
    try:
        with open(path, "rb") as f:
            header = f.read(18)
    except OSError:
        return False
    if len(header) < 18 or header[:4] != b"\x7fELF":
        return False
    byteorder = "little" if header[5] == 1 else "big"
    return int.from_bytes(header[16:18], byteorder) == 3  # ET_DYN


def _libpython_candidates():
    """Yield candidate libpython paths for the running interpreter, best first."""
    cfg = sysconfig.get_config_var
    # INSTSONAME is the soname the dynamic linker resolves (libpython3.X.so.1.0);
    # LDLIBRARY is the link-time name, a symlink that only -dev packages ship,
    # or a static archive when Python was built without --enable-shared.
    names = [n for n in (cfg("INSTSONAME"), cfg("LDLIBRARY")) if n]
    # LIBDIR is where the library was installed at build time.  A venv keeps
    # it, but a relocated interpreter (conda, standalone builds) does not, so
    # also look below sys.base_prefix, which always names the real install.
    dirs = [cfg("LIBDIR"), cfg("LIBPL")]
    for prefix in (sys.base_prefix, sys.base_exec_prefix):
        dirs.append(os.path.join(prefix, "lib"))
        multiarch = cfg("MULTIARCH")
        if multiarch:
            dirs.append(os.path.join(prefix, "lib", multiarch))
    seen = set()
    for d in dirs:
        for n in names:
            if d and (d, n) not in seen:
                seen.add((d, n))
                yield os.path.join(d, n)
    # Last resort: the library this very process mapped, if it links one.
    with contextlib.suppress(OSError):
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            for line in maps:
                path = line.split(maxsplit=5)[-1].strip()
                if os.path.basename(path).startswith("libpython"):
                    yield path


def find_libpython():
    """Locate the shared libpython of the running interpreter.

    Returns
    -------
    pathlib.Path
        Absolute, symlink-free path of the shared library.

    Raises
    ------
    HostError
        If no shared libpython exists (Python built without
        ``--enable-shared``), listing every place that was searched.

    Examples
    --------
    >>> find_libpython().name.startswith("libpython")
    True
    """
    searched = []
    for candidate in _libpython_candidates():
        searched.append(candidate)
        if _is_shared_library(candidate):
            return Path(os.path.realpath(candidate))
    raise HostError(
        "no shared libpython for "
        f"{sys.executable} (Py_ENABLE_SHARED = {sysconfig.get_config_var('Py_ENABLE_SHARED')}); "
        "a non-Python FMI host cannot run pythonfmu FMUs with this interpreter. "
        "Searched: " + ", ".join(searched),
        host="environment",
    )


def site_packages():
    """List the site-packages directories of the running interpreter.

    Returns
    -------
    list of pathlib.Path
        The (virtual) environment's site-packages, then the directories
        named by the plain path lines of its ``.pth`` files (editable installs
        such as ``shockfmu`` itself), each existing directory once.

    Notes
    -----
    ``PYTHONPATH`` entries are not scanned for ``.pth`` files, so an embedded
    interpreter started with ``PYTHONPATH=<site-packages>`` would miss
    editable installs unless their directories are listed too.
    """
    import site

    roots = []
    for p in [*site.getsitepackages(), sysconfig.get_path("purelib"), sysconfig.get_path("platlib")]:
        if p and os.path.isdir(p) and Path(p) not in roots:
            roots.append(Path(p))
    result = list(roots)
    for root in roots:
        for pth in sorted(root.glob("*.pth")):
            with contextlib.suppress(OSError):
                for line in pth.read_text(encoding="utf-8").splitlines():
                    line = line.strip()
                    # Lines starting with "import" are code, "#" comments.
                    if not line or line.startswith(("#", "import ", "import\t")):
                        continue
                    d = Path(line) if os.path.isabs(line) else root / line
                    if d.is_dir() and d not in result:
                        result.append(d)
    return result


def host_environment():
    """Environment variables a non-Python host needs to run pythonfmu FMUs.

    The values describe the *running* interpreter, so an FMU built and
    tested here finds the same Python in the other host.

    Returns
    -------
    dict of str to str
        ``LD_PRELOAD``: the shared libpython, whose symbols pythonfmu's
        binary expects to be loaded already;
        ``PYTHONHOME``: ``sys.base_prefix`` (``prefix:exec_prefix`` if they
        differ), where the embedded interpreter finds the standard library
        even when this interpreter runs in a venv;
        ``PYTHONPATH``: the venv's site-packages and editable-install
        directories (see :func:`site_packages`).

    Raises
    ------
    HostError
        If the interpreter has no shared libpython.

    See Also
    --------
    merged_environment : these variables merged into an existing environment.

    Examples
    --------
    >>> sorted(host_environment())
    ['LD_PRELOAD', 'PYTHONHOME', 'PYTHONPATH']
    """
    home = sys.base_prefix
    if sys.base_exec_prefix != sys.base_prefix:
        home = f"{sys.base_prefix}{os.pathsep}{sys.base_exec_prefix}"
    return {
        "LD_PRELOAD": str(find_libpython()),
        "PYTHONHOME": home,
        "PYTHONPATH": os.pathsep.join(str(p) for p in site_packages()),
    }


def merged_environment(base=None):
    """Return `base` (default ``os.environ``) with :func:`host_environment` merged in.

    Parameters
    ----------
    base : mapping of str to str, optional
        Environment to start from.

    Returns
    -------
    dict of str to str
        A new environment: libpython is put first in ``LD_PRELOAD`` and the
        site-packages first in ``PYTHONPATH``, keeping what `base` had;
        ``PYTHONHOME`` is replaced.
    """
    env = dict(os.environ if base is None else base)
    extra = host_environment()
    old_preload = env.get("LD_PRELOAD", "").strip()
    env["LD_PRELOAD"] = extra["LD_PRELOAD"] + (" " + old_preload if old_preload else "")
    old_path = env.get("PYTHONPATH", "")
    env["PYTHONPATH"] = extra["PYTHONPATH"] + (os.pathsep + old_path if old_path else "")
    env["PYTHONHOME"] = extra["PYTHONHOME"]
    return env


# -------------------------------------------------------------------- the grid


def communication_points(n_steps, step, start=0.0):
    """Communication points ``t_k = start + k*step`` for ``k = 0 .. n_steps``.

    Parameters
    ----------
    n_steps : int
        Number of macro steps.
    step : float
        Macro step size [s].
    start : float, optional
        Start time [s].

    Returns
    -------
    list of float
        ``n_steps + 1`` times [s]; outputs of step ``k`` belong to
        ``t_{k+1}``.

    Notes
    -----
    ``t_k`` is computed from ``k`` rather than by accumulating ``step``, so
    the grid does not drift (the FMPy convention).

    Examples
    --------
    >>> communication_points(3, 0.5, start=1.0)
    [1.0, 1.5, 2.0, 2.5]
    """
    return [start + k * step for k in range(n_steps + 1)]


class _Problem:
    """The validated run request shared by the three runners."""

    def __init__(self, fmu_path, inputs, outputs, step, start, parameters, n_steps,
                 initial=None, times=None):
        from fmpy import read_model_description

        self.fmu_path = Path(fmu_path)
        if not self.fmu_path.is_file():
            raise ParameterError(f"FMU {self.fmu_path}: no such file")
        inputs = dict(inputs or {})
        parameters = dict(parameters or {})
        outputs = list(outputs)
        problems = []
        mean_step = None  # of valid communication points; it stands in for `step`
        if times is not None:
            times = [float(x) for x in times]
            if n_steps is None and not inputs:
                n_steps = len(times) - 1
            bad = [k for k in range(len(times) - 1)
                   if not (math.isfinite(times[k]) and times[k + 1] > times[k])]
            if not times:
                problems.append("times: no communication point")
            elif bad or not math.isfinite(times[-1]):
                k = bad[0] if bad else len(times) - 1
                problems.append("times: must be finite and strictly increasing "
                                f"(t[{k}] = {times[k]!r} s, t[{k + 1}] = "
                                f"{times[k + 1] if k + 1 < len(times) else None!r} s)")
            else:
                start = times[0]
                mean_step = (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else 1.0
                step = mean_step
        if times is None and not (isinstance(step, numbers.Real) and math.isfinite(step)
                                  and step > 0):
            problems.append(f"step = {step!r} s: must be a finite number > 0")
        if times is None and not (isinstance(start, numbers.Real) and math.isfinite(start)):
            problems.append(f"start = {start!r} s: must be a finite number")

        lengths = {name: len(values) for name, values in inputs.items()}
        if n_steps is None:
            if not lengths:
                problems.append("no inputs: give n_steps to say how many steps to take")
            elif len(set(lengths.values())) > 1:
                problems.append(f"inputs have different lengths: {lengths}")
            n_steps = next(iter(lengths.values()), 0)
        else:
            bad = {n: m for n, m in lengths.items() if m != n_steps}
            if bad:
                problems.append(f"n_steps = {n_steps} but input lengths are {bad}")
        if n_steps < 0:
            problems.append(f"n_steps = {n_steps}: must be >= 0")
        if times is not None and len(times) != n_steps + 1:
            problems.append(f"times: {len(times)} communication points for {n_steps} steps "
                            f"(want {n_steps + 1})")

        md = read_model_description(str(self.fmu_path), validate=False)
        if md.coSimulation is None:
            problems.append(f"{self.fmu_path.name}: not a co-simulation FMU")
        elif (mean_step is not None and len(times) > 2
              and not md.coSimulation.canHandleVariableCommunicationStepSize
              and max(abs((b - a) - mean_step) for a, b in zip(times, times[1:]))
              > 1e-9 * mean_step):
            # (uneven beyond the rounding of time stamps that a fixed step leaves)
            problems.append(f"{self.fmu_path.name}: canHandleVariableCommunicationStepSize is "
                            "false, but the communication points are uneven")
        by_name = {v.name: v for v in md.modelVariables}

        def lookup(name, role, causalities):
            v = by_name.get(name)
            if v is None:
                problems.append(f"{role} {name!r}: no such variable in {self.fmu_path.name}")
            elif v.type != "Real":
                problems.append(f"{role} {name!r}: type {v.type}, only Real is supported")
            elif causalities and v.causality not in causalities:
                problems.append(
                    f"{role} {name!r}: causality {v.causality}, want {' or '.join(causalities)}"
                )
            else:
                return v.valueReference
            return None

        self.in_names = list(inputs)
        self.in_vrs = [lookup(n, "input", ("input",)) for n in self.in_names]
        self.out_names = outputs
        self.out_vrs = [lookup(n, "output", ()) for n in outputs]
        self.par_names = list(parameters)
        self.par_vrs = [lookup(n, "parameter", ("parameter",)) for n in self.par_names]
        initial = dict(initial or {})
        self.init_vrs = [lookup(n, "initial input", ("input",)) for n in initial]
        self.init_values = [float(v) for v in initial.values()]
        if problems:
            raise ParameterError(
                f"cannot run {self.fmu_path.name}:\n  " + "\n  ".join(problems)
            )

        self.model_description = md
        self.model_identifier = md.coSimulation.modelIdentifier
        self.guid = md.guid
        self.step = float(step)
        self.start = float(start)
        self.n_steps = int(n_steps)
        # rows[k] holds the input values set before step k
        self.rows = [
            [float(inputs[n][k]) for n in self.in_names] for k in range(self.n_steps)
        ]
        self.par_values = [float(parameters[n]) for n in self.par_names]
        if times is None:
            self.times = communication_points(self.n_steps, self.step, self.start)
            self.steps = [self.step] * self.n_steps
        else:
            self.times = times
            self.steps = [b - a for a, b in zip(times, times[1:])]

    def result(self, rows):
        """Turn per-step output rows into ``{name: [values]}``."""
        return {n: [row[i] for row in rows] for i, n in enumerate(self.out_names)}


# ------------------------------------------------------------ in-process hosts


@contextlib.contextmanager
def _fresh_slave_imports(unzipdir=None):
    """Make a pythonfmu FMU import its own slave code in this process.

    pythonfmu prepends the FMU's ``resources`` directory to ``sys.path`` and
    imports the slave module by name, so a module of that name already in
    ``sys.modules`` (from an earlier FMU, or from building this one) would be
    used instead of the FMU's copy.  On exit, modules imported from the
    directories the FMU added to ``sys.path`` are forgotten and those
    directories removed, so the next FMU starts clean too.
    """
    if unzipdir is not None:
        with contextlib.suppress(OSError):
            module = (Path(unzipdir) / "resources" / "slavemodule.txt").read_text().strip()
            if module:
                sys.modules.pop(module, None)
    path_before = list(sys.path)
    try:
        yield
    finally:
        added = [p for p in sys.path if p not in path_before]
        roots = [os.path.realpath(p) + os.sep for p in added]
        for name, mod in list(sys.modules.items()):
            f = getattr(mod, "__file__", None)
            if f and any(os.path.realpath(f).startswith(r) for r in roots):
                del sys.modules[name]
        sys.path[:] = [p for p in sys.path if p not in added]


def run_fmpy(fmu_path, inputs, outputs, step=None, start=0.0, parameters=None, *,
             n_steps=None, initial=None, times=None):
    """Step an FMU in fmpy with zero-order-hold inputs.

    Parameters
    ----------
    fmu_path : path-like
        FMI 2.0 co-simulation FMU.
    inputs : mapping of str to sequence of float
        Input name -> one value per step, in the unit the FMU declares for
        that input [unit of the input]; value ``k`` is applied over
        ``[t_k, t_k + step)``.  All sequences have the same length.
    outputs : list of str
        Real variables to read after each step.
    step : float, optional
        Macro step size [s]; needed unless `times` is given.
    start : float, optional
        Start time ``t_0`` [s].
    parameters : mapping of str to float, optional
        Real parameters, in the units the FMU declares for them [unit of
        each parameter]; set before initialisation.
    n_steps : int, optional
        Number of steps; needed only when `inputs` is empty.
    initial : mapping of str to float, optional
        Input values at the start time ``t_0``, set in initialisation mode
        (the first sample of a replayed record) [unit of the input]; by default
        the inputs keep their start values until the first step's are set.
    times : sequence of float, optional
        The communication points ``t_0 < t_1 < ... < t_n`` [s] (``n + 1``
        values for ``n`` steps), for instance a record's own time stamps;
        they replace `step` and `start`, and uneven points need an FMU with
        ``canHandleVariableCommunicationStepSize``.

    Returns
    -------
    dict of str to list of float
        Output name -> value at ``t_{k+1}`` for each step ``k``, in the unit
        the FMU declares for that output [unit of the output].

    Raises
    ------
    ParameterError
        If a name is unknown, not Real, has the wrong causality, or the
        inputs do not line up (all problems are listed).
    HostError
        If an FMI call fails; the message has the call, the time and the
        FMU's log messages.

    See Also
    --------
    run_libcosim, run_c_host : the same run in the other hosts.
    """
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    prob = _Problem(fmu_path, inputs, outputs, step, start, parameters, n_steps, initial,
                    times)
    log = []

    def record(status, category, message):
        label = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
        tag = label[status] if 0 <= status < len(label) else str(status)
        log.append(f"[fmi2{tag}] {category}: {message}")

    callbacks = logging_callbacks(record)

    rows = []
    t = prob.start
    call = "fmi2Instantiate"
    unzipdir = extract(str(prob.fmu_path), unzipdir=tempfile.mkdtemp(prefix="shockfmu-fmpy-"))
    try:
        with _fresh_slave_imports(unzipdir):
            fmu = FMU2Slave(
                guid=prob.guid,
                unzipDirectory=str(unzipdir),
                modelIdentifier=prob.model_identifier,
                instanceName=_INSTANCE_NAME,
            )
            try:
                fmu.instantiate(callbacks=callbacks, loggingOn=True)
                try:
                    call = "fmi2SetupExperiment"
                    fmu.setupExperiment(startTime=prob.start)
                    if prob.par_vrs:
                        call = "fmi2SetReal(parameters)"
                        fmu.setReal(prob.par_vrs, prob.par_values)
                    call = "fmi2EnterInitializationMode"
                    fmu.enterInitializationMode()
                    if prob.init_vrs:
                        call = "fmi2SetReal(initial inputs)"
                        fmu.setReal(prob.init_vrs, prob.init_values)
                    call = "fmi2ExitInitializationMode"
                    fmu.exitInitializationMode()
                    for k, u in enumerate(prob.rows):
                        t = prob.times[k]
                        if prob.in_vrs:
                            call = "fmi2SetReal"
                            fmu.setReal(prob.in_vrs, u)
                        call = "fmi2DoStep"
                        fmu.doStep(currentCommunicationPoint=t,
                                   communicationStepSize=prob.steps[k])
                        call = "fmi2GetReal"
                        rows.append(list(fmu.getReal(prob.out_vrs)) if prob.out_vrs else [])
                    call = "fmi2Terminate"
                    fmu.terminate()
                finally:
                    fmu.freeInstance()
            except FMICallException as e:
                raise HostError(
                    f"fmpy: {call} at t = {t!r} s failed for {prob.fmu_path.name}: {e}"
                    + "".join("\n  " + m for m in log),
                    host="fmpy",
                ) from e
            except Exception as e:
                if call != "fmi2Instantiate":
                    raise
                raise HostError(
                    f"fmpy: cannot load or instantiate {prob.fmu_path.name}: {e}"
                    + "".join("\n  " + m for m in log),
                    host="fmpy",
                ) from e
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    for m in log:
        if m.startswith("[fmi2Warning]"):
            warnings.warn(f"fmpy: {prob.fmu_path.name}: {m}", HostWarning, stacklevel=2)
    return prob.result(rows)


def _nanoseconds(seconds, what):
    """Convert `seconds` to libcosim's integer nanoseconds, exactly or not at all."""
    ns = round(seconds * 1e9)
    if not math.isclose(ns * 1e-9, seconds, rel_tol=1e-12, abs_tol=1e-18):
        raise ParameterError(
            f"{what} = {seconds!r} s: libcosim counts time in whole nanoseconds"
        )
    return ns


def _cosim_execution(start_ns, step_ns):
    """Create a libcosim execution starting at `start_ns` with a fixed step."""
    from libcosimpy.CosimExecution import CosimExecution

    if start_ns == 0:
        return CosimExecution.from_step_size(step_size=step_ns)
    # libcosimpy 0.0.6 hard-codes a start time of 0; cosim_execution_create
    # takes one, so call it and wrap the pointer as from_step_size does.
    from ctypes import POINTER, c_int64

    from libcosimpy._internal import libcosimc, wrap_function

    create = wrap_function(
        lib=libcosimc(),
        funcname="cosim_execution_create",
        argtypes=[c_int64, c_int64],
        restype=POINTER(CosimExecution),
    )
    key = getattr(CosimExecution, "_CosimExecution__create_key", None)
    if key is None:
        raise HostError(
            "libcosim: this libcosimpy cannot start an execution at t != 0; use start = 0",
            host="libcosim",
        )
    return CosimExecution(key, create(start_ns, step_ns))


def run_libcosim(fmu_path, inputs, outputs, step, start=0.0, parameters=None, *, n_steps=None):
    """Step an FMU in libcosim (via libcosimpy) with zero-order-hold inputs.

    Parameters
    ----------
    fmu_path : path-like
        FMI 2.0 co-simulation FMU.
    inputs : mapping of str to sequence of float
        Input name -> one value per step, in the unit the FMU declares for
        that input [unit of the input]; value ``k`` is applied over
        ``[t_k, t_k + step)``.
    outputs : list of str
        Real variables to read after each step.
    step : float
        Macro step size [s]; must be a whole number of nanoseconds.
    start : float, optional
        Start time ``t_0`` [s]; a whole number of nanoseconds.
    parameters : mapping of str to float, optional
        Real parameters, in the units the FMU declares for them [unit of
        each parameter]; given to libcosim as initial values (applied
        before initialisation).
    n_steps : int, optional
        Number of steps; needed only when `inputs` is empty.

    Returns
    -------
    dict of str to list of float
        Output name -> value at ``t_{k+1}`` for each step ``k``, in the unit
        the FMU declares for that output [unit of the output].

    Raises
    ------
    ParameterError
        As :func:`run_fmpy`, or if `step` or `start` is not a whole number
        of nanoseconds.
    HostError
        If libcosim cannot load the FMU or a step fails.

    Notes
    -----
    Inputs go through an override manipulator: the value set before
    ``execution.step()`` is applied to the FMU before its ``fmi2DoStep``
    and stays until overridden.  Outputs come from a last-value observer.
    libcosim computes ``t_k`` from integer nanoseconds, so the time the FMU
    sees may differ from ``start + k*step`` in the last bits.  The FMU's log
    messages go to libcosim's log on the process's standard error; the
    level is set to warnings and worse.
    """
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    prob = _Problem(fmu_path, inputs, outputs, step, start, parameters, n_steps)
    step_ns = _nanoseconds(prob.step, "step")
    start_ns = _nanoseconds(prob.start, "start")

    def fail(what, t=None):
        at = f" at t = {t!r} s" if t is not None else ""
        return HostError(
            f"libcosim: {what}{at} failed for {prob.fmu_path.name}: {get_last_error_message().strip()}"
            " (the FMU's own messages are in libcosim's log on stderr)",
            host="libcosim",
        )

    log_output_level(CosimLogLevel.WARNING)
    rows = []
    with _fresh_slave_imports():
        # libcosim unpacks the FMU itself; drop a same-named module anyway.
        with zipfile.ZipFile(prob.fmu_path) as z, contextlib.suppress(KeyError):
            sys.modules.pop(z.read("resources/slavemodule.txt").decode().strip(), None)
        # Every libcosim object is held here so that all are destroyed, and
        # with them the FMU instance, before the FMU's modules are forgotten.
        held = {"execution": _cosim_execution(start_ns, step_ns)}
        try:
            execution = held["execution"]
            slave = held["slave"] = CosimLocalSlave(
                fmu_path=str(prob.fmu_path.resolve()), instance_name=_INSTANCE_NAME
            )
            index = execution.add_local_slave(local_slave=slave)
            if index < 0:
                raise fail("loading the FMU")
            manipulator = held["manipulator"] = CosimManipulator.create_override()
            observer = held["observer"] = CosimObserver.create_last_value()
            if not (execution.add_manipulator(manipulator=manipulator)
                    and execution.add_observer(observer=observer)):
                raise fail("adding the manipulator and observer")
            for name, vr, value in zip(prob.par_names, prob.par_vrs, prob.par_values):
                if not execution.real_initial_value(index, vr, value):
                    raise fail(f"setting parameter {name} = {value!r}")
            for k, u in enumerate(prob.rows):
                t = prob.times[k]
                if prob.in_vrs and not manipulator.slave_real_values(index, prob.in_vrs, u):
                    raise fail("setting inputs", t)
                if not execution.step():
                    raise fail("step", t)
                rows.append(list(observer.last_real_values(index, prob.out_vrs)) if prob.out_vrs else [])
        finally:
            execution = slave = manipulator = observer = None
            held.pop("execution")  # the execution goes first, then its parts
            held.clear()
    return prob.result(rows)


# ------------------------------------------------------------------ the C host


def find_c_compiler():
    """Return the C compiler command (``$CC``, else ``cc``, ``gcc``, ``clang``).

    Returns
    -------
    list of str or None
        The command split into words, or None if no compiler is found.
    """
    cc = os.environ.get("CC", "").strip()
    if cc:
        words = shlex.split(cc)
        if shutil.which(words[0]):
            return words
    for name in ("cc", "gcc", "clang"):
        exe = shutil.which(name)
        if exe:
            return [exe]
    return None


def compile_cached(compiler, cflags, source, libs, build_dir, stem, suffix=""):
    """Compile ``source`` into ``build_dir/<stem>-<hash><suffix>``, reusing an earlier build.

    The hash covers the source, the compiler and the flags. The compiler writes
    to a private name that is then renamed: concurrent builds never see a
    half-written file.

    Parameters
    ----------
    compiler, cflags, libs : list of str
        The compiler command, its flags before ``-o`` and what follows the source.
    source : path-like
        The C source file.
    build_dir : path-like
        Where the result goes (created if missing).
    stem, suffix : str
        Name of the result around the hash (``suffix`` e.g. ``".so"``).

    Returns
    -------
    Path
        The compiled file.

    Raises
    ------
    subprocess.CalledProcessError
        If the compiler fails; ``cmd`` and ``stderr`` carry its words.
    """
    source = Path(source)
    digest = hashlib.sha256(
        source.read_bytes() + repr((compiler, cflags, libs)).encode()
    ).hexdigest()[:16]
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    out = build_dir / f"{stem}-{digest}{suffix}"
    if out.is_file() and os.access(out, os.X_OK):
        return out
    tmp = build_dir / f".{stem}-{digest}-{os.getpid()}{suffix}"
    cmd = [*compiler, *cflags, "-o", str(tmp), str(source), *libs]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise subprocess.CalledProcessError(proc.returncode, cmd, proc.stdout, proc.stderr)
    os.replace(tmp, out)
    return out


def compile_c_host(build_dir, source=None):
    """Compile the C importer ``fmu_host``, reusing an earlier build.

    Parameters
    ----------
    build_dir : path-like
        Directory for the executable (created if missing).
    source : path-like, optional
        C source; default :data:`C_HOST_SOURCE` (``fmu/c_host/fmu_host.c``,
        package data).

    Returns
    -------
    pathlib.Path
        The executable ``fmu_host-<hash>``; the hash covers the source,
        compiler and flags, so a changed source is rebuilt and an unchanged
        one is not.

    Raises
    ------
    HostError
        If the source or a C compiler is missing or compilation fails (with
        the compiler's messages).
    """
    source = Path(source) if source is not None else C_HOST_SOURCE
    if not source.is_file():
        raise HostError(
            f"C host source {source} not found (the package ships it as "
            "shockfmu/fmu/c_host/fmu_host.c; pass source=...)",
            host="c_host",
        )
    compiler = find_c_compiler()
    if compiler is None:
        raise HostError(
            "no C compiler: set CC or install cc/gcc/clang to build the C FMI host",
            host="c_host",
        )
    try:
        return compile_cached(compiler, C_HOST_CFLAGS, source, C_HOST_LIBS, build_dir,
                              "fmu_host")
    except subprocess.CalledProcessError as exc:
        raise HostError(
            f"compiling the C host failed ({shlex.join(exc.cmd)}):\n{exc.stderr}",
            host="c_host",
            stderr=exc.stderr,
        ) from None


def _default_build_dir():
    return Path(tempfile.gettempdir()) / f"shockfmu-c-host-{os.getuid()}"


def run_c_host(
    fmu_path,
    inputs,
    outputs,
    step,
    start=0.0,
    parameters=None,
    *,
    n_steps=None,
    executable=None,
    env=None,
    timeout=None,
    allow_unload_crash=False,
    bare=False,
):
    """Step an FMU in the C importer ``fmu_host``, in its own process.

    Parameters
    ----------
    fmu_path : path-like
        FMI 2.0 co-simulation FMU with a ``binaries/linux64`` library.
    inputs : mapping of str to sequence of float
        Input name -> one value per step, in the unit the FMU declares for
        that input [unit of the input]; value ``k`` is applied over
        ``[t_k, t_k + step)``.
    outputs : list of str
        Real variables to read after each step.
    step : float
        Macro step size [s].
    start : float, optional
        Start time ``t_0`` [s].
    parameters : mapping of str to float, optional
        Real parameters, in the units the FMU declares for them [unit of
        each parameter]; set before initialisation.
    n_steps : int, optional
        Number of steps; needed only when `inputs` is empty.
    executable : path-like, optional
        A built ``fmu_host``; default: :func:`compile_c_host` into a cache
        directory under the system temp directory.
    env : mapping of str to str, optional
        Environment for the host; default ``os.environ``, or
        :data:`BARE_ENVIRONMENT` when `bare`.  Unless `bare`, the variables
        of :func:`host_environment` are merged in.
    timeout : float, optional
        Wall-clock time before the host is killed [s]; default: no limit.
    allow_unload_crash : bool, optional
        If True, a host that wrote every output and then died while freeing
        or unloading the FMU gives its results with a :class:`HostWarning`
        instead of an error.  pythonfmu finalises its embedded interpreter
        at unload; with extension modules such as scipy imported inside the
        FMU that crashes intermittently (measured: SIGSEGV in
        ``Py_FinalizeEx``, about 1 run in 15).
    bare : bool, optional
        Start the host as a tool user would: with `env` (default
        :data:`BARE_ENVIRONMENT`, only ``PATH=/usr/bin:/bin``) as it is, no
        libpython preloaded, no ``PYTHONHOME``.  Only a self-contained FMU
        (see :mod:`shockfmu.fmu.build`) runs so.

    Returns
    -------
    dict of str to list of float
        Output name -> value at ``t_{k+1}`` for each step ``k``, in the unit
        the FMU declares for that output [unit of the output].  Values
        cross the process boundary as ``repr`` / ``%.17g`` text, which
        round-trips every double.

    Raises
    ------
    ParameterError
        As :func:`run_fmpy`.
    HostError
        If the host exits nonzero or dies by a signal; the message has the
        exit code's meaning and the host's standard error (which includes the
        failing FMI call and the FMU's log messages).

    Warns
    -----
    HostWarning
        If the run completed but an FMI call returned ``fmi2Warning``.
    """
    prob = _Problem(fmu_path, inputs, outputs, step, start, parameters, n_steps)
    if not sys.platform.startswith("linux"):
        raise HostError(f"the C host runs linux64 binaries only, not on {sys.platform}", host="c_host")
    exe = Path(executable) if executable is not None else compile_c_host(_default_build_dir())
    if bare:
        run_env = dict(BARE_ENVIRONMENT if env is None else env)
    else:
        run_env = merged_environment(env)

    with tempfile.TemporaryDirectory(prefix="shockfmu-c-host-") as tmp:
        tmp = Path(tmp)
        fmu_dir = tmp / "fmu"
        with zipfile.ZipFile(prob.fmu_path) as z:
            z.extractall(fmu_dir)
        library = fmu_dir / "binaries" / "linux64" / f"{prob.model_identifier}.so"
        if not library.is_file():
            raise HostError(
                f"{prob.fmu_path.name} has no binaries/linux64/{prob.model_identifier}.so",
                host="c_host",
            )
        in_csv, out_csv = tmp / "inputs.csv", tmp / "outputs.csv"
        with open(in_csv, "w", encoding="ascii") as f:
            f.write(",".join(["time", "step", *prob.in_names]) + "\n")
            for k, u in enumerate(prob.rows):
                f.write(",".join(repr(x) for x in (prob.times[k], prob.step, *u)) + "\n")
        cmd = [
            str(exe), str(fmu_dir), prob.model_identifier, str(in_csv), str(out_csv),
            "--vr-in", ",".join(str(v) for v in prob.in_vrs),
            "--vr-out", ",".join(str(v) for v in prob.out_vrs),
            "--start", repr(prob.start),
            "--guid", prob.guid,
            "--quiet",
        ]
        for vr, value in zip(prob.par_vrs, prob.par_values):
            cmd += ["--param", f"{vr}={value!r}"]
        try:
            proc = subprocess.run(cmd, env=run_env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as e:
            raise HostError(
                f"C host: {prob.fmu_path.name} did not finish within {timeout} s",
                host="c_host",
                stderr=e.stderr or "",
            ) from e
        complete = _OUTPUTS_COMPLETE in proc.stdout
        unload_crash = proc.returncode < 0 and complete
        if unload_crash and allow_unload_crash:
            warnings.warn(
                f"C host: {prob.fmu_path.name}: outputs complete, then the host died "
                f"(signal {-proc.returncode}) while freeing/unloading the FMU",
                HostWarning,
                stacklevel=2,
            )
        elif proc.returncode not in (0, 4):
            if proc.returncode < 0:
                why = f"killed by signal {-proc.returncode}"
                with contextlib.suppress(ValueError):
                    why = f"killed by {signal.Signals(-proc.returncode).name}"
                if complete:
                    why += (" after writing every output, while freeing/unloading the FMU;"
                            " pythonfmu's interpreter finalisation crashes like this when"
                            " the FMU imports extension modules (e.g. scipy)")
            else:
                why = C_HOST_EXIT_CODES.get(proc.returncode, "unknown exit code")
            raise HostError(
                f"C host: {prob.fmu_path.name} failed with exit code {proc.returncode} "
                f"({why}):\n{proc.stderr.rstrip()}",
                host="c_host",
                stderr=proc.stderr,
            )
        if proc.returncode == 4:
            warnings.warn(
                f"C host: {prob.fmu_path.name}: {proc.stderr.rstrip()}", HostWarning, stacklevel=2
            )
        lines = out_csv.read_text(encoding="ascii").splitlines()[1:]
    if len(lines) != prob.n_steps:
        raise HostError(
            f"C host: {len(lines)} output rows for {prob.n_steps} steps:\n{proc.stderr}",
            host="c_host",
            stderr=proc.stderr,
        )
    rows = [[float(x) for x in line.split(",")[1:]] for line in lines]
    return prob.result(rows)
