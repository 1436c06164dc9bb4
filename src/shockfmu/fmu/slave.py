"""The generic pythonfmu slave: any unit of :mod:`shockfmu.physics.unit` as an FMI 2.0 co-simulation slave.

This module is bundled into every FMU (under the FMU's own package name, see
:mod:`shockfmu.fmu.build`), so it imports only the standard library,
pythonfmu and ``shockfmu.errors``, and holds no module-level mutable state:
pythonfmu runs every FMU of a process in one interpreter.

A generated slave script subclasses :class:`UnitSlave` and names its unit::

    from shockfmu_rt_1f0c9a2e.fmu.slave import UnitSlave as Fmi2Slave
    from shockfmu_rt_1f0c9a2e.physics.viscous import ViscousAbsorber


    class ShockfmuViscous(Fmi2Slave):
        UNIT = ViscousAbsorber

(pythonfmu's loader finds the class by the text ``class <Name>(Fmi2Slave):``,
hence the alias.)

Variables and value references
------------------------------
Value references are the positions in :func:`layout`: Real parameters,
Integer parameters, String parameters, inputs, outputs, each in declaration
order. The modelDescription is written from the same :func:`layout`.

Lifecycle and errors
--------------------
pythonfmu turns any Python exception into ``fmi2Fatal`` and a ``do_step``
that returns ``False`` into ``fmi2Discard``; every other call returns
``fmi2OK`` whatever the slave does. So nothing here raises into the host,
and every refusal is logged with status Error (a front that forwards the
calls can return the worst status logged during a call):

* an input set to NaN, an infinity or a value outside its declared
  ``min``/``max`` is refused and keeps its previous value, so the
  feed-through outputs read next are never computed from it; the next
  ``do_step`` is refused (fmi2Discard, naming it) unless the input is set
  again to a valid value;
* a fixed parameter set after initialisation to a new value is refused; the
  instance goes on with the value it was initialised with;
* the core is rebuilt from the parameters at ``exit_initialization_mode``; a
  :class:`~shockfmu.errors.ParameterError` (or any other failure) is logged
  with status Error and every later ``do_step`` returns ``fmi2Discard`` with
  the same message: the instance must be reset or freed;
* ``do_step`` refuses a current time that is not where the last step ended
  (within :data:`TIME_TOL`), checks the inputs (``core.check_inputs``) and
  refuses the step with ``fmi2Discard`` and a log message naming the input,
  its value and the time; the state is unchanged, so the master may correct
  the input and repeat the step. A numerical failure or a step beyond the
  unit's work bound reported by ``core.step`` is handled the same way.

Feed-through
------------
Setting an input marks the outputs stale; the next ``get_real`` of an output
that declares ``depends_on`` calls ``core.evaluate()`` first, so the value
reflects the input just set (what the declared dependency promises). After
``do_step(t, h)`` the outputs are those at ``t + h``.

FMU state
---------
``_get_fmu_state`` saves the core's full state (``core.get_state()``), all
parameter and input values, the outputs and the slave's bookkeeping, as
plain JSON data (so ``canSerializeFMUstate`` works with pythonfmu's JSON
serialisation); ``_set_fmu_state`` restores it exactly.
"""

import json
import math
import sys
from functools import partial
from typing import NamedTuple

from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.fmi2slave import Fmi2Slave
from pythonfmu.variables import Integer, Real, String

from shockfmu.errors import ParameterError

#: Version of the FMU state dictionary written by :meth:`UnitSlave._get_fmu_state`.
STATE_FORMAT = 1
#: ``do_step``'s current time must be the unit's time to this (relative, floor 1 s).
TIME_TOL = 1e-9


class Variable(NamedTuple):
    """One FMI variable of a unit, in value-reference order (see :func:`layout`)."""

    vr: int
    kind: str  # "parameter", "input" or "output"
    type: str  # "Real", "Integer" or "String"
    name: str
    description: str
    unit: str | None
    start: object
    min: object
    max: object
    depends_on: tuple
    index: int  # position in its list (core.inputs, core.outputs or the parameter list)
    derivative_of: str | None = None  # an input's Var.derivative_of


def string_parameters(unit):
    """``(name, description, start)`` of the unit's ``STRING_PARAMETERS``.

    Each entry of ``STRING_PARAMETERS`` is ``(name, description)`` or
    ``(name, description, start)``; the start defaults to ``""``.

    Parameters
    ----------
    unit : type
        A unit class of ``shockfmu.physics`` or ``quarter_car``.

    Returns
    -------
    tuple of (str, str, str)
        ``(name, description, start)`` of each string parameter, in declaration order.
    """
    out = []
    for entry in getattr(unit, "STRING_PARAMETERS", ()):
        name, description = entry[0], entry[1]
        start = entry[2] if len(entry) > 2 else ""
        out.append((name, description, str(start)))
    return tuple(out)


def integer_parameters(unit):
    """``(name, description, start, min, max)`` of the unit's ``INTEGER_PARAMETERS``.

    A tuple entry of ``INTEGER_PARAMETERS``, ``(name, description, start)``
    optionally followed by ``min`` and ``max`` (``None`` for no bound), declares
    an FMI Integer parameter passed to the constructor as ``int``. A plain
    string entry only marks a Real parameter of ``PARAMETERS`` as
    integer-valued (the unit checks it); it stays a Real and is skipped here.

    Parameters
    ----------
    unit : type
        A unit class of ``shockfmu.physics`` or ``quarter_car``.

    Returns
    -------
    tuple of (str, str, int, int or None, int or None)
        ``(name, description, start, min, max)`` of each Integer parameter.
    """
    out = []
    for entry in getattr(unit, "INTEGER_PARAMETERS", ()):
        if isinstance(entry, str):
            continue
        name, description, start = entry[0], entry[1], int(entry[2])
        lo = entry[3] if len(entry) > 3 else None
        hi = entry[4] if len(entry) > 4 else None
        out.append((name, description, start, lo, hi))
    return tuple(out)


def layout(unit):
    """Every FMI variable of ``unit`` as :class:`Variable`, in value-reference order.

    Parameters
    ----------
    unit : type
        A unit class of ``shockfmu.physics`` or ``quarter_car``.

    Returns
    -------
    list of Variable
        Parameters (Real, Integer, String), inputs, outputs and locals; the position in
        the list is the value reference.
    """
    rows = []

    def add(kind, typ, name, description, unit_symbol, start, lo, hi, depends_on, index,
            derivative_of=None):
        rows.append(Variable(len(rows), kind, typ, name, description, unit_symbol, start,
                             lo, hi, tuple(depends_on), index, derivative_of))

    for k, p in enumerate(unit.PARAMETERS):
        add("parameter", "Real", p.name, p.description, p.unit, p.start, p.min, p.max, (), k)
    for k, (name, description, start, lo, hi) in enumerate(integer_parameters(unit)):
        add("parameter", "Integer", name, description, None, start, lo, hi, (), k)
    for k, (name, description, start) in enumerate(string_parameters(unit)):
        add("parameter", "String", name, description, None, start, None, None, (), k)
    for k, v in enumerate(unit.INPUTS):
        add("input", "Real", v.name, v.description, v.unit, v.start, v.min, v.max, (), k,
            getattr(v, "derivative_of", None))
    for k, v in enumerate(unit.OUTPUTS):
        add("output", "Real", v.name, v.description, v.unit, None, v.min, v.max,
            v.depends_on, k, getattr(v, "derivative_of", None))
    return tuple(rows)


_SCALARS = frozenset((float, int, str, bool, type(None)))


def _copy(obj):
    """Deep copy of JSON-like data (dict, list, tuple, scalars), faster than ``copy.deepcopy``."""
    t = type(obj)
    if t is dict:
        return {k: v if type(v) in _SCALARS else _copy(v) for k, v in obj.items()}
    if t is list:
        return [v if type(v) in _SCALARS else _copy(v) for v in obj]
    if t is tuple:
        return tuple(v if type(v) in _SCALARS else _copy(v) for v in obj)
    return obj


def _same(a, b):
    """Equality that treats NaN as equal to NaN (a re-set parameter is not a change)."""
    return a == b or (isinstance(a, float) and isinstance(b, float)
                      and math.isnan(a) and math.isnan(b))


def _dedupe_sys_path(entry):
    """Keep one copy of ``entry`` in ``sys.path`` (pythonfmu prepends it per instance)."""
    if entry and sys.path.count(entry) > 1:
        first = sys.path.index(entry)
        sys.path[:] = [p for i, p in enumerate(sys.path) if p != entry or i == first]


def _hold_module_globals(namespace):
    """Decorator of the generated slave class: one class per module, its globals held.

    pythonfmu 0.7's ``fmi2Instantiate`` imports the slave script module, runs
    the script again with the module's dict as globals and a fresh dict as
    locals, takes the class of the module (not the new one) and then releases
    one reference to the module's dict that it never took: without one more
    reference the dict is freed after the first instance and the next
    ``fmi2Instantiate`` crashes the process. It also keeps, for good, a list
    of the ``__mro__`` of every class it finds in those locals, so a class
    defined anew at each instantiation (about 2.5 KB) was never freed.

    When the script runs again (its class name is already in ``namespace``),
    the decorator takes exactly that one reference, through the C API so that
    nothing grows per instance, and gives back the module's class: the new one
    is garbage at once and the locals hold only the class pythonfmu uses.

    Parameters
    ----------
    namespace : dict
        The globals of the slave script module (``globals()``).

    Returns
    -------
    callable
        Class decorator: the module's class when there is one, else the
        decorated class (the import that defines it).
    """
    import ctypes

    def one_class(cls):
        existing = namespace.get(cls.__name__)
        if existing is None:
            return cls
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))
        return existing

    return one_class


def _fixed_ports(unit):
    """Whether ``unit`` binds its ``inputs`` and ``outputs`` once (a setter copies in place).

    The protocol of :mod:`shockfmu.physics.unit`: both are data descriptors
    (``PortedUnit``'s properties), so a unit cannot replace the lists the slave holds.
    """
    for name in ("inputs", "outputs"):
        for klass in unit.__mro__:
            if name in vars(klass):
                if not hasattr(type(vars(klass)[name]), "__set__"):
                    return False
                break
        else:
            return False
    return True


class UnitSlave(Fmi2Slave):
    """pythonfmu slave of the unit class ``UNIT`` (set by the generated subclass).

    See the module docstring for the lifecycle, the error statuses and the
    FMU state.
    """

    #: The unit class (protocol of :mod:`shockfmu.physics.unit`).
    UNIT = None
    author = "shockfmu"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        unit = type(self).UNIT
        self.description = unit.DESCRIPTION
        self._name = unit.NAME
        self._layout = rows = layout(unit)
        self._rpar = [r.start for r in rows if r.kind == "parameter" and r.type == "Real"]
        self._ipar = [r.start for r in rows if r.kind == "parameter" and r.type == "Integer"]
        self._spar = [r.start for r in rows if r.kind == "parameter" and r.type == "String"]
        self._feeds = [r.kind == "output" and bool(r.depends_on) for r in rows]
        self._initialized = False
        # A pending problem refuses every do_step; cleared by a successful initialisation.
        self._problem = f"{self._name}: do_step called before exit_initialization_mode"
        self._stale = 0  # 0 outputs current, 1 an input changed, 2 a parameter changed
        self._core = None
        self._evaluate_fn = None
        self._inputs = [v.start for v in unit.INPUTS]
        self._outputs = [0.0] * len(unit.OUTPUTS)
        for row in rows:
            self.register_variable(self._fmi_variable(row), nested=False)
        # A core with the default parameters gives outputs before initialisation;
        # a unit whose defaults cannot be built gets one at exit_initialization_mode.
        self._build_core()
        self._bind()
        inf = math.inf
        # Admissible values per value reference: inputs within their declared range and
        # finite; everything else passes to its own setter.
        self._lo = [(-inf if r.min is None else float(r.min)) if r.kind == "input" else -inf
                    for r in rows]
        self._hi = [(inf if r.max is None else float(r.max)) if r.kind == "input" else inf
                    for r in rows]
        self._strict = [r.kind == "input" and bool(getattr(unit.INPUTS[r.index], "strict_min",
                                                             False)) and r.min is not None
                        for r in rows]
        for vr, r in enumerate(rows):
            if self._strict[vr]:  # min itself is excluded
                self._lo[vr] = math.nextafter(self._lo[vr], inf)
            if r.kind == "input":  # an infinite value is refused too
                self._lo[vr] = max(self._lo[vr], -sys.float_info.max)
                self._hi[vr] = min(self._hi[vr], sys.float_info.max)
            else:  # NaN must reach the parameter setter: any float passes
                self._lo[vr], self._hi[vr] = -inf, inf
        self._start_time = 0.0
        self._time = None  # communication point the next do_step must start from
        self._refused = {}  # value reference -> message: inputs refused since their last valid set
        _dedupe_sys_path(self.resources)

    # --- variables ------------------------------------------------------------
    def _fmi_variable(self, row):
        k = row.index
        if row.kind == "parameter":
            store, setter = {
                "Real": (self._rpar, self._set_rpar),
                "Integer": (self._ipar, self._set_ipar),
                "String": (self._spar, self._set_spar),
            }[row.type]
            cls = {"Real": Real, "Integer": Integer, "String": String}[row.type]
            return cls(row.name, causality=Fmi2Causality.parameter,
                       variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                       description=row.description,
                       getter=partial(store.__getitem__, k), setter=partial(setter, row.vr))
        if row.kind == "input":
            return Real(row.name, causality=Fmi2Causality.input,
                        variability=Fmi2Variability.continuous, description=row.description,
                        getter=lambda: self._inputs[k],
                        setter=lambda value: self._inputs.__setitem__(k, value))
        return Real(row.name, causality=Fmi2Causality.output,
                    variability=Fmi2Variability.continuous, initial=Fmi2Initial.calculated,
                    description=row.description, getter=lambda: self._outputs[k],
                    setter=partial(self._set_output, row.vr))

    def _bind(self):
        """Rebuild the value-reference tables of the hot path (after a new core)."""
        n = len(self._layout)
        rget = [partial(self._bad_get, vr) for vr in range(n)]
        rset = [partial(self._bad_set, vr) for vr in range(n)]
        ins, outs = self._inputs, self._outputs
        for row in self._layout:
            if row.type != "Real":
                continue
            vr, k = row.vr, row.index
            if row.kind == "parameter":
                rget[vr] = partial(self._rpar.__getitem__, k)
                rset[vr] = partial(self._set_rpar, vr)
            elif row.kind == "input":
                rget[vr] = partial(ins.__getitem__, k)
                rset[vr] = partial(ins.__setitem__, k)
            else:
                rget[vr] = partial(outs.__getitem__, k)
                rset[vr] = partial(self._set_output, vr)
        self._rget = rget
        self._rset = rset

    # get_real/set_real are the hot path: one table look-up and one C-level
    # call per variable, no per-call allocation beyond the returned list.
    def get_real(self, vrs):
        """Values of Real variables (``fmi2GetReal``).

        Parameters
        ----------
        vrs : list of int
            Value references.

        Returns
        -------
        list of float
            The values, each in its variable's declared unit [as declared].
        """
        if self._stale:
            self._refresh(vrs)
        g = self._rget
        if len(vrs) == 1:
            return [g[vrs[0]]()]
        return [g[vr]() for vr in vrs]

    def set_real(self, vrs, values):
        """Set Real variables (``fmi2SetReal``); a value outside its range is refused.

        A refused value is logged with its name and value, and the next step fails.

        Parameters
        ----------
        vrs : list of int
            Value references.
        values : list of float
            The values, each in its variable's declared unit [as declared].
        """
        s = self._rset
        lo, hi = self._lo, self._hi
        refused = self._refused
        if len(vrs) == 1:
            vr, value = vrs[0], values[0]
            if lo[vr] <= value <= hi[vr]:  # False for NaN
                s[vr](value)
                if refused:
                    refused.pop(vr, None)
            else:
                self._refuse(vr, value)
        else:
            for vr, value in zip(vrs, values):
                if lo[vr] <= value <= hi[vr]:
                    s[vr](value)
                    if refused:
                        refused.pop(vr, None)
                else:
                    self._refuse(vr, value)
        if not self._stale:
            self._stale = 1

    def _refuse(self, vr, value):
        """Refuse an input value outside its declared range (or not finite): keep the old one."""
        row = self._layout[vr]
        if row.kind != "input":  # parameters and outputs have their own setter messages
            self._rset[vr](value)
            return
        k = row.index
        bounds = []
        if row.min is not None:
            bounds.append(f"{'>' if self._strict[vr] else '>='} {row.min!r}")
        if row.max is not None:
            bounds.append(f"<= {row.max!r}")
        rule = "a finite number" + (" " + " and ".join(bounds) if bounds else "")
        msg = f"{row.name} = {value!r}: must be {rule}; refused, {row.name} stays " \
              f"{self._inputs[k]!r}"
        self.log(msg, Fmi2Status.error)
        # pythonfmu returns fmi2OK from the setter: the next do_step is refused with the
        # message, so that a host learns of it, unless the input is set again validly.
        self._refused[vr] = f"{self._name}: {msg} (set at t = {self._time!r} s)"

    def _refresh(self, vrs):
        """Bring the outputs up to date before they are read (lazy feed-through)."""
        if self._stale == 2:
            if not self._initialized and self._build_core() is not None:
                self._stale = 0  # keep the last core; exit_initialization_mode reports it
                return
        elif not any(self._feeds[vr] for vr in vrs):
            return
        self._evaluate()
        self._stale = 0

    def _evaluate(self):
        if self._evaluate_fn is None:
            return
        try:
            self._evaluate_fn()
        except Exception as exc:  # a core bug must not become fmi2Fatal
            self.log(f"{self._name}: outputs not updated: {type(exc).__name__}: {exc}",
                     Fmi2Status.warning)

    def _set_parameter(self, store, vr, value):
        row = self._layout[vr]
        k = row.index
        if self._initialized:
            if _same(value, store[k]):
                return
            # Refused; the instance goes on with the value it was initialised with.
            self.log(f"{row.name} = {value!r}: a fixed parameter cannot be changed after "
                     f"initialisation; refused, it stays {store[k]!r}", Fmi2Status.error)
            return
        store[k] = value
        self._stale = 2

    def _set_rpar(self, vr, value):
        self._set_parameter(self._rpar, vr, value)

    def _set_ipar(self, vr, value):
        self._set_parameter(self._ipar, vr, int(value))

    def _set_spar(self, vr, value):
        self._set_parameter(self._spar, vr, str(value))

    def _set_output(self, vr, value):
        self.log(f"{self._layout[vr].name} is an output and cannot be set (value {value!r} "
                 "ignored)", Fmi2Status.error)

    def _bad_get(self, vr):
        self.log(f"value reference {vr} ({self._layout[vr].name}) is not a Real",
                 Fmi2Status.error)
        return math.nan

    def _bad_set(self, vr, value):
        self.log(f"value reference {vr} ({self._layout[vr].name}) is not a Real "
                 f"(value {value!r} ignored)", Fmi2Status.error)

    # --- core -----------------------------------------------------------------
    def _parameters(self):
        names = [r.name for r in self._layout if r.kind == "parameter"]
        return dict(zip(names, self._rpar + self._ipar + self._spar))

    def _build_core(self):
        """Build the core from the current parameters; ``None`` or the error message."""
        try:
            core = type(self).UNIT(**self._parameters())
        except ParameterError as exc:
            return f"{self._name}: {exc}"
        except Exception as exc:
            return f"{self._name}: cannot be built with these parameters: {type(exc).__name__}: {exc}"
        if not _fixed_ports(type(core)):
            return (f"{self._name}: the unit's inputs and outputs must be fixed lists "
                    "(derive the unit from shockfmu.physics.unit.PortedUnit)")
        core.inputs = self._inputs  # keep the inputs set so far (copied into the core's list)
        self._attach(core)
        return None

    def _attach(self, core):
        # The core's port lists are bound once for its life (PortedUnit), so the hot-path
        # tables may hold them: every write of the core is seen, none can be missed.
        self._core = core
        self._inputs = core.inputs
        self._outputs = core.outputs
        self._evaluate_fn = getattr(core, "evaluate", None)
        self._bind()

    # --- lifecycle ------------------------------------------------------------
    def setup_experiment(self, start_time=0.0, stop_time=None, tolerance=None):
        """Keep the start time (``fmi2SetupExperiment``).

        Parameters
        ----------
        start_time : float
            Start time of the simulation [s].
        stop_time : float or None
            Stop time [s]; not used (the unit has no end).
        tolerance : float or None
            Tolerance [-]; not used (fixed step).
        """
        self._start_time = float(start_time)

    def enter_initialization_mode(self, *args):
        """Enter initialisation mode (``fmi2EnterInitializationMode``); nothing to do.

        Parameters
        ----------
        *args : tuple
            Whatever pythonfmu passes; not used.
        """
        pass

    def exit_initialization_mode(self, *args):
        """Build the core from the parameters and evaluate its outputs at the start time.

        Refused parameters are logged as an error naming them (the front returns
        ``fmi2Error``) and every later step fails.

        Parameters
        ----------
        *args : tuple
            Whatever pythonfmu passes; not used.
        """
        msg = self._build_core()
        self._initialized = True
        self._problem = msg
        self._time = self._start_time
        if msg is None:
            self._evaluate()
            self._stale = 0
        else:
            self.log(msg, Fmi2Status.error)

    def do_step(self, current_time, step_size):
        """``fmi2DoStep``: step the core; ``False`` (fmi2Discard) with a log message when refused.

        Parameters
        ----------
        current_time : float
            Communication point the step starts from; must be where the last step ended [s].
        step_size : float
            Communication step size [s].

        Returns
        -------
        bool
            ``True`` when the step was taken.
        """
        if self._problem is not None:
            self.log(self._problem, Fmi2Status.error)
            return False
        if self._refused:
            for msg in self._refused.values():
                self.log(msg, Fmi2Status.discard)
            return False
        t = self._time
        if not abs(current_time - t) <= TIME_TOL * max(1.0, abs(t)):
            self.log(f"{self._name}: do_step at t = {current_time!r} s, but the unit is at "
                     f"t = {t!r} s: a step starts where the last one ended (go back with "
                     "fmi2SetFMUstate)", Fmi2Status.error)
            return False
        core = self._core
        status = Fmi2Status.discard  # an input the master may correct
        try:
            msg = core.check_inputs(current_time)
            if msg is None:
                status = Fmi2Status.error  # the unit cannot take this step
                if step_size > 0.0:
                    msg = core.step(current_time, step_size)
                else:
                    msg = (f"step size h = {step_size!r} s at t = {current_time:.6g} s: "
                           "must be > 0")
        except Exception as exc:  # a core bug: the state may be inconsistent now
            self._problem = (f"{self._name}: {type(exc).__name__} in step at "
                             f"t = {current_time:.6g} s: {exc}")
            self.log(self._problem, Fmi2Status.error)
            return False
        if msg is None:
            self._stale = 0
            self._time = current_time + step_size
            pending = getattr(core, "warnings", None)  # e.g. generator ratings exceeded
            while pending:
                self.log(pending.pop(0), Fmi2Status.warning)
            return True
        self.log(msg, status)
        return False

    def terminate(self):
        """End the simulation (``fmi2Terminate``); the core holds nothing to release."""

    # --- FMU state ------------------------------------------------------------
    def _get_fmu_state(self):
        core = self._core
        state = {
            "format": STATE_FORMAT,
            "unit": self._name,
            "core": None,
            "real_parameters": list(self._rpar),
            "integer_parameters": list(self._ipar),
            "string_parameters": list(self._spar),
            "inputs": list(self._inputs),
            "outputs": list(self._outputs),
            "initialized": self._initialized,
            "stale": self._stale,
            "problem": self._problem,
            "time": self._time,
            "refused": [[vr, msg] for vr, msg in self._refused.items()],
        }
        if core is not None:
            try:
                state["core"] = _copy(core.get_state())
            except Exception as exc:
                msg = f"{self._name}: cannot save the state: {type(exc).__name__}: {exc}"
                self.log(msg, Fmi2Status.error)
                state["problem"] = msg
        return state

    def _set_fmu_state(self, state):
        try:
            if state.get("unit") != self._name or state.get("format") != STATE_FORMAT:
                raise ValueError(f"not a state of unit {self._name!r} "
                                 f"(unit {state.get('unit')!r}, format {state.get('format')!r})")
            params = (state["real_parameters"], state["integer_parameters"],
                      state["string_parameters"])
            changed = params != (self._rpar, self._ipar, self._spar)
            self._rpar[:], self._ipar[:], self._spar[:] = params
            if changed or self._core is None:
                msg = self._build_core()
                if msg is not None:
                    raise ValueError(msg)
            if state["core"] is not None:
                self._core.set_state(_copy(state["core"]))
            self._inputs[:] = state["inputs"]
            self._outputs[:] = state["outputs"]
            self._initialized = state["initialized"]
            self._stale = state["stale"]
            self._problem = state["problem"]
            self._time = state.get("time", self._time)
            self._refused = {int(vr): msg for vr, msg in state.get("refused", ())}
        except Exception as exc:
            self._problem = f"{self._name}: cannot restore the FMU state: {type(exc).__name__}: {exc}"
            self.log(self._problem, Fmi2Status.error)

    @staticmethod
    def _fmu_state_to_bytes(state):
        return json.dumps(state, separators=(",", ":")).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state):
        return json.loads(state.decode("utf-8"))
