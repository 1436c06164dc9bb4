"""The contract between a physics core and the FMU layer.

A *unit* is a physics core that knows nothing of FMI. It declares its
variables as :class:`Var` tuples and steps itself over a communication
interval. The FMU layer (:mod:`shockfmu.fmu`) turns the declaration into a
modelDescription and a pythonfmu slave; ``identify`` and the tests call the
same core directly.

Everything here imports only the standard library: this module runs inside
the FMUs.

Protocol of a unit class ``U``:

``U.NAME``
    model identifier stem, e.g. ``"rack_pinion"``.
``U.DESCRIPTION``
    one line for the modelDescription.
``U.PARAMETERS``, ``U.INPUTS``, ``U.OUTPUTS``
    tuples of :class:`Var`. Parameters have causality ``parameter`` and
    variability ``fixed`` (set before initialisation).
``U(**params)``
    builds the core; raises :class:`~shockfmu.errors.ParameterError` naming
    the parameter and value when a value is inadmissible.
``u.inputs`` / ``u.outputs``
    lists of floats in declaration order, owned by the unit for its whole
    life: a unit derives from :class:`PortedUnit`, whose ``inputs`` and
    ``outputs`` are bound once and can never be rebound (assigning to them
    copies the values into the same list). So the FMU layer holds the lists
    themselves (no copies, no look-up on the hot path) without any check.
``U.IN`` / ``U.OUT``
    named positions of the ports, generated from ``INPUTS`` and ``OUTPUTS``
    by :func:`port_index` (``u.outputs[U.OUT.F]``), so an index can never go
    stale when a declaration changes.
``u.evaluate()``
    recompute ``u.outputs`` from the state and the current inputs (the FMU
    layer calls it when an input that an output depends on was set, so a
    declared direct dependency really holds).
``u.check_inputs(t)``
    ``None`` when the current inputs are admissible, else a message naming
    the input, the value and the time.
``u.step(t, h)``
    advances from ``t`` to ``t + h`` with the current inputs, updates
    ``u.outputs``; returns ``None`` on success or a message on numerical
    failure (then the state is unchanged).
``u.get_state()`` / ``u.set_state(s)``
    every internal state as a JSON-serialisable dict; ``set_state`` restores
    exactly, so a master can roll back a step.
"""

import enum
import functools
import math
from dataclasses import dataclass
from operator import attrgetter

from shockfmu.errors import ParameterError
# The SI base-unit exponents of every unit symbol a unit may use: one table, in the bottom
# layer (the FMU layer writes it as UnitDefinitions, the SSP layer as ssc:Units).
from shockfmu.units import UNITS  # noqa: F401  (re-exported)

INF = math.inf


@dataclass(frozen=True)
class Var:
    """One scalar variable of a unit.

    Parameters
    ----------
    name : str
        FMI variable name.
    unit : str
        Unit symbol, one of :data:`UNITS` (``"1"`` for dimensionless).
    description : str
        One sentence for the modelDescription.
    start : float
        Start value (default value of a parameter).
    min, max : float or None
        Admissible range, written to the modelDescription where given.
    depends_on : tuple of str
        For outputs: the inputs it depends on directly (feed-through within a
        step). Outputs that depend only on states leave it empty.
    strict_min : bool
        ``True`` when the value must be strictly greater than ``min``
        (resistances, masses).
    inf_ok : bool
        ``True`` when ``+inf`` is admissible (an open circuit's resistance).
    derivative_of : str or None
        For an input: the input this one is the rate of. The unit ramps that
        input over a step from its value at the start, ``value + rate tau``
        (the quarter car's road); the modelDescription says so with FMI's
        ``derivative`` attribute, and a master then holds the value at the
        step's start and the rate at its mean over the step.
    """

    name: str
    unit: str
    description: str
    start: float = 0.0
    min: float | None = None
    max: float | None = None
    depends_on: tuple = ()
    strict_min: bool = False
    inf_ok: bool = False
    derivative_of: str | None = None

    def check(self, value, where=""):
        """Return ``None`` when ``value`` is admissible, else a message.

        Parameters
        ----------
        value : float
            The value, in the variable's unit [unit of the Var].
        where : str
            Text put after the value in a message (for instance `` at t = 0.1 s``).

        Returns
        -------
        str or None
            ``None`` when admissible, else ``"name = value...: must be ..."``.
        """
        v = value
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            return f"{self.name} = {v!r}{where}: must be a number [{self.unit}]"
        if math.isnan(v) or (math.isinf(v) and not (self.inf_ok and v > 0.0)):
            return f"{self.name} = {v}{where}: must be finite [{self.unit}]"
        if self.min is not None:
            if self.strict_min and not v > self.min:
                return f"{self.name} = {v:g} {self.unit}{where}: must be > {self.min:g}"
            if not self.strict_min and v < self.min:
                return f"{self.name} = {v:g} {self.unit}{where}: must be >= {self.min:g}"
        if self.max is not None and v > self.max:
            return f"{self.name} = {v:g} {self.unit}{where}: must be <= {self.max:g}"
        return None




def check_parameters(spec, values):
    """Validate a parameter dict against its declaration.

    Parameters
    ----------
    spec : tuple of Var
        The unit's ``PARAMETERS``.
    values : dict
        Name to value; names not in ``spec`` are an error.

    Returns
    -------
    dict
        Complete parameter dict (defaults filled in).

    Raises
    ------
    ParameterError
        Naming every inadmissible parameter and its value.
    """
    known = {p.name: p for p in spec}
    problems = [f"unknown parameter {k!r}" for k in values if k not in known]
    out = {}
    for p in spec:
        v = values.get(p.name, p.start)
        if isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        msg = p.check(v)
        if msg:
            problems.append(msg)
        out[p.name] = v
    if problems:
        raise ParameterError("; ".join(problems))
    return out


def check_inputs(spec, values, t):
    """Return ``None`` or a message naming the first inadmissible input.

    The hot path (every input admissible) builds no text: a cheap range test
    per input, the message only for an input that fails it.

    Parameters
    ----------
    spec : sequence of Var
        Declarations of the inputs, in port order.
    values : sequence of float
        The inputs' values, in the declared units [unit of each Var].
    t : float
        Time for the message [s].

    Returns
    -------
    str or None
        ``None`` or the message.
    """
    for var, v in zip(spec, values):
        lo = var.min
        hi = var.max
        if (v == v and (v != INF or var.inf_ok) and v != -INF
                and (lo is None or (v > lo if var.strict_min else v >= lo))
                and (hi is None or v <= hi)):
            continue
        return var.check(v, f" at t = {t:.6g} s") or (
            f"{var.name} = {v!r} at t = {t:.6g} s: inadmissible")
    return None


@functools.lru_cache(maxsize=None)
def _index_enum(name, names):
    return enum.IntEnum(name, [(n, k) for k, n in enumerate(names)])


def port_index(variables, name="Ports"):
    """Named positions of a tuple of :class:`Var`: the one source of port indices.

    Parameters
    ----------
    variables : tuple of Var
        A unit's ``INPUTS`` or ``OUTPUTS`` (or any declaration tuple).
    name : str
        Name of the generated class (shown in its ``repr``).

    Returns
    -------
    enum.IntEnum
        One member per variable, valued its position: ``IX.F == 0``,
        ``IX["F"] == 0``, ``list(IX)`` in declaration order. Equal
        declarations give the same class.

    Raises
    ------
    ParameterError
        When a name is declared twice.

    Examples
    --------
    >>> IX = port_index((Var("x", "m", "extension"), Var("v", "m/s", "rate")), "AbsorberIn")
    >>> IX.v, IX["x"], [m.name for m in IX]
    (<AbsorberIn.v: 1>, <AbsorberIn.x: 0>, ['x', 'v'])
    >>> [0.0, 0.25][IX.v]
    0.25
    """
    names = tuple(v.name for v in variables)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ParameterError(f"{name}: port names declared twice: {twice}")
    return _index_enum(name, names)


def expect_order(index, *names):
    """Check that ``names`` are the first ports of ``index``, in this order.

    For the hot paths that unpack a whole port list (``z_r, dz_r, F =
    self.inputs``) or write it in one slice: called once at import, next to
    that code, it turns a reordered declaration into an error at import
    instead of values silently read or written in the wrong place.

    Parameters
    ----------
    index : enum.IntEnum
        A port index from :func:`port_index` (``U.IN``, ``U.OUT``).
    *names : str
        The port names the code reads or writes by position, from position 0.

    Returns
    -------
    int
        ``len(names)`` (the end of the slice the code may write).

    Raises
    ------
    ParameterError
        Naming the declared order when it differs.

    Examples
    --------
    >>> IX = port_index((Var("x", "m", "extension"), Var("v", "m/s", "rate")), "AbsorberIn")
    >>> expect_order(IX, "x", "v")
    2
    >>> expect_order(IX, "v", "x")
    Traceback (most recent call last):
    ...
    shockfmu.errors.ParameterError: AbsorberIn: the code reads or writes the ports ('v', 'x') by position, but they are declared as ('x', 'v')
    """
    declared = tuple(m.name for m in index)[:len(names)]
    if declared != names:
        raise ParameterError(f"{index.__name__}: the code reads or writes the ports {names} by "
                             f"position, but they are declared as {declared}")
    return len(names)


class _PortNames:
    """Class attribute ``IN``/``OUT``: :func:`port_index` of the class's own declaration."""

    def __init__(self, declaration, suffix):
        self.declaration = declaration
        self.suffix = suffix
        self._cache = {}  # class -> (its declaration tuple, the generated index)

    def __get__(self, obj, cls):
        decl = getattr(cls, self.declaration)
        hit = self._cache.get(cls)
        if hit is None or hit[0] is not decl:  # a new declaration: generate again
            hit = self._cache[cls] = (decl, port_index(decl, cls.__name__ + self.suffix))
        return hit[1]


def _fixed_list(slot, what):
    """Property ``inputs``/``outputs``: a list bound once; assigning copies into it.

    The list lives in the plain attribute ``slot``, set with ``setattr`` (the
    instance's ``__dict__`` is never touched, which would slow every attribute
    of the unit down); the getter is C-level (``operator.attrgetter``).
    """

    def assign(self, values):
        current = getattr(self, slot, None)
        values = list(values)
        if current is None:  # the first binding, in the unit's __init__
            setattr(self, slot, values)
        elif len(values) != len(current):
            raise ParameterError(f"{type(self).__name__}.{what}: {len(values)} values for "
                                 f"{len(current)} ports")
        else:
            current[:] = values

    def refuse(self):
        raise AttributeError(f"{type(self).__name__}.{what}: a unit's port list stays bound")

    return property(attrgetter(slot), assign, refuse,
                    doc=f"The unit's {what} in declaration order (one list for its life).")


class PortedUnit:
    """Base of every unit: fixed port lists and generated port indices.

    ``inputs`` and ``outputs`` are created by the first assignment (in the
    unit's ``__init__``) and never rebound: a later ``u.inputs = values``
    copies ``values`` into the same list (and refuses another length). A
    host may therefore keep the lists themselves. ``IN`` and ``OUT`` are the
    :func:`port_index` of the class's ``INPUTS`` and ``OUTPUTS``.

    Examples
    --------
    >>> class Gain(PortedUnit):
    ...     INPUTS = (Var("u", "1", "input"),)
    ...     OUTPUTS = (Var("y", "1", "output"),)
    ...     def __init__(self):
    ...         self.inputs = [0.0]
    ...         self.outputs = [0.0]
    >>> g = Gain(); held = g.outputs
    >>> g.outputs = [2.0]
    >>> held is g.outputs, held[Gain.OUT.y]
    (True, 2.0)
    """

    INPUTS = ()
    OUTPUTS = ()
    IN = _PortNames("INPUTS", "In")
    OUT = _PortNames("OUTPUTS", "Out")
    inputs = _fixed_list("_port_inputs", "inputs")
    outputs = _fixed_list("_port_outputs", "outputs")
