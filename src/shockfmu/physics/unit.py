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
    plain lists of floats in declaration order; the FMU layer reads and writes
    them directly (no copies on the hot path), so a unit changes them in place
    and never replaces the lists.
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

import math

INF = math.inf
from dataclasses import dataclass

from shockfmu.errors import ParameterError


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
    """

    name: str
    unit: str
    description: str
    start: float = 0.0
    min: float | None = None
    max: float | None = None
    depends_on: tuple = ()
    strict_min: bool = False
    inf_ok: bool = False  # +inf admissible (an open circuit's resistance)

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


# SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of every unit symbol a
# unit may use; the FMU layer writes them as UnitDefinitions.
UNITS = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "Hz": {"s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
    "ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "V.s/rad": {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad": {"rad": 1},
    "m/rad": {"m": 1, "rad": -1},
    "N.s.ohm/m": {"kg": 2, "m": 2, "s": -4, "A": -2},
}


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
