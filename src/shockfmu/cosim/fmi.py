"""FMI 2.0 instances for the master: fmpy's ``FMU2Slave`` with raw ctypes calls.

Every FMU file of a system is extracted once; each component becomes one
:class:`FMUInstance`, which keeps the ctypes function pointers of the hot
path (``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal``) and the FMU's log
messages.  :class:`FMUPool` owns the instances and the extracted files and
frees them all in :meth:`FMUPool.close`, also after a failure.

Why raw calls: fmpy's convenience methods build new ctypes arrays and a
Python list on every call (about 2 us each); the master builds its value
reference and value arrays once and passes them to the function pointers.
``fmi2SetReal`` and ``fmi2GetReal`` are also kept untyped (no ``argtypes``,
:attr:`FMUInstance.set_real_fast`, :attr:`FMUInstance.get_real_fast`): fmpy's
typed pointers convert each argument with ``from_param`` (for the two arrays
about 1.8 us per call); called only with ctypes objects of the declared C
types (``c_void_p`` component, ``c_uint`` and ``c_double`` arrays,
``c_size_t`` count), the untyped ones make the same C call without it.

pythonfmu FMUs share the interpreter of the process: each FMU's slave module
is imported afresh when its first instance is created, and the modules it
imported are forgotten when the pool is closed (the same discipline as
:mod:`shockfmu.fmu.hosts`).

A pool made with ``keep=True`` (the master's default) keeps each FMU file it
extracts, and the slave code imported from it, for the next runs of the
process instead: every extraction's modules stay alive (pythonfmu keeps the
classes it instantiated, and with them their modules), so extracting an FMU
anew for every run grew a process by about 5 MB a run, and cost about 0.25 s
a run of ``quarter_car_mmr`` (60 runs of 0.01 s: 19 to 22 s against 5.3 s).
Kept files share one budget (:data:`~shockfmu.ssp._archive.MAX_UNPACKED_BYTES`)
and are removed when the process exits (:func:`keep_fmus_in` chooses where
they go).
"""

from __future__ import annotations

import collections
import contextlib
import ctypes
import os
import shutil
import sys
import tempfile
import threading
from pathlib import Path

from shockfmu.errors import CouplingError

__all__ = ["FMIStatusError", "FMUInstance", "FMUPool", "STATUS", "keep_fmus_in"]

#: FMI 2.0 status codes by value.
STATUS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")

_OK, _WARNING, _DISCARD, _ERROR, _FATAL = range(5)


class FMIStatusError(CouplingError):
    """An FMI call of one unit returned a status worse than ``fmi2Warning``.

    Parameters
    ----------
    unit : str
        Component name.
    call : str
        FMI function, e.g. ``"fmi2DoStep"``.
    status : int
        The status it returned.
    time : float or None
        Communication point [s] at which it failed.
    messages : list of str
        The unit's log messages (most recent last).
    """

    def __init__(self, unit, call, status, time=None, messages=()):
        self.unit = unit
        self.call = call
        self.status = status
        self.time = time
        self.messages = list(messages)
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        at = f" at t = {time:.9g} s" if time is not None else ""
        text = f"unit {unit!r}: {call}{at} returned {label}"
        if self.messages:
            text += ": " + self.messages[-1]
            if len(self.messages) > 1:
                text += "".join("\n  " + m for m in self.messages[:-1][-5:])
        super().__init__(text)


def _c_array(ctype, values):
    arr = (ctype * max(len(values), 1))()
    for i, v in enumerate(values):
        arr[i] = v
    return arr


def _untyped(dll, name):
    """The function ``name`` of ``dll`` without ``argtypes``, returning an ``fmi2Status`` int."""
    f = dll._FuncPtr((name, dll))
    f.restype = ctypes.c_int
    return f


class FMUInstance:
    """One instantiated FMU of the system.

    Parameters
    ----------
    interface : shockfmu.cosim.graph.UnitInterface
        Names, value references and capabilities of the FMU.
    unzipdir : str
        Where the FMU file is extracted.

    Attributes
    ----------
    name : str
        Component name (also the FMI instance name).
    messages : collections.deque of str
        The last 200 log messages of the instance, ``"[status] category: text"``.
    phase : str
        ``"instantiated"``, ``"initialized"``, ``"failed"`` (after
        ``fmi2Error``), ``"fatal"`` (after ``fmi2Fatal``), ``"terminated"``,
        ``"freed"`` or ``"abandoned"`` (a fatal instance, never freed).
    component : int
        The ``fmi2Component`` pointer.
    set_real, get_real, do_step : ctypes function pointers
        ``fmi2SetReal``, ``fmi2GetReal``, ``fmi2DoStep`` of the FMU's library.
    c_component : ctypes.c_void_p
        The ``fmi2Component`` pointer as a ctypes object (for the untyped pointers).
    set_real_fast, get_real_fast : ctypes function pointers
        ``fmi2SetReal`` and ``fmi2GetReal`` without ``argtypes``: call them only
        with ``c_component``, a ``c_uint`` array, a ``c_size_t`` and a
        ``c_double`` array.
    """

    def __init__(self, interface, unzipdir):
        from fmpy.fmi2 import FMU2Slave

        from shockfmu.fmu.callbacks import logging_callbacks

        self.name = interface.name
        self.interface = interface
        self.messages = collections.deque(maxlen=200)
        self.phase = "loading"
        self.fmu = FMU2Slave(
            guid=interface.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=interface.model_identifier,
            instanceName=interface.name,
        )
        sink = self.messages

        def record(status, cat, text):
            tag = STATUS[status] if 0 <= status < len(STATUS) else str(status)
            sink.append(f"[{tag}] {cat}: {text}" if cat else f"[{tag}] {text}")

        cb = logging_callbacks(record)
        self._callbacks = cb  # keep the ctypes callbacks alive as long as the instance
        try:
            self.fmu.instantiate(callbacks=cb, loggingOn=True)
        except Exception as exc:
            with contextlib.suppress(Exception):
                self.fmu.freeLibrary()
            self.phase = "freed"
            raise CouplingError(
                f"unit {self.name!r}: cannot instantiate {interface.source}: {exc}"
                + "".join("\n  " + m for m in self.messages)
            ) from exc
        self.phase = "instantiated"
        self.component = self.fmu.component
        dll = self.fmu.dll
        self.set_real = dll.fmi2SetReal
        self.get_real = dll.fmi2GetReal
        self.do_step = dll.fmi2DoStep
        self.c_component = ctypes.c_void_p(self.component)
        self.set_real_fast = _untyped(dll, "fmi2SetReal")
        self.get_real_fast = _untyped(dll, "fmi2GetReal")
        self._fn = dll

    # ------------------------------------------------------------ helpers
    def fail(self, call, status, time=None):
        """Build the :class:`FMIStatusError` of a failed call (and mark the instance).

        Parameters
        ----------
        call : str
            Name of the FMI function, for the message.
        status : int
            The ``fmi2Status`` it returned.
        time : float, optional
            Simulation time of the call, for the message [s].

        Returns
        -------
        FMIStatusError
            The error, with the FMU's logged messages.
        """
        if status >= _FATAL:
            self.phase = "fatal"  # FMI 2.0: no further call to any instance of the FMU
        elif status >= _ERROR and self.phase != "fatal":
            self.phase = "failed"
        return FMIStatusError(self.name, call, status, time, list(self.messages))

    def check(self, call, status, time=None):
        """Raise :class:`FMIStatusError` if ``status`` is worse than ``fmi2Warning``.

        Parameters
        ----------
        call : str
            Name of the FMI function, for the message.
        status : int
            The ``fmi2Status`` it returned.
        time : float, optional
            Simulation time of the call, for the message [s].

        Raises
        ------
        FMIStatusError
            For ``fmi2Discard`` and worse.
        """
        if status > _WARNING:
            raise self.fail(call, status, time)

    def vrs(self, names):
        """Value references of ``names`` as a ctypes ``fmi2ValueReference`` array.

        Parameters
        ----------
        names : sequence of str
            Variable names.

        Returns
        -------
        ctypes array of c_uint
            Their value references, in order [-].
        """
        return _c_array(ctypes.c_uint, [self.interface.variables[n][0] for n in names])

    # ------------------------------------------------------------- lifecycle
    def setup(self, start_time, stop_time=None, tolerance=None):
        """``fmi2SetupExperiment``.

        Parameters
        ----------
        start_time : float
            Start time [s].
        stop_time : float, optional
            Stop time [s]; ``None`` declares none.
        tolerance : float, optional
            Relative tolerance for the FMU's own solver [-]; ``None`` declares none.
        """
        f = self._fn.fmi2SetupExperiment
        self.check("fmi2SetupExperiment",
                   f(self.component, tolerance is not None, tolerance or 0.0, start_time,
                     stop_time is not None, stop_time if stop_time is not None else 0.0),
                   start_time)

    def set_start_values(self, values, time=None):
        """Set variables by name (parameters and inputs) before initialisation.

        Parameters
        ----------
        values : mapping of str to float, int, bool or str
            Variable name -> value, in the variable's declared unit [declared unit]; the
            modelDescription type decides the call.
        time : float, optional
            Simulation time, for an error message [s].

        Raises
        ------
        CouplingError
            Listing every unknown name and every value of the wrong kind.
        """
        problems = []
        by_type = collections.defaultdict(list)
        for name, value in values.items():
            info = self.interface.variables.get(name)
            if info is None:
                problems.append(f"{self.name}.{name}: no such variable")
                continue
            vr, typ, causality = info[0], info[1], info[2]
            if causality not in ("parameter", "input", "calculatedParameter", "local"):
                problems.append(f"{self.name}.{name} = {value!r}: an {causality} cannot be set")
                continue
            try:
                if typ == "Real":
                    value = float(value)
                elif typ in ("Integer", "Enumeration"):
                    if float(value) != int(float(value)):
                        raise ValueError("not an integer")
                    value = int(float(value))
                elif typ == "Boolean":
                    value = bool(value) if not isinstance(value, str) else \
                        value.strip().lower() in ("1", "true", "yes")
                else:
                    value = str(value)
            except (TypeError, ValueError) as exc:
                problems.append(f"{self.name}.{name} = {value!r}: not a valid {typ} ({exc})")
                continue
            by_type[typ].append((vr, value))
        if problems:
            raise CouplingError("cannot set start values:\n  " + "\n  ".join(problems))
        calls = {
            "Real": ("fmi2SetReal", ctypes.c_double),
            "Integer": ("fmi2SetInteger", ctypes.c_int),
            "Enumeration": ("fmi2SetInteger", ctypes.c_int),
            "Boolean": ("fmi2SetBoolean", ctypes.c_int),
        }
        for typ, items in by_type.items():
            vr = _c_array(ctypes.c_uint, [i[0] for i in items])
            if typ == "String":
                val = _c_array(ctypes.c_char_p, [i[1].encode("utf-8") for i in items])
                call = "fmi2SetString"
            else:
                call, ctype = calls[typ]
                val = _c_array(ctype, [i[1] for i in items])
            self.check(call, getattr(self._fn, call)(self.component, vr, len(items), val), time)

    def enter_initialization(self, time=None):
        """``fmi2EnterInitializationMode``.

        Parameters
        ----------
        time : float, optional
            Simulation time, for an error message [s].
        """
        self.check("fmi2EnterInitializationMode",
                   self._fn.fmi2EnterInitializationMode(self.component), time)

    def exit_initialization(self, time=None):
        """``fmi2ExitInitializationMode``.

        Parameters
        ----------
        time : float, optional
            Simulation time, for an error message [s].
        """
        self.check("fmi2ExitInitializationMode",
                   self._fn.fmi2ExitInitializationMode(self.component), time)
        self.phase = "initialized"

    # -------------------------------------------------------------- FMU state
    def get_state(self, time=None):
        """A new ``fmi2FMUstate`` of the instance (free it with :meth:`free_state`).

        Parameters
        ----------
        time : float, optional
            Simulation time, for an error message [s].

        Returns
        -------
        ctypes.c_void_p
            The state handle.
        """
        state = ctypes.c_void_p()
        self.check("fmi2GetFMUstate",
                   self._fn.fmi2GetFMUstate(self.component, ctypes.byref(state)), time)
        return state

    def set_state(self, state, time=None):
        """Restore a state from :meth:`get_state`.

        Parameters
        ----------
        state : ctypes.c_void_p
            A handle from :meth:`get_state`.
        time : float, optional
            Simulation time, for an error message [s].
        """
        self.check("fmi2SetFMUstate", self._fn.fmi2SetFMUstate(self.component, state), time)

    def free_state(self, state):
        """Free a state from :meth:`get_state` (errors are only logged).

        Parameters
        ----------
        state : ctypes.c_void_p
            A handle from :meth:`get_state` (a null handle is ignored).
        """
        if state:
            status = self._fn.fmi2FreeFMUstate(self.component, ctypes.byref(state))
            if status > _WARNING:
                self.messages.append(f"[master] fmi2FreeFMUstate returned {STATUS[status]}")

    # --------------------------------------------------------------- shutdown
    def terminate(self):
        """``fmi2Terminate`` if the instance is in a state that allows it."""
        if self.phase in ("initialized",):
            status = self._fn.fmi2Terminate(self.component)
            self.phase = "terminated"
            if status > _WARNING:
                self.messages.append(f"[master] fmi2Terminate returned {STATUS[status]}")

    def free(self):
        """``fmi2FreeInstance`` and unload the library (once).

        After ``fmi2Fatal`` FMI 2.0 allows no call at all, ``fmi2FreeInstance``
        included: the instance and its library are then left as they are
        (phase ``"abandoned"``) until the process ends.
        """
        if self.phase in ("freed", "abandoned"):
            return
        if self.phase == "fatal":
            self.phase = "abandoned"
            return
        try:
            self._fn.fmi2FreeInstance(self.component)
        finally:
            self.phase = "freed"
            with contextlib.suppress(Exception):
                self.fmu.freeLibrary()


# The FMU files kept extracted for the whole process (FMUPool(keep=True)).
_KEPT = {"root": None, "dirs": {}, "bytes": 0}
_KEPT_LOCK = threading.Lock()


def keep_fmus_in(directory):
    """Extract the FMUs that pools keep (``FMUPool(keep=True)``) into ``directory`` from now on.

    Default: a folder of the system's temporary directory, removed when the
    process exits. A dask worker of a sweep passes its own local directory,
    which the worker removes.

    Parameters
    ----------
    directory : str or path-like
        An existing folder.
    """
    with _KEPT_LOCK:
        _KEPT["root"] = str(directory)


def _kept_root():
    """Where kept FMU files go (made, and registered for removal at exit, on first use)."""
    if _KEPT["root"] is None:
        import atexit

        d = tempfile.mkdtemp(prefix="shockfmu-fmus-")
        atexit.register(shutil.rmtree, d, ignore_errors=True)
        _KEPT["root"] = d
    return _KEPT["root"]


def _file_key(source):
    """What identifies an FMU file's content for the kept extractions."""
    st = os.stat(source)
    return os.path.realpath(source), st.st_size, st.st_mtime_ns


def _slave_module(d):
    """The name of the slave module of the FMU extracted in ``d`` (``None``: not pythonfmu)."""
    with contextlib.suppress(OSError):
        return (Path(d) / "resources" / "slavemodule.txt").read_text().strip() or None
    return None


def _module_is_from(name, d):
    """Whether ``sys.modules[name]`` was imported from the folder ``d``."""
    f = getattr(sys.modules.get(name), "__file__", None)
    return bool(f) and os.path.realpath(f).startswith(os.path.realpath(d) + os.sep)


def _drop_shadowing_module(d):
    """Forget a module of the name of ``d``'s slave module that was imported from elsewhere.

    It would shadow this FMU's own slave code: imported by a build, by an FMU freed
    before, or by another version of this FMU kept in another folder.
    """
    module = _slave_module(d)
    if module and module in sys.modules and not _module_is_from(module, d):
        sys.modules.pop(module, None)


class FMUPool:
    """Extracted FMU files and their instances; closing frees everything.

    Use as a context manager or call :meth:`close` in a ``finally`` block.

    Parameters
    ----------
    keep : bool
        Keep each FMU file extracted, and its slave code imported, for later
        pools of the process (see the module docstring), instead of
        extracting it for this pool and removing it at :meth:`close`. An FMU
        with an instance that ended in fmi2Fatal is not kept; neither is one
        beyond the kept files' budget (it is extracted for this pool alone).

    Attributes
    ----------
    instances : dict
        Component name -> :class:`FMUInstance`, in creation order.
    """

    def __init__(self, keep=False):
        self.keep = keep
        self.instances = {}
        self._dirs = {}
        self._kept = {}  # source -> (key, folder) of the kept files this pool uses
        self._unpacked = 0  # bytes unpacked from FMU files so far
        self._path_before = list(sys.path)
        self.shutdown_errors = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _unzip(self, source):
        if self.keep:
            d = self._unzip_kept(source)
            if d is not None:
                return d
        from shockfmu.errors import SSPError
        from shockfmu.ssp._archive import MAX_UNPACKED_BYTES, unpack_fmu

        key = os.path.realpath(source)
        d = self._dirs.get(key)
        if d is None:
            # Checked member by member and against one size budget for all the FMUs of
            # the run before anything is written (fmpy's extract has neither).
            d = tempfile.mkdtemp(prefix="shockfmu-cosim-")
            self._dirs[key] = d
            try:
                self._unpacked += unpack_fmu(source, d, MAX_UNPACKED_BYTES - self._unpacked)
            except SSPError as exc:
                raise CouplingError(f"cannot unpack the FMU: {exc}") from None
            _drop_shadowing_module(d)
        return d

    def _unzip_kept(self, source):
        """The kept extraction of ``source`` (made now if new); ``None`` beyond the budget."""
        from shockfmu.errors import SSPError
        from shockfmu.ssp._archive import MAX_UNPACKED_BYTES, _checked, _open, unpack_fmu

        key = _file_key(source)
        with _KEPT_LOCK:
            d = _KEPT["dirs"].get(key)
            if d is None:
                try:
                    with _open(source) as zf:
                        total = _checked(zf, str(source))[1]
                except SSPError as exc:
                    raise CouplingError(f"cannot unpack the FMU: {exc}") from None
                if _KEPT["bytes"] + total > MAX_UNPACKED_BYTES:
                    return None
                d = tempfile.mkdtemp(prefix="shockfmu-cosim-", dir=_kept_root())
                try:
                    _KEPT["bytes"] += unpack_fmu(source, d)
                except SSPError as exc:
                    shutil.rmtree(d, ignore_errors=True)
                    raise CouplingError(f"cannot unpack the FMU: {exc}") from None
                _KEPT["dirs"][key] = d
        self._kept[os.path.realpath(source)] = (key, d)
        _drop_shadowing_module(d)
        return d

    def instantiate(self, interface):
        """Create the :class:`FMUInstance` of one component.

        Parameters
        ----------
        interface : UnitInterface
            The component's interface (name, FMU source, variables).

        Returns
        -------
        FMUInstance
            The instance, instantiated and kept in :attr:`instances`.
        """
        inst = FMUInstance(interface, self._unzip(interface.source))
        self.instances[interface.name] = inst
        return inst

    def close(self):
        """Terminate and free every instance, delete the extracted files.

        Never raises: problems are collected in :attr:`shutdown_errors`.
        """
        # fmi2Fatal corrupts every instance of that FMU (FMI 2.0, 2.1.3): none is called again.
        fatal = {i.interface.source for i in self.instances.values() if i.phase == "fatal"}
        for inst in self.instances.values():
            if inst.interface.source in fatal and inst.phase != "freed":
                inst.phase = "fatal"
        for inst in reversed(list(self.instances.values())):
            try:
                inst.terminate()
            except Exception as exc:  # keep going: every instance must be freed
                self.shutdown_errors.append(f"{inst.name}: fmi2Terminate: {exc}")
            try:
                inst.free()
            except Exception as exc:
                self.shutdown_errors.append(f"{inst.name}: fmi2FreeInstance: {exc}")
        roots = [os.path.realpath(d) + os.sep for d in self._dirs.values()]
        for name, mod in list(sys.modules.items()):
            f = getattr(mod, "__file__", None)
            if f and any(os.path.realpath(f).startswith(r) for r in roots):
                del sys.modules[name]
        added = [p for p in sys.path if p not in self._path_before]
        sys.path[:] = [p for p in sys.path if p not in added]
        for d in self._dirs.values():
            shutil.rmtree(d, ignore_errors=True)
        self._dirs.clear()
        # fmi2Fatal leaves that FMU's code in an unknown state: the next pool extracts it anew.
        for source in fatal:
            key, d = self._kept.get(os.path.realpath(source), (None, None))
            with _KEPT_LOCK:
                if key is not None and _KEPT["dirs"].get(key) == d:
                    del _KEPT["dirs"][key]
        self._kept.clear()

    @property
    def all_freed(self):
        """Whether every instance created by the pool has been freed."""
        return all(i.phase in ("freed", "abandoned") for i in self.instances.values())
