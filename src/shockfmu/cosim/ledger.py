"""Energy ledger of the absorbers and of the coupling (the power bonds).

Symbols
-------
F, v : absorber force [N] and rate of extension [m/s] (port contract:
    ``F v > 0`` is power into the absorber)
v_used : the velocity the absorber held over a step (its input)
F_used : the force the vehicle held over a step (its input)
E_mech, E_harvested, E_loss : the absorber's own cumulative energies [J]

Power bonds
-----------
A *bond* is an absorber component (input ``v``, output ``F``) whose ``v``
comes from a vehicle unit that also receives its ``F``.  Over each macro
step of length ``h`` the ledger books

* the energy the **absorber side** sees, ``int F v_used dt ~ F(t+h) v_used h``
  (``F`` read after the step, with ``v_used`` held: exact for an absorber
  without internal dynamics);
* the energy the **vehicle side** sees, ``int F_used v dt = F_used (x(t+h) -
  x(t))`` when the vehicle's ``x`` also drives the absorber (``x`` and ``v``
  are extension and its rate, port contract), else ``F_used h (v(t) +
  v(t+h)) / 2``;
* their difference, the **interface energy residual** of the step (the
  ECCO residual of Sadjina et al., "Energy-conservation-based co-simulation",
  2017).  It vanishes as the step goes to zero and measures the energy the
  coupling creates or destroys; the adaptive master can control it.

Closure per absorber::

    E_mech = E_harvested + E_loss + dE_stored          (the absorber's outputs)
    int F v_used dt ~ E_mech                            (coupling vs the absorber)
    int F_used v dt = energy the vehicle gave up        (vehicle side)

``dE_stored`` (kinetic, magnetic, elastic energy inside the absorber) is not
an output of the port contract, so it is reported as
``E_mech - E_harvested - E_loss``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["EnergyLedger", "LedgerReport", "PowerBond", "find_bonds"]


@dataclass(frozen=True)
class PowerBond:
    """A force-velocity bond between an absorber and a vehicle unit.

    Attributes
    ----------
    absorber, vehicle : str
        Component names.
    vehicle_force : str
        The vehicle input that receives the absorber's ``F``.
    vehicle_velocity : str
        The vehicle output that drives the absorber's ``v``.
    vehicle_position : str or None
        The vehicle output that drives the absorber's ``x`` (same factor as
        the velocity connection), used to integrate ``v`` exactly.
    """

    absorber: str
    vehicle: str
    vehicle_force: str
    vehicle_velocity: str
    vehicle_position: str | None = None


def find_bonds(system, interfaces):
    """Find the power bonds of a system.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        The system (components and connections).
    interfaces : dict
        Component name -> :class:`~shockfmu.cosim.graph.UnitInterface`.

    Returns
    -------
    list of PowerBond
        One per absorber component (input ``v``, output ``F``) whose ``v`` is
        driven by a unit that receives its ``F``.
    """
    bonds = []
    conns = system.connections
    for comp in system.components:
        iface = interfaces[comp.name]
        if "v" not in iface.inputs or "F" not in iface.outputs:
            continue
        into_v = [c for c in conns if c.end_element == comp.name and c.end_connector == "v"]
        if not into_v:
            continue
        cv = into_v[0]
        vehicle = cv.start_element
        out_f = [c for c in conns if c.start_element == comp.name and c.start_connector == "F"
                 and c.end_element == vehicle]
        if not out_f:
            continue
        cx = [c for c in conns if c.end_element == comp.name and c.end_connector == "x"
              and c.start_element == vehicle and c.factor == cv.factor]
        bonds.append(PowerBond(comp.name, vehicle, out_f[0].end_connector, cv.start_connector,
                               cx[0].start_connector if cx else None))
    return bonds


def _bond_energies(h, v_used, F_end, F_used, v0, v1, x0, x1, has_position):
    """The energy one macro step books on each side of a bond (scalars or arrays of steps).

    Absorber side ``F_end v_used h`` (its force after the step times the velocity
    it held); vehicle side ``F_used (x1 - x0)``, or ``F_used (v0 + v1) h / 2``
    without a position output.

    Parameters
    ----------
    h : float
        The step [s].
    v_used, F_end : float or ndarray
        Velocity the absorber held [m/s] and its force after the step [N].
    F_used : float or ndarray
        Force the vehicle held [N].
    v0, v1, x0, x1 : float or ndarray
        The vehicle's velocity [m/s] and position [m] before and after.
    has_position : bool
        Whether ``x0``, ``x1`` are outputs of the vehicle.

    Returns
    -------
    tuple
        ``(dE_absorber, dE_vehicle)`` [J].
    """
    de_a = F_end * v_used * h
    de_v = F_used * (x1 - x0) if has_position else F_used * 0.5 * (v0 + v1) * h
    return de_a, de_v


def _running_sum(total, terms):
    """``total`` plus ``terms`` added one after the other (as repeated ``+=`` adds them).

    Parameters
    ----------
    total : float
        The sum so far [J].
    terms : numpy.ndarray
        What to add [J].

    Returns
    -------
    float
        The new sum [J].
    """
    return float(np.cumsum(np.concatenate(([total], terms)))[-1])


class EnergyLedger:
    """Accumulates the bond energies during a run (used by the master).

    Parameters
    ----------
    bonds : list of PowerBond
    units : dict
        Component name -> the master's compiled unit (input/output arrays and
        the values held over the last step).
    index : dict
        ``(component, output)`` -> position in the master's output buffer.
    """

    def __init__(self, bonds, units, index):
        self.bonds = list(bonds)
        self._b = []
        for b in self.bonds:
            au, vu = units[b.absorber], units[b.vehicle]
            self._b.append((
                au, au.in_names.index("v"), au.out_names.index("F"),
                vu, vu.in_names.index(b.vehicle_force),
                index[(b.vehicle, b.vehicle_velocity)],
                index[(b.vehicle, b.vehicle_position)] if b.vehicle_position else None,
            ))
        self._big = None  # the master's output buffer, given to start()
        n = len(self.bonds)
        self.E_abs = [0.0] * n
        self.E_veh = [0.0] * n
        self.R_abs = [0.0] * n
        self._prev = [(0.0, 0.0)] * n

    def start(self, big):
        """Remember the coupled values at the start time (``big``: output buffer).

        Parameters
        ----------
        big : ctypes array of c_double
            The master's buffer of all outputs [declared unit of each output].
        """
        self._big = big
        self._prev = [(big[Jv], big[Jx] if Jx is not None else 0.0)
                      for _au, _iv, _iF, _vu, _iFv, Jv, Jx in self._b]

    def step(self, h):
        """Book one macro step of length ``h``; returns ``[(dE_absorber, dE_vehicle)]``.

        Parameters
        ----------
        h : float
            The step just taken [s].

        Returns
        -------
        list of tuple of float
            Per bond the energy the step booked on the absorber and on the vehicle side [J].
        """
        big = self._big
        out = []
        for k, (au, iv, iF, vu, iFv, Jv, Jx) in enumerate(self._b):
            v0, x0 = self._prev[k]
            v1 = big[Jv]
            x1 = big[Jx] if Jx is not None else 0.0
            de_a, de_v = _bond_energies(h, au.step_in[iv], au.step_out[iF], vu.step_in[iFv],
                                        v0, v1, x0, x1, Jx is not None)
            self.E_abs[k] += de_a
            self.E_veh[k] += de_v
            self.R_abs[k] += abs(de_a - de_v)
            self._prev[k] = (v1, x1)
            out.append((de_a, de_v))
        return out

    def step_many(self, h, held, after):
        """Book ``n`` macro steps of length ``h`` at once (the kernel's batches).

        The same sums as ``n`` calls of :meth:`step`, added in the same order.

        Parameters
        ----------
        h : float
            The step [s].
        held : dict
            Unit name -> ``(inputs, outputs)``: arrays ``(n, n_in)`` of the
            inputs held over each step and ``(n, n_out)`` of the outputs right
            after it (:meth:`shockfmu.cosim.schemes.kernel.KernelSteps.held_values`)
            [declared units].
        after : numpy.ndarray
            ``(n, len(buffer))``: the output buffer after each step [output units].
        """
        for k, (au, iv, iF, vu, iFv, Jv, Jx) in enumerate(self._b):
            v0, x0 = self._prev[k]
            v1 = after[:, Jv]
            x1 = after[:, Jx] if Jx is not None else np.zeros(len(after))
            de_a, de_v = _bond_energies(
                h, held[au.name][0][:, iv], held[au.name][1][:, iF], held[vu.name][0][:, iFv],
                np.concatenate(([v0], v1[:-1])), v1, np.concatenate(([x0], x1[:-1])), x1,
                Jx is not None)
            self.E_abs[k] = _running_sum(self.E_abs[k], de_a)
            self.E_veh[k] = _running_sum(self.E_veh[k], de_v)
            self.R_abs[k] = _running_sum(self.R_abs[k], np.abs(de_a - de_v))
            self._prev[k] = (float(v1[-1]), float(x1[-1]))

    def snapshot(self):
        """The accumulated values (for rollback).

        Returns
        -------
        tuple of list
            Copies of the accumulated energies [J] and of the last coupled values.
        """
        return (list(self.E_abs), list(self.E_veh), list(self.R_abs), list(self._prev))

    def restore(self, snap):
        """Return to a :meth:`snapshot`.

        Parameters
        ----------
        snap : tuple of list
            A value of :meth:`snapshot`.
        """
        self.E_abs, self.E_veh, self.R_abs, self._prev = (list(x) for x in snap)

    def report(self, values):
        """The :class:`LedgerReport` of the run.

        Parameters
        ----------
        values : dict of str to ndarray
            ``"component.variable"`` -> recorded values from start to end [declared units]
            (the first and the last are used).

        Returns
        -------
        LedgerReport
            One :class:`BondEnergy` per bond.
        """
        entries = []

        def delta(name):
            a = values.get(name)
            return float(a[-1] - a[0]) if a is not None and len(a) else None

        for k, b in enumerate(self.bonds):
            e_mech = delta(f"{b.absorber}.E_mech")
            e_harv = delta(f"{b.absorber}.E_harvested")
            e_loss = delta(f"{b.absorber}.E_loss")
            stored = (e_mech - e_harv - e_loss) if None not in (e_mech, e_harv, e_loss) else None
            entries.append(BondEnergy(
                absorber=b.absorber, vehicle=b.vehicle, E_mech=e_mech,
                E_coupling=self.E_abs[k], E_vehicle=self.E_veh[k], E_harvested=e_harv,
                E_loss=e_loss, E_stored=stored,
                interface_residual=self.E_abs[k] - self.E_veh[k],
                interface_residual_abs=self.R_abs[k]))
        return LedgerReport(entries)


@dataclass
class BondEnergy:
    """Energies of one absorber over a run [J] (see the module docstring)."""

    absorber: str
    vehicle: str
    E_mech: float | None  # from the absorber's E_mech output
    E_coupling: float  # int F v_used dt, absorber side of the bond
    E_vehicle: float  # int F_used v dt, vehicle side of the bond
    E_harvested: float | None
    E_loss: float | None
    E_stored: float | None  # E_mech - E_harvested - E_loss
    interface_residual: float  # E_coupling - E_vehicle
    interface_residual_abs: float  # sum over steps of |residual|

    @property
    def closure(self):
        """``E_coupling - (E_harvested + E_loss + E_stored)``: the coupling vs the absorber."""
        if self.E_mech is None:
            return None
        return self.E_coupling - self.E_mech


@dataclass
class LedgerReport:
    """Per-absorber :class:`BondEnergy` entries and their totals."""

    entries: list = field(default_factory=list)

    def total(self, attr):
        """Sum of ``attr`` over the absorbers (``None`` if any is unknown).

        Parameters
        ----------
        attr : str
            A field of :class:`BondEnergy` (``E_mech``, ``E_coupling``, ...).

        Returns
        -------
        float or None
            The sum [J].
        """
        vals = [getattr(e, attr) for e in self.entries]
        return None if any(v is None for v in vals) else float(sum(vals))

    def as_dict(self):
        """Plain data: ``{"absorbers": [...], "total": {...}}``.

        Returns
        -------
        dict
            Per absorber every energy of :class:`BondEnergy` and its closure, and their totals [J].
        """
        keys = ["E_mech", "E_coupling", "E_vehicle", "E_harvested", "E_loss", "E_stored",
                "interface_residual", "interface_residual_abs"]
        rows = []
        for e in self.entries:
            d = {k: getattr(e, k) for k in ["absorber", "vehicle"] + keys}
            d["closure"] = e.closure
            rows.append(d)
        return {"absorbers": rows, "total": {k: self.total(k) for k in keys}}

    def format(self):
        """A text table [J].

        Returns
        -------
        str
            The lines ``shockfmu cosim`` prints (columns explained in the README).
        """
        def f(x):
            return "       n/a" if x is None else f"{x:10.4g}"

        head = (f"{'absorber':<16}{'E_mech':>10}{'int Fv':>10}{'vehicle':>10}{'harvest':>10}"
                f"{'loss':>10}{'stored':>10}{'residual':>10}")
        lines = ["energy ledger [J] (int Fv: absorber side of the bond; vehicle: vehicle side)",
                 head]
        for e in self.entries:
            lines.append(f"{e.absorber:<16}" + "".join(f(x) for x in (
                e.E_mech, e.E_coupling, e.E_vehicle, e.E_harvested, e.E_loss, e.E_stored,
                e.interface_residual)))
        if len(self.entries) > 1:
            lines.append(f"{'total':<16}" + "".join(f(self.total(k)) for k in (
                "E_mech", "E_coupling", "E_vehicle", "E_harvested", "E_loss", "E_stored",
                "interface_residual")))
        return "\n".join(lines)
