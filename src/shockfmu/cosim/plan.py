"""The compiled plan of a co-simulation: FMI calls, consistency, algebraic loops, rollback.

:func:`compile_plan` turns a system, its dependency graph and an FMU pool into
a :class:`Plan`: one output buffer for every unit (``big``), per unit its
input array and its :class:`Connection` list, the blocks of the Gauss-Seidel
order with their algebraic loops, and the energy ledger.  The coupling
schemes (:mod:`shockfmu.cosim.schemes`) step a plan; the plan itself knows
no scheme.

Symbols
-------
y_J : output ``J`` of the buffer ``big``;  u_i = factor y_J + offset : input ``i``
t : time [s];  h : communication step [s]

Ramped inputs
-------------
An input that a unit declares the derivative of another (FMI's ``derivative``
attribute on an input, :attr:`~shockfmu.cosim.graph.UnitInterface.rates`)
tells the master that the unit ramps the other one over a step from its value
at the start, ``value + rate tau`` (the quarter car's road).  Holding that
value at its mean over the step, or at a source's value at the end of the
step, would run the unit half a step or a whole step ahead; so when both are
connected the value is held at the source's value at the start of the step
(:data:`RAMPED`) and the rate at its mean over the step (:data:`RATE`: with
only the two end values known, their mean).  A pair whose connections run
inside an algebraic loop takes the loop solver's values like any other input.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

from shockfmu.cosim.newton import max_abs, solve_fixed_point
from shockfmu.errors import CouplingError

__all__ = ["Connection", "Loop", "PLAIN", "Plan", "RAMPED", "RATE", "Unit", "compile_plan"]

WARNING = 1
"""Largest FMI status a call may return without failing (fmi2Warning)."""
DISCARD = 2
"""fmi2Discard: the unit refused the step, a smaller one may do."""
PLAIN = 0
"""A held input: its value over the step is the scheme's (current, extrapolated, iterated)."""
RAMPED = 1
"""An input the unit ramps by a rate input over a step: held at its value at the start."""
RATE = 2
"""The rate of a :data:`RAMPED` input: held at its mean over the step."""


class Connection:
    """A compiled connection ``u_i = factor y_J + offset`` into input ``i`` of a unit.

    Parameters
    ----------
    i : int
        Position of the input in its unit's input array.
    J : int
        Position of the source output in the plan's output buffer.
    factor : float
        Unit conversion factor [-].
    offset : float
        Unit conversion offset [input unit].
    earlier : bool
        Whether the source unit steps before this one (Gauss-Seidel).
    lo, hi : float
        The input's declared ``min`` and ``max`` [input unit] (``-inf``,
        ``inf``: none). An extrapolated value and an iterate of the implicit
        coupling stay within them (the algebraic-loop solver's iterates do not).
    ramp : int
        :data:`PLAIN`, :data:`RAMPED` or :data:`RATE` (see "Ramped inputs"
        in the module docstring).
    """

    __slots__ = ("i", "J", "factor", "offset", "earlier", "lo", "hi", "ramp")

    def __init__(self, i, J, factor, offset, earlier=False, lo=-math.inf, hi=math.inf,
                 ramp=PLAIN):
        self.i = i
        self.J = J
        self.factor = float(factor)
        self.offset = float(offset)
        self.earlier = bool(earlier)
        self.lo = float(lo)
        self.hi = float(hi)
        self.ramp = int(ramp)

    def apply(self, y):
        """The input value for the source value ``y``: ``factor * y + offset``.

        Parameters
        ----------
        y : float
            Source output value [source unit].

        Returns
        -------
        float
            Input value [input unit].
        """
        return y * self.factor + self.offset

    def start_value(self, y0, y):
        """The input value of a ramped pair from the source's values at the step's start and now.

        Parameters
        ----------
        y0 : float
            Source output at the start of the step [source unit].
        y : float
            Source output now (at the end of the step when the source has
            stepped) [source unit].

        Returns
        -------
        float
            :data:`RAMPED`: ``y0``; :data:`RATE`: the mean of ``y0`` and ``y``;
            converted to the input's unit [input unit].
        """
        return self.apply(y0 if self.ramp == RAMPED else 0.5 * (y0 + y))


class Unit:
    """The compiled view of one component: ctypes arrays, function pointers, connections.

    Parameters
    ----------
    pos : int
        Position in the Gauss-Seidel order.
    inst : shockfmu.cosim.fmi.FMUInstance
        The instance.
    in_names, out_names : list of str
        Connected inputs and recorded Real outputs.
    big : ctypes array
        The plan's output buffer; this unit's outputs are a view into it.
    offset : int
        Position of the first output in ``big``.
    """

    def __init__(self, pos, inst, in_names, out_names, big, offset):
        self.pos = pos
        self.name = inst.name
        self.inst = inst
        self.iface = inst.interface
        # The hot path calls fmi2SetReal/fmi2GetReal through the untyped pointers, with
        # ctypes objects only (FMUInstance.set_real_fast): the component and the counts too.
        self.c = inst.c_component
        self.set_real = inst.set_real_fast
        self.get_real = inst.get_real_fast
        self.do_step = inst.do_step
        self.in_names = list(in_names)
        self.n_in = len(in_names)
        self.c_n_in = ctypes.c_size_t(self.n_in)
        self.in_vr = inst.vrs(in_names)
        self.inp = (ctypes.c_double * max(self.n_in, 1))()
        self.out_names = list(out_names)
        self.n_out = len(out_names)
        self.c_n_out = ctypes.c_size_t(self.n_out)
        self.out_vr = inst.vrs(out_names)
        self.offset = offset
        if self.n_out:
            self.out = (ctypes.c_double * self.n_out).from_buffer(big, offset * 8)
        else:
            self.out = (ctypes.c_double * 1)()
        self.conns = []  # every Connection into this unit
        self.ft_conns = []  # ... into inputs that an output depends on directly
        self.ft_earlier = []  # ... of those, whose source steps before this unit
        self.ramp_earlier = []  # ramped pairs (RAMPED, RATE) whose source steps before it
        self.plain = self.conns  # the rest (all of them when there is no such pair)
        self.keep = False  # the ledger reads the inputs and outputs of the last step
        self.step_in = None
        self.step_out = None

    def take(self, big, conns=None):
        """Copy the current source values of ``conns`` into the input array.

        Parameters
        ----------
        big : ctypes array
            The output buffer [output units].
        conns : list of Connection, optional
            Default: every connection of the unit.

        Returns
        -------
        bool
            Whether any input value changed.
        """
        inp = self.inp
        changed = False
        for c in self.conns if conns is None else conns:
            val = c.apply(big[c.J])
            if val != inp[c.i]:
                inp[c.i] = val
                changed = True
        return changed

    def remember_step(self):
        """Keep the inputs held over the step just taken and the outputs after it."""
        self.step_in = self.inp[:]
        self.step_out = self.out[:]


class Loop:
    """An algebraic loop compiled for solving.

    The loop's units are evaluated in Gauss-Seidel order; the connections
    that run backwards in that order are *torn*: their values are the
    unknowns ``z``, and one evaluation sweep (set inputs, get outputs, unit
    after unit) gives ``g(z)``.  The other loop connections take the value
    just computed upstream in the same sweep.

    Parameters
    ----------
    loop : shockfmu.cosim.graph.AlgebraicLoop
        The loop as the graph found it.
    units : list of Unit
        Its units, in Gauss-Seidel order.
    slots : list of tuple
        ``(unit, connection)`` for every loop connection.
    source_of : dict
        ``(unit name, input position)`` -> name of the source unit.
    """

    def __init__(self, loop, units, slots, source_of):
        self.loop = loop
        self.units = units
        pos = {u.name: k for k, u in enumerate(units)}
        self.slots = []  # torn: (Unit, Connection)
        self.inner = {}  # unit name -> [Connection] computed in the sweep
        for u, c in slots:
            if pos[source_of[(u.name, c.i)]] >= pos[u.name]:
                self.slots.append((u, c))
            else:
                self.inner.setdefault(u.name, []).append(c)
        keys = {(u.name, c.i) for u, c in slots}
        self.jacobian = None  # kept between solves once Newton was needed
        self.external = [(u, c) for u in units for c in u.conns if (u.name, c.i) not in keys]


class Plan:
    """Units, buffer, blocks and loops of one run, with the calls every scheme uses.

    Made by :func:`compile_plan`.

    Parameters
    ----------
    loop_tol : float
        Relative tolerance of algebraic-loop residuals [-].
    loop_max_iter : int
        Newton iterations allowed per loop solve.

    Attributes
    ----------
    big, big_np : ctypes array, numpy.ndarray
        The output buffer and a numpy view of it.
    units : list of Unit
        In Gauss-Seidel order.
    blocks : list of (list of Unit, Loop or None)
        The graph's blocks.
    loops : list of Loop
    noset : int
        ``noSetFMUStatePriorToCurrentPoint`` of every doStep (1 when no step
        is ever rolled back).
    history, history_t : list
        Up to three earlier buffers and their times, newest first (for
        extrapolated inputs).
    stats : dict
        Loop-solving counters (``Result.loop_stats``).
    ramp_sources : list of int
        Buffer positions of the sources of every ramped pair (see "Ramped
        inputs" in the module docstring).
    start : dict
        Their values at the start of the step: buffer position -> value
        (set by :meth:`mark_start`).
    """

    def __init__(self, loop_tol, loop_max_iter):
        self.loop_tol = loop_tol
        self.loop_max_iter = loop_max_iter
        self.noset = 1
        self.history, self.history_t = [], []
        self.ramp_sources = []
        self.start = {}
        self.ledger = None
        self.stats = {"solves": 0, "fixed_point_iterations": 0, "newton_iterations": 0,
                      "jacobians": 0, "evaluations": 0}

    # ------------------------------------------------------------ FMI calls
    def set_inputs(self, u, t):
        """Send the input array of ``u`` to its FMU.

        Parameters
        ----------
        u : Unit
            The unit.
        t : float
            Time, for the error message [s].
        """
        st = u.set_real(u.c, u.in_vr, u.c_n_in, u.inp)
        if st > WARNING:
            raise u.inst.fail("fmi2SetReal", st, t)

    def get_outputs(self, u, t):
        """Read the outputs of ``u`` into the buffer.

        Parameters
        ----------
        u : Unit
            The unit.
        t : float
            Time, for the error message [s].
        """
        if u.n_out:
            st = u.get_real(u.c, u.out_vr, u.c_n_out, u.out)
            if st > WARNING:
                raise u.inst.fail("fmi2GetReal", st, t)

    def step_unit(self, u, t, h):
        """doStep of ``u`` from ``t`` over ``h``, then read its outputs.

        Parameters
        ----------
        u : Unit
            The unit.
        t : float
            Start of the step [s].
        h : float
            Step size [s].
        """
        st = u.do_step(u.c, t, h, self.noset)
        if st > WARNING:
            raise u.inst.fail("fmi2DoStep", st, t)
        if u.n_out:
            st = u.get_real(u.c, u.out_vr, u.c_n_out, u.out)
            if st > WARNING:
                raise u.inst.fail("fmi2GetReal", st, t + h)
        if u.keep:
            u.remember_step()

    def refresh(self, u, conns, t, force=False):
        """Set ``conns`` of ``u`` to their current source values; re-read if any changed.

        Parameters
        ----------
        u : Unit
            The unit.
        conns : list of Connection
            Which inputs.
        t : float
            Time [s].
        force : bool
            Set and re-read even if no value changed.

        Returns
        -------
        bool
            Whether the unit was set and read.
        """
        dirty = u.take(self.big, conns) or force
        if dirty and u.n_in:
            self.set_inputs(u, t)
            self.get_outputs(u, t)
        return dirty

    # ------------------------------------------------------ algebraic loops
    def _evaluate_loop(self, lp, z, t):
        big = self.big
        for (u, c), zj in zip(lp.slots, z):
            u.inp[c.i] = zj
        for u in lp.units:
            u.take(big, lp.inner.get(u.name, ()))
            self.set_inputs(u, t)
            self.get_outputs(u, t)
        self.stats["evaluations"] += 1
        return np.array([c.apply(big[c.J]) for _u, c in lp.slots])

    def solve_loop(self, lp, t):
        """Solve ``z = g(z)`` for the loop's input values at time ``t``.

        See :func:`shockfmu.cosim.newton.solve_fixed_point`; a loop that
        needed Newton keeps its Jacobian for the next solve.  Afterwards the
        FMUs hold the solution and the outputs ``g(z) ~ z``.

        Parameters
        ----------
        lp : Loop
            The loop.
        t : float
            Time [s].
        """
        self.stats["solves"] += 1
        # Inputs from outside the loop take their current values first.
        for u, c in lp.external:
            u.inp[c.i] = c.apply(self.big[c.J])
        z = np.array([u.inp[c.i] for u, c in lp.slots], dtype=float)
        z[~np.isfinite(z)] = 0.0
        ok, z, r, lp.jacobian, fp, nw = solve_fixed_point(
            lambda zz: self._evaluate_loop(lp, zz, t), z, self.loop_tol, self.loop_max_iter,
            lp.jacobian, self.stats)
        if not ok:
            raise CouplingError(
                f"{lp.loop.describe()} did not converge at t = {t:.9g} s: residual "
                f"{max_abs(r):.3g} after {fp} fixed-point "
                f"and {nw} Newton iterations; units "
                f"{', '.join(repr(u) for u in lp.loop.units)}")

    # ----------------------------------------------------------- consistency
    def sweep(self, t, force_loops):
        """Bring feed-through outputs to their values at ``t`` (repeat passes until settled).

        Parameters
        ----------
        t : float
            Time [s].
        force_loops : bool
            Solve every loop in the first pass even if its outside inputs did
            not change.
        """
        big = self.big
        for _ in range(len(self.blocks) + 2):
            changed = False
            for bunits, lp in self.blocks:
                if lp is not None:
                    ext = any(c.apply(big[c.J]) != u.inp[c.i] for u, c in lp.external)
                    if force_loops or ext:
                        self.solve_loop(lp, t)
                        changed = True
                    continue
                for u in bunits:
                    if u.ft_conns and self.refresh(u, u.ft_conns, t):
                        changed = True
            force_loops = False
            if not changed:
                return
        raise CouplingError(f"feed-through outputs did not settle at t = {t:.9g} s "
                            "(a dependency cycle the graph did not report)")

    def feedthrough_order(self):
        """Units with feed-through inputs, each after the units that feed them.

        Without algebraic loops the feed-through connections form a directed
        acyclic graph, so one pass in this order brings every feed-through
        output to its value at the communication point (what :meth:`sweep`
        reaches by repeating passes until nothing changes).

        Returns
        -------
        list of Unit
        """
        # Only a source output that itself has feed-through can change in a sweep.
        src = {u.name: {self.owner[c.J] for c in u.ft_conns if self.ft_slot[c.J]} - {u.name}
               for u in self.units if u.ft_conns}
        order = []
        pending = [u for u in self.units if u.ft_conns]
        while pending:
            waiting = {u.name for u in pending}
            ready = [u for u in pending if not src[u.name] & waiting]
            if not ready:  # a cycle: the graph reports it as a loop, never reached
                raise CouplingError("feed-through connections form a cycle: "
                                    + ", ".join(sorted(waiting)))
            order += ready
            pending = [u for u in pending if u not in ready]
        return order

    def initialize(self, t):
        """Consistent outputs and inputs at the start time (after initialisation).

        Parameters
        ----------
        t : float
            Start time [s].
        """
        for u in self.units:
            self.get_outputs(u, t)
        for bunits, lp in self.blocks:
            for u in bunits:
                self.refresh(u, u.conns, t, force=True)
            if lp is not None:
                self.solve_loop(lp, t)
        self.sweep(t, force_loops=False)

    def push_history(self, t, depth):
        """Keep the buffer at ``t`` as the newest past sample (``depth`` 0: keep none).

        Parameters
        ----------
        t : float
            Time of the buffer [s].
        depth : int
            The extrapolation order (0 keeps no history).
        """
        if depth:
            self.history = [self.big[:]] + self.history[:2]
            self.history_t = [t] + self.history_t[:2]

    def mark_start(self):
        """Keep the ramped pairs' source values at the start of a step (:attr:`start`)."""
        big = self.big
        self.start = {J: big[J] for J in self.ramp_sources}

    # ------------------------------------------------------ state (rollback)
    def save(self, t):
        """Every unit's FMU state, the buffer, the history and the ledger.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        dict
            For :meth:`restore`; free it with :meth:`free_saved`.
        """
        states = []
        try:
            for u in self.units:
                states.append((u, u.inst.get_state(t), u.inp[:]))
        except BaseException:
            for u, s, _ in states:
                u.inst.free_state(s)
            raise
        return {"units": states, "big": self.big[:],
                "hist": [list(x) for x in self.history], "hist_t": list(self.history_t),
                "ledger": self.ledger.snapshot() if self.ledger is not None else None}

    def restore(self, saved, t):
        """Return to a :meth:`save`.

        Parameters
        ----------
        saved : dict
            From :meth:`save`.
        t : float
            Time of the saved point [s].
        """
        for u, s, inp in saved["units"]:
            u.inst.set_state(s, t)
            u.inp[:] = inp
        self.big[:] = saved["big"]
        self.history = [list(x) for x in saved["hist"]]
        self.history_t = list(saved["hist_t"])
        if self.ledger is not None:
            self.ledger.restore(saved["ledger"])

    def free_saved(self, saved):
        """Free the FMU states of a :meth:`save`.

        Parameters
        ----------
        saved : dict
            From :meth:`save`.
        """
        for u, s, _ in saved["units"]:
            u.inst.free_state(s)
        saved["units"] = []


def compile_plan(system, graph, pool, t0, t_end, *, algorithm, consistent_outputs, loop_tol,
                 loop_max_iter):
    """Instantiate every component and compile the :class:`Plan`.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        The system.
    graph : shockfmu.cosim.graph.DependencyGraph
        Its dependency graph.
    pool : shockfmu.cosim.fmi.FMUPool
        Creates the instances.
    t0, t_end : float
        Start and stop time given to fmi2SetupExperiment [s].
    algorithm : str
        ``"jacobi"`` marks no source as stepped earlier.
    consistent_outputs : bool
        Keep outputs that are only recorded consistent as well.
    loop_tol : float
        Relative tolerance of loop residuals [-].
    loop_max_iter : int
        Newton iterations per loop solve.

    Returns
    -------
    Plan
    """
    from shockfmu.cosim.ledger import EnergyLedger, find_bonds

    plan = Plan(loop_tol, loop_max_iter)
    plan.interfaces = ifaces = graph.interfaces
    order_pos = {name: i for i, name in enumerate(graph.order)}
    declared = [c.name for c in system.components]
    connected_in = {}
    for c in system.connections:
        connected_in.setdefault(c.end_element, []).append(c)
    # One output buffer for all units, in declaration order.
    out_names = {n: [o for o in ifaces[n].outputs if ifaces[n].variables[o][1] == "Real"]
                 for n in declared}
    total = sum(len(v) for v in out_names.values())
    plan.big = big = (ctypes.c_double * max(total, 1))()
    plan.big_np = np.frombuffer(big, dtype=np.float64)[:total]
    plan.names, plan.units_of = [], []
    index = {}
    offset = 0
    units = {}
    for name in declared:
        comp = system.component(name)
        inst = pool.instantiate(ifaces[name])
        ins = [c.end_connector for c in connected_in.get(name, ())]
        u = Unit(order_pos[name], inst, ins, out_names[name], big, offset)
        units[name] = u
        for j, o in enumerate(out_names[name]):
            index[(name, o)] = offset + j
            plan.names.append(f"{name}.{o}")
            plan.units_of.append(ifaces[name].unit_of(o))
        offset += len(out_names[name])
        inst.setup(t0, t_end)
        if comp.parameters:
            inst.set_start_values(comp.parameters, t0)
    plan.index = index
    plan.owner = {J: name for (name, _o), J in index.items()}  # buffer slot -> unit
    plan.ft_slot = {J: bool(ifaces[name].feedthrough.get(o)) for (name, o), J in index.items()}
    connected_out = {(c.start_element, c.start_connector) for c in system.connections}
    for name, u in units.items():
        needed = set()
        for out, deps in ifaces[name].feedthrough.items():
            if consistent_outputs or (name, out) in connected_out:
                needed |= deps
        for i, c in enumerate(connected_in.get(name, ())):
            earlier = algorithm != "jacobi" and order_pos[c.start_element] < order_pos[name]
            lo, hi = ifaces[name].ranges.get(c.end_connector, (-math.inf, math.inf))
            conn = Connection(i, index[(c.start_element, c.start_connector)], c.factor,
                              c.offset, earlier, lo, hi)
            u.conns.append(conn)
            if c.end_connector in needed:
                u.ft_conns.append(conn)
                if earlier:
                    u.ft_earlier.append(conn)
        by_input = {u.in_names[conn.i]: conn for conn in u.conns}
        for rate, value in ifaces[name].rates.items():
            if rate in by_input and value in by_input:  # both fed: the unit ramps the value
                by_input[value].ramp, by_input[rate].ramp = RAMPED, RATE
        u.ramp_earlier = [conn for conn in u.conns if conn.ramp and conn.earlier]
        if u.ramp_earlier:
            u.plain = [conn for conn in u.conns if not (conn.ramp and conn.earlier)]
    plan.units = [units[n] for n in graph.order]
    plan.by_name = units
    plan.ramp_sources = sorted({conn.J for u in plan.units for conn in u.conns if conn.ramp})
    plan.blocks = []
    plan.loops = []
    for blk in graph.blocks:
        loop = None
        if blk.loop is not None:
            slots, source_of = [], {}
            for k in blk.loop.connections:
                c = system.connections[k]
                u = units[c.end_element]
                conn = u.conns[u.in_names.index(c.end_connector)]
                slots.append((u, conn))
                source_of[(c.end_element, conn.i)] = c.start_element
            loop = Loop(blk.loop, [units[n] for n in blk.loop.units], slots, source_of)
            plan.loops.append(loop)
        plan.blocks.append(([units[n] for n in blk.units], loop))
    bonds = find_bonds(system, ifaces)
    plan.ledger = EnergyLedger(bonds, units, index) if bonds else None
    if plan.ledger is not None:
        for b in bonds:
            units[b.absorber].keep = True
            units[b.vehicle].keep = True
    return plan
