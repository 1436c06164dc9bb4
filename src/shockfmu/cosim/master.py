"""The co-simulation master: Gauss-Seidel, Jacobi and adaptive stepping of FMI 2.0 units.

Symbols
-------
t_k = t_0 + k h : communication points of a fixed-step run [s]
y : coupled outputs (connection starts);  u = factor y + offset : inputs
p : extrapolation order of the held inputs (0, 1, 2)
q : order of the coupling error (1 for p = 0, else 2; zero-order hold caps it)

One macro step ``t_k -> t_k + h``
---------------------------------
1. **Step phase.**  *Gauss-Seidel*: the units are stepped one after the
   other in the order of :class:`~shockfmu.cosim.graph.DependencyGraph`; an
   input coming from a unit that has already stepped gets that unit's new
   value (``p = 0``) or the step mean of the polynomial through its new and
   old values; an input from a unit not yet stepped gets the step mean of the
   extrapolating polynomial of order ``p`` (see
   :mod:`shockfmu.cosim.extrapolation`).  *Jacobi*: every input is
   extrapolated from ``t_k`` and earlier, then every unit is stepped.
2. **Consistency at t_{k+1}.**  Outputs with direct feed-through depend on
   the inputs at ``t_{k+1}``; for every unit whose feed-through inputs differ
   from their values at ``t_{k+1}`` the master sets those values and reads
   the outputs again (valid because such outputs are recomputed when inputs
   are set).  Algebraic loops are solved here: fixed-point iteration, then
   Newton with a finite-difference Jacobian obtained by set-input/get-output
   on the loop's units.
3. **Adaptive** (``algorithm="adaptive"``): Gauss-Seidel macro steps whose
   size is chosen by a PI controller from an error estimate, either *step
   doubling* (one step of ``H`` against two of ``H/2``, rolling every unit
   back with ``fmi2GetFMUstate``/``fmi2SetFMUstate``) or the *energy residual*
   of the force-velocity power bonds (``|int F v_used - int F_used v|``, see
   :mod:`shockfmu.cosim.ledger`), or both.  A rejected step is rolled back and
   repeated with a smaller ``H``.  Step doubling compares the outputs without
   direct feed-through (the units' states), each against the largest magnitude
   reached so far by the compared outputs of its unit of measure: a
   feed-through output jumps with its inputs (a force at a clutch engagement,
   a tire force under a road that starts away from the wheel), and such a jump
   is no step error; its effect reaches the states of the units it feeds.
4. **Implicit coupling** (``coupling="implicit"``, fixed steps): every unit
   is stepped from its state at ``t_k`` with its inputs held at their values
   at ``t_{k+1}``, which the master finds by Newton iteration on
   ``g(z) = z`` (``z``: all connected inputs; ``g``: the outputs at
   ``t_{k+1}`` after stepping with ``z``), rolling the units back between
   iterations. First order like the explicit step, but nothing is lagged:
   an inertia force between two units acts in the step whose acceleration
   it belongs to.

Hot path
--------
Value references, input arrays and output arrays are ctypes arrays built
once; the outputs of every unit are views into one buffer, so recording a
communication point is a single numpy copy.  An input is sent to its FMU only
when its value changed.  FMI calls go straight to the library's function
pointers.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import time as _time

import numpy as np

from shockfmu.cosim.extrapolation import hold_weights
from shockfmu.cosim.fmi import FMIStatusError, FMUPool
from shockfmu.cosim.graph import DependencyGraph, read_interface
from shockfmu.errors import CouplingError, ParameterError

__all__ = ["ALGORITHMS", "COUPLINGS", "ERROR_ESTIMATES", "Master"]

ALGORITHMS = ("gauss-seidel", "jacobi", "adaptive")
ERROR_ESTIMATES = ("doubling", "energy", "both")
COUPLINGS = ("explicit", "implicit")

_WARNING = 1
_DISCARD = 2


def _fd_jacobian(evaluate, z, g):
    """``I - dg/dz`` by forward differences; ``evaluate(zp, j)`` is ``g`` at ``zp`` (``z`` moved in ``j``)."""
    n = len(z)
    jac = np.eye(n)
    for j in range(n):
        dz = 1e-7 * (1.0 + abs(z[j]))
        zp = z.copy()
        zp[j] += dz
        jac[:, j] -= (evaluate(zp, j) - g) / dz
    return jac


def _max_abs(r):
    """Largest ``|r_i|`` (0 for no unknowns, ``inf`` when not finite)."""
    m = float(np.max(np.abs(r))) if len(r) else 0.0
    return m if math.isfinite(m) else math.inf


def _converged(z, r, tol):
    """Every residual finite and within ``tol`` relative to its unknown (floor 1)."""
    return bool(np.all(np.isfinite(r)) and np.all(np.abs(r) <= tol * (1.0 + np.abs(z))))


def _newton_delta(jac, r):
    """The Newton step ``jac^-1 r`` of ``g(z) = z`` (``r = g - z``), or ``None`` if singular."""
    try:
        delta = np.linalg.solve(jac, r)
    except np.linalg.LinAlgError:
        return None
    return delta if np.all(np.isfinite(delta)) else None


class _Unit:
    """The compiled view of one component: arrays and function pointers."""

    def __init__(self, pos, inst, in_names, out_names, big, offset):
        self.pos = pos
        self.name = inst.name
        self.inst = inst
        self.iface = inst.interface
        self.c = inst.component
        self.set_real = inst.set_real
        self.get_real = inst.get_real
        self.do_step = inst.do_step
        self.in_names = list(in_names)
        self.n_in = len(in_names)
        self.in_vr = inst.vrs(in_names)
        self.inp = (ctypes.c_double * max(self.n_in, 1))()
        self.out_names = list(out_names)
        self.n_out = len(out_names)
        self.out_vr = inst.vrs(out_names)
        self.offset = offset
        if self.n_out:
            self.out = (ctypes.c_double * self.n_out).from_buffer(big, offset * 8)
        else:
            self.out = (ctypes.c_double * 1)()
        self.conns = []  # (i, J, factor, offset)
        self.conns_e = []  # (i, J, factor, offset, earlier)
        self.ft_conns = []  # connections into inputs that an output depends on directly
        self.ft_earlier = []  # ... whose source is stepped before this unit (Gauss-Seidel)
        self.keep = False
        self.step_in = None
        self.step_out = None


class _Loop:
    """An algebraic loop compiled for solving.

    The loop's units are evaluated in Gauss-Seidel order; the connections
    that run backwards in that order are *torn*: their values are the
    unknowns ``z``, and one evaluation sweep (set inputs, get outputs, unit
    after unit) gives ``g(z)``.  The other loop connections take the value
    just computed upstream in the same sweep.
    """

    def __init__(self, loop, units, slots, source_of):
        self.loop = loop
        self.units = units  # list of _Unit, in Gauss-Seidel order
        pos = {u.name: k for k, u in enumerate(units)}
        self.slots = []  # torn: (_Unit, i, J, factor, offset)
        self.inner = {}  # unit name -> [(i, J, factor, offset)] computed in the sweep
        for slot in slots:
            u = slot[0]
            if pos[source_of[(u.name, slot[1])]] >= pos[u.name]:
                self.slots.append(slot)
            else:
                self.inner.setdefault(u.name, []).append(slot[1:])
        keys = {(u.name, i) for u, i, *_ in slots}
        self.jacobian = None  # kept between solves once Newton was needed
        self.external = [(u, conn) for u in units for conn in u.conns
                         if (u.name, conn[0]) not in keys]


class Master:
    """Co-simulation master for a :class:`~shockfmu.ssp.model.System` of FMI 2.0 FMUs.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        Components (FMU paths and start values) and connections
        (``end = factor * start + offset``).
    algorithm : {"gauss-seidel", "jacobi", "adaptive"}
        Coupling scheme; ``"adaptive"`` is Gauss-Seidel with a variable step
        and rollback.
    step : float, optional
        Communication step [s] (initial step of ``"adaptive"``); default
        ``system.step_size``, else 1 ms.
    extrapolation : {0, 1, 2}
        Order of the polynomial that gives the held input values.
    tol : float
        Relative tolerance of the adaptive error estimate (``"adaptive"``).
    min_step, max_step : float, optional
        Bounds of the adaptive step [s]; default ``step * 1e-4`` and
        ``step * 100``.
    error_estimate : {"doubling", "energy", "both"}
        What the adaptive controller measures.
    energy_atol : float
        Absolute floor of the energy-residual test [J].
    atol : float
        Absolute floor of the step-doubling test (in the outputs' units).
    safety : float
        Safety factor of the step-size controller.
    loop_tol : float
        Relative tolerance of algebraic-loop residuals.
    loop_max_iter : int
        Newton iterations allowed per loop solve (after up to 8 fixed-point
        iterations).
    start_time : float, optional
        Default ``system.start_time``.
    consistent_outputs : bool
        Recompute feed-through outputs that are only recorded (not connected)
        at every communication point as well; ``False`` saves FMI calls.
    feedthrough : bool
        Honour the FMUs' declared direct feed-through (re-read an output after
        setting the inputs it depends on). ``False`` reads every output only
        right after its unit's step, which is what libcosim's fixed-step
        algorithm does: with ``"jacobi"`` the two then agree to rounding.
    coupling : {"explicit", "implicit"}
        ``"explicit"``: each unit steps once with held inputs (the scheme
        chosen by ``algorithm``). ``"implicit"``: every unit steps with its
        inputs' values at the end of the step, found by Newton iteration
        with rollback (needs ``canGetAndSetFMUstate``; about two evaluations
        of the system per step once the Jacobian is known). Use it for an
        absorber with reflected inertia, whose acceleration-dependent force
        an explicit step passes on one step late.

    Attributes
    ----------
    graph : DependencyGraph or None
        Set by :meth:`run`.
    instances : dict
        Component name -> :class:`~shockfmu.cosim.fmi.FMUInstance` of the last
        run (all freed once :meth:`run` returns or raises).

    Examples
    --------
    Two integrator units make the oscillator ``x' = y, y' = -x``; Jacobi
    with quadratic extrapolation is third order:

    >>> import math, tempfile
    >>> from shockfmu.cosim.testing import build_test_fmus
    >>> from shockfmu.ssp.model import Component, Connection, System
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = str(build_test_fmus(d, ["integrator"])["integrator"])
    ...     system = System("oscillator",
    ...         [Component("A", f, parameters={"y0": 1.0}),
    ...          Component("B", f, parameters={"gain": -1.0})],
    ...         [Connection("B", "y", "A", "u"), Connection("A", "y", "B", "u")])
    ...     r = Master(system, "jacobi", step=0.01, extrapolation=2).run(1.0, progress=False)
    >>> r.accepted_steps, bool(abs(r["A.y"][-1] - math.cos(1.0)) < 1e-6)
    (100, True)
    """

    def __init__(self, system, algorithm="gauss-seidel", step=None, extrapolation=0, tol=1e-3,
                 *, min_step=None, max_step=None, error_estimate="doubling", energy_atol=1e-6,
                 atol=1e-9, safety=0.9, loop_tol=1e-9, loop_max_iter=30, start_time=None,
                 consistent_outputs=True, feedthrough=True, coupling="explicit"):
        problems = []
        if algorithm not in ALGORITHMS:
            problems.append(f"algorithm = {algorithm!r}: must be one of {', '.join(ALGORITHMS)}")
        if step is None:
            step = system.step_size if system.step_size else 1e-3
        if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            problems.append(f"step = {step!r} s: must be a finite number > 0")
        if extrapolation not in (0, 1, 2):
            problems.append(f"extrapolation = {extrapolation!r}: must be 0, 1 or 2")
        if not (isinstance(tol, (int, float)) and tol > 0):
            problems.append(f"tol = {tol!r}: must be > 0")
        if error_estimate not in ERROR_ESTIMATES:
            problems.append(f"error_estimate = {error_estimate!r}: must be one of "
                            f"{', '.join(ERROR_ESTIMATES)}")
        if not 0 < safety <= 1:
            problems.append(f"safety = {safety!r}: must be in (0, 1]")
        if coupling not in COUPLINGS:
            problems.append(f"coupling = {coupling!r}: must be one of {', '.join(COUPLINGS)}")
        elif coupling == "implicit" and algorithm == "adaptive":
            problems.append("coupling = 'implicit' runs fixed steps; algorithm 'adaptive' "
                            "cannot be combined with it")
        elif coupling == "implicit" and extrapolation:
            problems.append(f"extrapolation = {extrapolation!r}: the implicit step holds the "
                            "inputs' values at the end of the step; use extrapolation 0")
        if problems:
            raise ParameterError("; ".join(problems))
        self.coupling = coupling
        self.system = system
        self.algorithm = algorithm
        self.step = float(step)
        self.extrapolation = int(extrapolation)
        self.tol = float(tol)
        self.min_step = float(min_step) if min_step is not None else self.step * 1e-4
        self.max_step = float(max_step) if max_step is not None else self.step * 100.0
        if not 0 < self.min_step <= self.step <= self.max_step:
            raise ParameterError(f"min_step = {self.min_step:g} s <= step = {self.step:g} s <= "
                                 f"max_step = {self.max_step:g} s does not hold")
        self.error_estimate = error_estimate
        self.energy_atol = float(energy_atol)
        self.atol = float(atol)
        self.safety = float(safety)
        self.loop_tol = float(loop_tol)
        self.loop_max_iter = int(loop_max_iter)
        self.start_time = start_time
        self.consistent_outputs = consistent_outputs
        self.feedthrough = bool(feedthrough)
        self.graph = None
        self.instances = {}
        self._stop = [False]  # set by request_stop (a list: the loops read it cheaply)

    def request_stop(self):
        """Ask the current (or next) :meth:`run` to stop at the end of its current step.

        Safe to call from a signal handler: it only sets a flag, which the run
        reads before each step.  The run then returns a :class:`Result` of the
        steps done, marked partial; the flag is cleared when :meth:`run` returns.
        """
        self._stop[0] = True

    # ================================================================ setup
    def _compile(self, pool, graph):
        from shockfmu.cosim.ledger import EnergyLedger, find_bonds

        system = self.system
        ifaces = graph.interfaces
        order_pos = {name: i for i, name in enumerate(graph.order)}
        declared = [c.name for c in system.components]
        connected_in = {}
        for k, c in enumerate(system.connections):
            connected_in.setdefault(c.end_element, []).append((k, c))
        # One output buffer for all units, in declaration order.
        out_names = {n: [o for o in ifaces[n].outputs if ifaces[n].variables[o][1] == "Real"]
                     for n in declared}
        total = sum(len(v) for v in out_names.values())
        self._big = big = (ctypes.c_double * max(total, 1))()
        self._big_np = np.frombuffer(big, dtype=np.float64)[:total]
        self._names = []
        self._units_of = []
        index = {}
        offset = 0
        units = {}
        for name in declared:
            comp = system.component(name)
            inst = pool.instantiate(ifaces[name])
            ins = [c.end_connector for _, c in connected_in.get(name, ())]
            u = _Unit(order_pos[name], inst, ins, out_names[name], big, offset)
            units[name] = u
            for j, o in enumerate(out_names[name]):
                index[(name, o)] = offset + j
                self._names.append(f"{name}.{o}")
                self._units_of.append(ifaces[name].unit_of(o))
            offset += len(out_names[name])
            inst.setup(self._t0, self._t_end)
            if comp.parameters:
                inst.set_start_values(comp.parameters, self._t0)
        self._index = index
        self._owner = {J: name for (name, _o), J in index.items()}  # buffer slot -> unit
        self._ft_slot = {J: bool(ifaces[name].feedthrough.get(o))
                         for (name, o), J in index.items()}
        connected_out = {(c.start_element, c.start_connector) for c in system.connections}
        for name, u in units.items():
            iface = ifaces[name]
            needed = set()
            for out, deps in iface.feedthrough.items():
                if self.consistent_outputs or (name, out) in connected_out:
                    needed |= deps
            for i, (k, c) in enumerate(connected_in.get(name, ())):
                J = index[(c.start_element, c.start_connector)]
                f, o = float(c.factor), float(c.offset)
                earlier = (self.algorithm != "jacobi"
                           and order_pos[c.start_element] < order_pos[name])
                u.conns.append((i, J, f, o))
                u.conns_e.append((i, J, f, o, earlier))
                if c.end_connector in needed:
                    u.ft_conns.append((i, J, f, o))
                    if earlier:
                        u.ft_earlier.append((i, J, f, o))
        self._units = [units[n] for n in graph.order]
        self._by_name = units
        self._blocks = []
        self._loops = []
        for blk in graph.blocks:
            bunits = [units[n] for n in blk.units]
            loop = None
            if blk.loop is not None:
                slots = []
                for k in blk.loop.connections:
                    c = system.connections[k]
                    u = units[c.end_element]
                    i = u.in_names.index(c.end_connector)
                    slots.append((u, i, index[(c.start_element, c.start_connector)],
                                  float(c.factor), float(c.offset)))
                source_of = {}
                for k in blk.loop.connections:
                    c = system.connections[k]
                    source_of[(c.end_element, units[c.end_element].in_names.index(
                        c.end_connector))] = c.start_element
                loop = _Loop(blk.loop, [units[n] for n in blk.loop.units], slots, source_of)
                self._loops.append(loop)
            self._blocks.append((bunits, loop))
        # What the adaptive error estimate compares: every output that is a function of
        # the units' states alone (no direct feed-through), connected or not: a bench rig's
        # x, v are exact whatever the step while the absorber it drives is not. Not the
        # feed-through ones, connected or not: such an output jumps with its inputs (an
        # absorber's force when a clutch engages, the tire force under a road that starts
        # away from the wheel at t = 0), and a switch that falls at slightly different
        # times in one step of H and in two of H/2 differs by the whole jump however small
        # the step; an output computed from a held input's finite difference (an
        # absorber's inertia force) depends on the step itself. Their error reaches the
        # states of the units they feed, which are compared.
        self._coupled = sorted(index[(n, o)] for n in declared for o in out_names[n]
                               if not ifaces[n].feedthrough.get(o))
        # Compared outputs of one unit of measure share a scale: a quantity that starts at
        # zero (a wheel at rest on a road that does not) has no magnitude of its own yet.
        unit_of = [ifaces[self._owner[J]].unit_of(self._names[J].split(".", 1)[1])
                   for J in self._coupled]
        self._scale_groups = [np.array([k for k, w in enumerate(unit_of) if w == u])
                              for u in unit_of]
        bonds = find_bonds(system, ifaces)
        self.ledger = EnergyLedger(bonds, units, index) if bonds else None
        if self.ledger is not None:
            for b in bonds:
                units[b.absorber].keep = True
                units[b.vehicle].keep = True

    # ============================================================ FMI calls
    def _set(self, u, t):
        st = u.set_real(u.c, u.in_vr, u.n_in, u.inp)
        if st > _WARNING:
            raise u.inst.fail("fmi2SetReal", st, t)

    def _get(self, u, t):
        if u.n_out:
            st = u.get_real(u.c, u.out_vr, u.n_out, u.out)
            if st > _WARNING:
                raise u.inst.fail("fmi2GetReal", st, t)

    def _refresh(self, u, conns, t, force=False):
        """Set ``conns`` of ``u`` to their current source values; re-read if any changed."""
        big, inp = self._big, u.inp
        dirty = force
        for i, J, f, o in conns:
            val = big[J] * f + o
            if val != inp[i]:
                inp[i] = val
                dirty = True
        if dirty and u.n_in:
            self._set(u, t)
            self._get(u, t)
        return dirty

    # ======================================================= algebraic loops
    def _evaluate_loop(self, lp, z, t):
        big = self._big
        for (u, i, _J, _f, _o), zj in zip(lp.slots, z):
            u.inp[i] = zj
        for u in lp.units:
            for i, J, f, o in lp.inner.get(u.name, ()):
                u.inp[i] = big[J] * f + o
            self._set(u, t)
            self._get(u, t)
        self.loop_stats["evaluations"] += 1
        return np.array([big[J] * f + o for _u, _i, J, f, o in lp.slots])

    def _solve_loop(self, lp, t):
        """Solve ``z = g(z)`` for the loop's input values at time ``t``.

        Fixed-point iteration first; when it does not contract fast enough,
        Newton on ``r(z) = g(z) - z`` with a forward-difference Jacobian
        (one set-input/get-output evaluation of the loop per unknown) and a
        backtracking line search.  A loop that needed Newton keeps its
        Jacobian, so the next solve starts with a Newton step and recomputes
        the Jacobian only when that step does not reduce the residual tenfold.
        """
        stats = self.loop_stats
        stats["solves"] += 1
        # Inputs from outside the loop take their current values first.
        for u, (i, J, f, o) in lp.external:
            u.inp[i] = self._big[J] * f + o
        z = np.array([u.inp[i] for u, i, *_ in lp.slots], dtype=float)
        z[~np.isfinite(z)] = 0.0
        tol = self.loop_tol

        def converged(z, r):
            return _converged(z, r, tol)

        norm = _max_abs
        g = self._evaluate_loop(lp, z, t)
        r = g - z
        fp = 0
        if lp.jacobian is None:
            norm_prev = norm(r)
            while not converged(z, r) and fp < 30 and math.isfinite(norm_prev):
                zn = g
                gn = self._evaluate_loop(lp, zn, t)
                rn = gn - zn
                fp += 1
                stats["fixed_point_iterations"] += 1
                nn = norm(rn)
                if not nn < norm_prev:  # diverging: Newton from the better point
                    g = self._evaluate_loop(lp, z, t)
                    break
                z, g, r = zn, gn, rn
                if converged(z, r):
                    break
                # Iterations still needed at the observed contraction rate; a
                # Newton step costs about len(z) + 2 evaluations.
                rate = nn / norm_prev if norm_prev > 0 else 0.0
                target = tol * (1.0 + float(np.max(np.abs(z))))
                if rate > 0 and math.log(target / nn) / math.log(rate) > len(z) + 2:
                    break
                norm_prev = nn
        nw = 0
        fresh = lp.jacobian is None
        while not converged(z, r) and nw < self.loop_max_iter:
            nw += 1
            stats["newton_iterations"] += 1
            if fresh or lp.jacobian is None:
                lp.jacobian = _fd_jacobian(lambda zp, j: self._evaluate_loop(lp, zp, t), z, g)
                stats["jacobians"] += 1
            delta = _newton_delta(lp.jacobian, r)
            if delta is None:
                if fresh:
                    break
                fresh = True
                continue
            lam, norm0 = 1.0, norm(r)
            while True:
                zn = z + lam * delta
                gn = self._evaluate_loop(lp, zn, t)
                rn = gn - zn
                nn = norm(rn)
                if nn < norm0 or lam < 1e-3:
                    break
                lam *= 0.5
            # A stale Jacobian that does not cut the residual tenfold is renewed.
            fresh = not nn < 0.1 * norm0
            z, g, r = zn, gn, rn
        if not converged(z, r):
            lp.jacobian = None
            resid = norm(r)
            raise CouplingError(
                f"{lp.loop.describe()} did not converge at t = {t:.9g} s: residual "
                f"{resid:.3g} after {fp} fixed-point and {nw} Newton iterations; units "
                f"{', '.join(repr(u) for u in lp.loop.units)}")
        # The last evaluation was at z: the FMUs hold z and the outputs g(z) ~ z.
        return True

    # =========================================================== consistency
    def _sweep(self, t, force_loops):
        """Bring feed-through outputs to their values at ``t`` (step phase 2)."""
        for _ in range(len(self._blocks) + 2):
            changed = False
            for bunits, lp in self._blocks:
                if lp is not None:
                    ext = False
                    for u, (i, J, f, o) in lp.external:
                        val = self._big[J] * f + o
                        if val != u.inp[i]:
                            ext = True
                            break
                    if force_loops or ext:
                        self._solve_loop(lp, t)
                        changed = True
                    continue
                for u in bunits:
                    if u.ft_conns and self._refresh(u, u.ft_conns, t):
                        changed = True
            force_loops = False
            if not changed:
                return
        raise CouplingError(f"feed-through outputs did not settle at t = {t:.9g} s "
                            "(a dependency cycle the graph did not report)")

    def _feedthrough_order(self):
        """Units with feed-through inputs, each after the units that feed them.

        Without algebraic loops the feed-through connections form a directed
        acyclic graph, so one pass in this order brings every feed-through
        output to its value at the communication point (what :meth:`_sweep`
        reaches by repeating passes until nothing changes).
        """
        # Only a source output that itself has feed-through can change in a sweep.
        src = {u.name: {self._owner[J] for _i, J, _f, _o in u.ft_conns if self._ft_slot[J]}
               - {u.name} for u in self._units if u.ft_conns}
        order = []
        pending = [u for u in self._units if u.ft_conns]
        while pending:
            waiting = {u.name for u in pending}
            ready = [u for u in pending if not src[u.name] & waiting]
            if not ready:  # a cycle: the graph reports it as a loop, never reached
                raise CouplingError("feed-through connections form a cycle: "
                                    + ", ".join(sorted(waiting)))
            order += ready
            pending = [u for u in pending if u not in ready]
        return order

    def _initialize(self, t):
        """Consistent outputs and inputs at the start time (after initialisation)."""
        for u in self._units:
            self._get(u, t)
        for bunits, lp in self._blocks:
            for u in bunits:
                self._refresh(u, u.conns, t, force=True)
            if lp is not None:
                self._solve_loop(lp, t)
        self._sweep(t, force_loops=False)

    # ============================================================ step phase
    def _weights(self, h):
        """Hold weights for this step: (p_eff, extrapolating, interpolating).

        During a start-up correction (``self._end`` set) the "extrapolating"
        weights interpolate through the predicted end values as well.
        """
        corrector = self._end is not None
        n_past = len(self._hist_t)
        p = min(self.extrapolation, n_past if corrector else n_past - 1)
        if p <= 0:
            return 0, (1.0, 0.0, 0.0), (1.0, 0.0, 0.0)
        tk = self._hist_t[0]
        past = [tj - tk for tj in self._hist_t[: p + 1]]
        key = (p, h, tuple(past), corrector)
        w = self._wcache.get(key)
        if w is None:
            wi = hold_weights([h] + past[:p], h)
            we = wi if corrector else hold_weights(past, h)
            w = (p, tuple(we) + (0.0,) * (3 - len(we)), tuple(wi) + (0.0,) * (3 - len(wi)))
            if len(self._wcache) > 64:
                self._wcache.clear()
            self._wcache[key] = w
        return w

    def _push_history(self, t):
        if self.extrapolation:
            self._hist = [self._big[:]] + self._hist[:2]
            self._hist_t = [t] + self._hist_t[:2]

    def _inputs_for_step(self, u, p, we, wi):
        """Held input values of ``u`` for this step; True if any changed."""
        big, inp = self._big, u.inp
        changed = False
        if p == 0:
            for i, J, f, o in u.conns:
                val = big[J] * f + o
                if val != inp[i]:
                    inp[i] = val
                    changed = True
            return changed
        H = self._hist
        H0 = H[0]
        H1 = H[1] if len(H) > 1 else H0
        H2 = H[2] if len(H) > 2 else H1
        e0, e1, e2 = we
        i0, i1, i2 = wi
        end = self._end
        for i, J, f, o, earlier in u.conns_e:
            if earlier:
                raw = i0 * big[J] + i1 * H0[J] + i2 * H1[J]
            elif end is not None:
                raw = e0 * end[J] + e1 * H0[J] + e2 * H1[J]
            else:
                raw = e0 * H0[J] + e1 * H1[J] + e2 * H2[J]
            val = raw * f + o
            if val != inp[i]:
                inp[i] = val
                changed = True
        return changed

    def _step_unit(self, u, t, h):
        st = u.do_step(u.c, t, h, self._noset)
        if st > _WARNING:
            raise u.inst.fail("fmi2DoStep", st, t)
        if u.n_out:
            st = u.get_real(u.c, u.out_vr, u.n_out, u.out)
            if st > _WARNING:
                raise u.inst.fail("fmi2GetReal", st, t + h)
        if u.keep:
            u.step_in = u.inp[:]
            u.step_out = u.out[:]

    def _gauss_seidel(self, t, h):
        p, we, wi = self._weights(h)
        t1 = t + h
        for bunits, lp in self._blocks:
            for u in bunits:
                if u.n_in and self._inputs_for_step(u, p, we, wi):
                    self._set(u, t)
                self._step_unit(u, t, h)
                if lp is None and u.ft_earlier:
                    self._refresh(u, u.ft_earlier, t1)
            if lp is not None:
                self._solve_loop(lp, t1)
        self._sweep(t1, force_loops=False)

    def _jacobi(self, t, h):
        p, we, wi = self._weights(h)
        for u in self._units:
            if u.n_in and self._inputs_for_step(u, p, we, wi):
                self._set(u, t)
        for u in self._units:
            self._step_unit(u, t, h)
        self._sweep(t + h, force_loops=True)

    def _one_step(self, t, h):
        if self.algorithm == "jacobi":
            self._jacobi(t, h)
        else:
            self._gauss_seidel(t, h)

    def _macro_step(self, t, h):
        self._push_history(t)
        if not (self.extrapolation and len(self._hist_t) <= self.extrapolation
                and self._can_roll_back):
            self._one_step(t, h)
            return
        # Start-up: too few past values for order p.  Predict, then repeat the
        # step p times with the inputs interpolated through the predicted end
        # values, so that the first steps are as accurate as the later ones.
        saved = self._save(t)
        try:
            self._one_step(t, h)
            for _ in range(self.extrapolation):
                self._end = self._big[:]
                self._restore(saved, t)
                self._one_step(t, h)
        finally:
            self._end = None
            self._free_saved(saved)

    def _fast_plan(self):
        """Per unit, what the fast loops use, bound once: no attribute look-ups per call."""
        return [(u, u.c, u.set_real if u.n_in else None, u.in_vr, u.n_in, u.inp, u.conns,
                 u.do_step, u.get_real if u.n_out else None, u.out_vr, u.n_out, u.out, u.keep)
                for u in self._units]

    def _fast_gs_step(self, t, h):
        """Gauss-Seidel, p = 0, no loops: the hot path with everything bound locally.

        An input from a unit stepped earlier gets that unit's new value before
        this unit steps, so with p = 0 the feed-through outputs of a unit are
        consistent with such inputs after its step (no ``ft_earlier`` refresh);
        those fed by later units are refreshed in one pass at the end.
        """
        big = self._big
        for u, c, set_real, in_vr, n_in, inp, conns, do_step, get_real, out_vr, n_out, out, \
                keep in self._plan:
            if set_real is not None:
                changed = False
                for i, J, f, o in conns:
                    val = big[J] * f + o
                    if val != inp[i]:
                        inp[i] = val
                        changed = True
                if changed:
                    st = set_real(c, in_vr, n_in, inp)
                    if st > 1:
                        raise u.inst.fail("fmi2SetReal", st, t)
            st = do_step(c, t, h, 1)
            if st > 1:
                raise u.inst.fail("fmi2DoStep", st, t)
            if get_real is not None:
                st = get_real(c, out_vr, n_out, out)
                if st > 1:
                    raise u.inst.fail("fmi2GetReal", st, t + h)
            if keep:
                u.step_in = inp[:]
                u.step_out = out[:]
        for u in self._ft_order:
            self._refresh(u, u.ft_conns, t + h)

    def _fast_jacobi_step(self, t, h):
        """Jacobi, p = 0, no loops: every input from t_k, then every unit steps."""
        big = self._big
        plan = self._plan
        for u, c, set_real, in_vr, n_in, inp, conns, *_ in plan:
            if set_real is not None:
                changed = False
                for i, J, f, o in conns:
                    val = big[J] * f + o
                    if val != inp[i]:
                        inp[i] = val
                        changed = True
                if changed:
                    st = set_real(c, in_vr, n_in, inp)
                    if st > 1:
                        raise u.inst.fail("fmi2SetReal", st, t)
        for u, c, _s, _v, _n, inp, _c, do_step, get_real, out_vr, n_out, out, keep in plan:
            st = do_step(c, t, h, 1)
            if st > 1:
                raise u.inst.fail("fmi2DoStep", st, t)
            if get_real is not None:
                st = get_real(c, out_vr, n_out, out)
                if st > 1:
                    raise u.inst.fail("fmi2GetReal", st, t + h)
            if keep:
                u.step_in = inp[:]
                u.step_out = out[:]
        for u in self._ft_order:
            self._refresh(u, u.ft_conns, t + h)

    # ======================================================= implicit coupling
    def _implicit_setup(self):
        """Index the unknowns of the implicit step: every connected input of every unit."""
        self._islots = []  # (unit, input position, source slot J, factor, offset)
        self._iunits = []  # (unit, [positions of its inputs in the unknown vector])
        for u in self._units:
            if not u.n_in:
                continue
            ks = []
            for i, J, f, o in u.conns:
                ks.append(len(self._islots))
                self._islots.append((u, i, J, f, o))
            self._iunits.append((u, ks))
        self._ijac = None
        missing = [u.name for u, _ in self._iunits if not u.iface.can_get_set_state]
        if missing:
            raise CouplingError(
                "coupling 'implicit' repeats steps with fmi2GetFMUstate/fmi2SetFMUstate, but "
                "canGetAndSetFMUstate is false for " + ", ".join(map(repr, missing)))

    def _implicit_targets(self):
        big = self._big
        return np.array([big[J] * f + o for _u, _i, J, f, o in self._islots])

    def _implicit_step(self, t, h):
        """One implicit macro step: every unit steps with its inputs' values at ``t + h``.

        The unknowns ``z`` are the held values of all connected inputs; one
        evaluation ``g(z)`` steps every unit from its state at ``t`` with
        inputs ``z`` (a unit whose inputs did not change keeps its step) and
        maps the outputs at ``t + h`` through the connections. Newton on
        ``g(z) = z`` with a forward-difference Jacobian (one extra step of the
        one unit that reads the perturbed input, per unknown), kept between
        steps and renewed when a Newton step does not cut the residual
        tenfold, as for algebraic loops. At convergence every output at
        ``t + h`` is consistent with the inputs at ``t + h`` and no input is
        lagged: an absorber's inertia force (``m_eq dv/dt`` from its input
        ``v``) is that of the step it acts in, which an explicit step passes
        on one step late.

        A force that switches inside the step (a clutch engaging, Coulomb
        friction at a reversal) can leave ``g`` without a fixed point; the
        step then keeps the iterate with the smallest residual and is counted
        in ``loop_stats["coupling_unconverged"]`` (the first few, with time
        and input, in the result's messages under ``"master"``).
        """
        stats = self.loop_stats
        tol = self.loop_tol
        states = {}
        stepped = set()
        probed = set()  # units left stepped with a perturbed input by the Jacobian
        try:
            for u in self._units:
                if u.n_in:
                    states[u.name] = u.inst.get_state(t)
                else:  # its outputs do not depend on anything the iteration changes
                    self._step_unit(u, t, h)

            def evaluate(z, only=None):
                for u, ks in self._iunits:
                    if only is not None and u is not only:
                        continue
                    inp = u.inp
                    changed = u.name not in stepped or u.name in probed
                    probed.discard(u.name)
                    for k in ks:
                        val = z[k]
                        i = self._islots[k][1]
                        if val != inp[i]:
                            inp[i] = val
                            changed = True
                    if not changed:
                        continue
                    if u.name in stepped:
                        u.inst.set_state(states[u.name], t)
                    self._set(u, t)
                    self._step_unit(u, t, h)
                    stepped.add(u.name)
                stats["coupling_evaluations"] += 1
                return self._implicit_targets()

            # First guess: the values at t (units without inputs are at t + h already).
            z = self._implicit_targets()
            z[~np.isfinite(z)] = 0.0
            g = evaluate(z)
            r = g - z

            def converged(z, r):
                return _converged(z, r, tol)

            size = _max_abs
            best = (size(r), z)
            fresh = self._ijac is None
            it = stalled = 0
            while not converged(z, r) and it < self.loop_max_iter:
                it += 1
                if fresh or self._ijac is None:
                    def probe(zp, j):
                        u = self._islots[j][0]  # only the unit that reads input j steps
                        out = u.out[:]
                        gp = evaluate(zp, only=u)
                        u.out[:] = out  # the other columns see g(z), not this probe
                        probed.add(u.name)
                        return gp

                    self._ijac = _fd_jacobian(probe, z, g)
                    stats["coupling_jacobians"] += 1
                delta = _newton_delta(self._ijac, r)
                if delta is None:
                    if fresh:
                        break
                    fresh = True
                    continue
                # Backtracking: a force that switches (a clutch engaging, a direction
                # reversal) makes g only piecewise smooth.
                norm0, lam = size(r), 1.0
                while True:
                    zn = z + lam * delta
                    gn = evaluate(zn)
                    rn = gn - zn
                    if size(rn) < norm0 or lam < 0.05:
                        break
                    lam *= 0.5
                stats["coupling_iterations"] += 1
                if not size(rn) < norm0:
                    stalled += 1
                    if stalled >= 2:  # no descent even with a fresh Jacobian: a switch
                        break
                fresh = not size(rn) < 0.1 * norm0
                z, g, r = zn, gn, rn
                if size(r) < best[0]:
                    best = (size(r), z)
            if not converged(z, r):
                # No fixed point within the step: the held inputs cannot follow a switch
                # inside it. Keep the best iterate, count the step and say where it was.
                self._ijac = None
                z = best[1]
                g = evaluate(z)
                r = g - z
                k = int(np.argmax(np.abs(r)))
                u, i = self._islots[k][0], self._islots[k][1]
                stats["coupling_unconverged"] += 1
                if stats["coupling_unconverged"] <= 5:
                    self._coupling_notes.append(
                        f"t = {t:.9g} s: implicit coupling did not converge, kept the best "
                        f"iterate: {u.name}.{u.in_names[i]} = {z[k]:.6g}, its source gives "
                        f"{g[k]:.6g}")
            for u in self._units:
                if u.keep:
                    u.step_in = u.inp[:]
                    u.step_out = u.out[:]
        finally:
            for name, st in states.items():
                self._by_name[name].inst.free_state(st)

    # ========================================================== state (rollback)
    def _save(self, t):
        states = []
        try:
            for u in self._units:
                states.append((u, u.inst.get_state(t), u.inp[:]))
        except BaseException:
            for u, s, _ in states:
                u.inst.free_state(s)
            raise
        return {
            "units": states,
            "big": self._big[:],
            "hist": [list(x) for x in self._hist],
            "hist_t": list(self._hist_t),
            "ledger": self.ledger.snapshot() if self.ledger is not None else None,
        }

    def _restore(self, saved, t):
        for u, s, inp in saved["units"]:
            u.inst.set_state(s, t)
            u.inp[:] = inp
        self._big[:] = saved["big"]
        self._hist = [list(x) for x in saved["hist"]]
        self._hist_t = list(saved["hist_t"])
        if self.ledger is not None:
            self.ledger.restore(saved["ledger"])

    def _free_saved(self, saved):
        for u, s, _ in saved["units"]:
            u.inst.free_state(s)
        saved["units"] = []

    # ================================================================= runs
    def run(self, stop_time=None, progress=True, recorder=None):
        """Run the system from the start time to ``stop_time``.

        Parameters
        ----------
        stop_time : float, optional
            End time [s]; default ``system.stop_time``.
        progress : bool
            Show a progress bar on stderr when the run takes more than a few
            seconds.
        recorder : shockfmu.cosim.results.Recorder, optional
            Receives the communication points in chunks while the run goes on
            (to stream them to a file and summarise them without keeping
            them); default: a recorder that keeps them all, so the result has
            the arrays.

        Returns
        -------
        shockfmu.cosim.results.Result

        Raises
        ------
        CouplingError
            When a unit fails (:class:`~shockfmu.cosim.fmi.FMIStatusError`
            names the unit, the FMI call, the time and the unit's log
            messages), an algebraic loop does not converge, or the adaptive
            step falls below ``min_step``.  Every FMU is terminated and freed
            before the error propagates.
        ParameterError
            For an inadmissible stop time.
        """
        from shockfmu.cosim.results import ProgressBar, Recorder, Result, _uniform_step

        system = self.system
        t0 = float(self.start_time if self.start_time is not None else system.start_time or 0.0)
        t_end = stop_time if stop_time is not None else system.stop_time
        if t_end is None or not (math.isfinite(t_end) and t_end > t0):
            raise ParameterError(f"stop_time = {t_end!r} s: must be a finite number > start "
                                 f"time {t0:g} s")
        self._t0, self._t_end = t0, float(t_end)
        interfaces = None
        if not self.feedthrough:
            # Read every output right after its unit's step only, as libcosim's fixed-step
            # algorithm does: no unit is re-evaluated when its inputs change in between.
            interfaces = {}
            for c in system.components:
                iface = read_interface(c)
                interfaces[c.name] = dataclasses.replace(
                    iface, feedthrough={o: frozenset() for o in iface.feedthrough})
        graph = self.graph = DependencyGraph(system, interfaces)
        if self.algorithm == "adaptive":
            missing = [n for n, i in graph.interfaces.items() if not i.can_get_set_state]
            if missing:
                raise CouplingError(
                    "algorithm 'adaptive' rolls steps back with fmi2GetFMUstate/fmi2SetFMUstate, "
                    "but canGetAndSetFMUstate is false for " + ", ".join(map(repr, missing)))
        if self.algorithm == "adaptive" or not math.isclose(
                (t_end - t0) / self.step, round((t_end - t0) / self.step), rel_tol=0, abs_tol=1e-9):
            fixed = [n for n, i in graph.interfaces.items() if not i.can_handle_variable_step]
            if fixed:
                raise CouplingError(
                    "a variable communication step is needed, but "
                    "canHandleVariableCommunicationStepSize is false for " + ", ".join(fixed))
        self.loop_stats = {"solves": 0, "fixed_point_iterations": 0, "newton_iterations": 0,
                           "jacobians": 0, "evaluations": 0}
        if self.coupling == "implicit":
            self.loop_stats.update(coupling_evaluations=0, coupling_iterations=0,
                                   coupling_jacobians=0, coupling_unconverged=0)
        self._coupling_notes = []
        self._wcache = {}
        self._hist, self._hist_t = [], []
        self._end = None
        self._can_roll_back = all(i.can_get_set_state for i in graph.interfaces.values())
        pool = FMUPool()
        self.instances = pool.instances
        rec = recorder if recorder is not None else Recorder(keep=True, envelope=0)
        self._rec = rec
        self._partial = None
        wall0 = _time.perf_counter()
        bar = ProgressBar(t0, t_end, enabled=progress)
        try:
            self._compile(pool, graph)
            if self.coupling == "implicit":
                self._implicit_setup()
            for u in self._units:
                u.inst.enter_initialization(t0)
            for u in self._units:
                u.inst.exit_initialization(t0)
            self._initialize(t0)
            if self.ledger is not None:
                self.ledger.start(self._big)
            inputs = [(f"{c.end_element}.{c.end_connector}",
                       self._index[(c.start_element, c.start_connector)], c.factor, c.offset,
                       graph.interfaces[c.end_element].unit_of(c.end_connector))
                      for c in system.connections]
            rec.begin(self._names, self._units_of, inputs, t0, float(t_end),
                      _uniform_step(self.algorithm, self.step))
            self._chunk_t = np.empty(rec.chunk_rows)
            self._chunk = np.empty((rec.chunk_rows, len(self._names)))
            self._chunk_n = 0
            self._record(t0)
            if self.algorithm == "adaptive":
                steps, rejected = self._run_adaptive(t0, float(t_end), bar)
            else:
                steps, rejected = self._run_fixed(t0, float(t_end), bar)
            self._flush()
            wall = _time.perf_counter() - wall0
            messages = {n: [m for m in i.messages] for n, i in pool.instances.items()
                        if i.messages}
            if self._coupling_notes:
                n_bad = self.loop_stats["coupling_unconverged"]
                messages["master"] = self._coupling_notes + (
                    [f"... {n_bad - len(self._coupling_notes)} more"]
                    if n_bad > len(self._coupling_notes) else [])
            times, values = rec.arrays()
            parameters = {}
            for comp in system.components:
                iface = graph.interfaces[comp.name]
                par = {n: info[4] for n, info in iface.variables.items()
                       if info[2] == "parameter"}
                par.update(comp.parameters)
                parameters[comp.name] = par
            ledger = self.ledger.report(rec.first_last()) if self.ledger is not None else None
        finally:
            self._stop[0] = False
            self._chunk = self._chunk_t = None
            bar.close()
            pool.close()
            self.shutdown_errors = pool.shutdown_errors
        return Result(
            system=system.name, time=times, values=values, units=dict(rec.units),
            algorithm=self.algorithm, step=self.step, extrapolation=self.extrapolation,
            tol=self.tol, accepted_steps=steps, rejected_steps=rejected,
            step_sizes=np.diff(times) if len(times) > 1 else np.zeros(0),
            ledger=ledger, order=list(graph.order),
            loops=[lp.describe() for lp in graph.loops], loop_stats=dict(self.loop_stats),
            wall_time=wall, messages=messages, parameters=parameters,
            partial=self._partial, recording=rec,
        )

    # ------------------------------------------------------------ recording
    def _record(self, t, row=None):
        """Append the communication point ``t`` (``row``, default the output buffer)."""
        i = self._chunk_n
        self._chunk[i] = self._big_np if row is None else row
        self._chunk_t[i] = t
        self._chunk_n = i + 1
        if i + 1 == len(self._chunk_t):
            self._flush()

    def _flush(self):
        """Hand the collected points to the recorder."""
        n = self._chunk_n
        if n:
            self._rec.write(self._chunk_t[:n], self._chunk[:n])
            self._chunk_n = 0

    def _stopped(self, t):
        """Note that the run stops at ``t`` on request (see :meth:`request_stop`)."""
        self._partial = (f"interrupted at t = {t:.6g} s of {self._t_end:g} s; the figures "
                         "cover the steps done before")

    def _run_fixed(self, t0, t_end, bar):
        h = self.step
        n = int(math.floor((t_end - t0) / h + 1e-9))
        last = t_end - (t0 + n * h)
        extra = 1 if last > 1e-9 * max(1.0, abs(t_end)) else 0
        self._noset = 1  # a fixed-step run never rolls back
        ledger = self.ledger
        fast = self.extrapolation == 0 and not self._loops
        self._ft_order = self._feedthrough_order() if fast else []
        self._plan = self._fast_plan() if fast else []
        if self.coupling == "implicit":
            self._noset = 0  # the implicit step rolls units back
            step = self._implicit_step
        elif fast:
            step = self._fast_jacobi_step if self.algorithm == "jacobi" else self._fast_gs_step
        else:
            step = self._macro_step
        big_np = self._big_np
        check = 256
        stop = self._stop
        chunk, chunk_t = self._chunk, self._chunk_t
        size = len(chunk_t)
        i = self._chunk_n
        done = 0
        for k in range(n):
            t = t0 + k * h
            if stop[0]:
                self._stopped(t)
                break
            step(t, h)
            chunk[i] = big_np
            chunk_t[i] = t + h
            i += 1
            if i == size:
                self._chunk_n = i
                self._flush()
                i = 0
            done = k + 1
            if ledger is not None:
                ledger.step(h)
            if k % check == 0:
                bar.update(t + h)
        self._chunk_n = i
        if extra and done == n:
            if stop[0]:
                self._stopped(t0 + n * h)
            else:
                (self._implicit_step if self.coupling == "implicit" else self._macro_step)(
                    t0 + n * h, last)
                self._record(t_end)
                done += 1
                if ledger is not None:
                    ledger.step(last)
        bar.update(t0 + done * h if done <= n else t_end)
        return done, 0

    def _doubling_error(self, yc, yf, scale):
        """Largest ``|yf - yc| / (atol + tol s)`` over the compared outputs.

        ``s`` of an output is the largest magnitude reached so far (this step
        included) by any compared output with the same unit.
        """
        s = np.maximum(scale, np.maximum(np.abs(yf), np.abs(yc)))
        s = np.array([s[g].max() for g in self._scale_groups])
        return float(np.max(np.abs(yf - yc) / (self.atol + self.tol * s)))

    def _run_adaptive(self, t0, t_end, bar):
        self._noset = 0
        q = 1 if self.extrapolation == 0 else 2
        k_exp = 1.0 / (q + 1)
        richardson = 2.0 ** q - 1.0
        use_doubling = self.error_estimate in ("doubling", "both")
        use_energy = self.error_estimate in ("energy", "both") and self.ledger is not None
        if self.error_estimate == "energy" and self.ledger is None:
            raise CouplingError("error_estimate 'energy' needs force-velocity bonds (an absorber "
                                "with input v and output F connected to a vehicle unit); "
                                "this system has none")
        coupled = self._coupled
        scale = np.zeros(len(coupled))
        pscale = [0.0] * (len(self.ledger.bonds) if self.ledger is not None else 0)
        big = self._big
        stop = self._stop
        t, h = t0, self.step
        err_prev = 1.0
        accepted = rejected = 0
        eps = 1e-12 * max(1.0, abs(t_end))
        while t < t_end - eps:
            if stop[0]:
                self._stopped(t)
                break
            H = min(h, self.max_step, t_end - t)
            if t_end - (t + H) < self.min_step:
                H = t_end - t
            saved = self._save(t)
            failure = None
            err = 0.0
            mid = None
            try:
                if use_doubling:
                    self._macro_step(t, H)
                    yc = np.array([big[J] for J in coupled])
                    self._restore(saved, t)
                    self._macro_step(t, 0.5 * H)
                    if self.ledger is not None:
                        e1 = self.ledger.step(0.5 * H)
                    mid = self._big_np.copy()
                    self._macro_step(t + 0.5 * H, 0.5 * H)
                    if self.ledger is not None:
                        e2 = self.ledger.step(0.5 * H)
                    yf = np.array([big[J] for J in coupled])
                    if len(coupled):
                        err = self._doubling_error(yc, yf, scale) / richardson
                    energy = [(a1 + a2, v1 + v2) for (a1, v1), (a2, v2) in zip(e1, e2)] \
                        if self.ledger is not None else []
                else:
                    self._macro_step(t, H)
                    energy = self.ledger.step(H) if self.ledger is not None else []
                    yf = np.array([big[J] for J in coupled])
                if use_energy:
                    # Each bond's residual against the energy the bond would carry in this
                    # step at the largest power seen so far: near a reversal or a clutch
                    # release it carries almost none, and a residual measured against that
                    # shrinks the steps there for nothing.
                    for k, (ea, ev) in enumerate(energy):
                        p_big = max(pscale[k], abs(ea) / H, abs(ev) / H)
                        e = abs(ea - ev) / (self.energy_atol + self.tol * p_big * H)
                        err = max(err, e)
                if not math.isfinite(err):
                    err = math.inf
            except FMIStatusError as exc:
                if exc.status != _DISCARD:
                    self._free_saved(saved)
                    raise
                failure, err = exc, math.inf  # the unit refused the step: try a smaller one
            except CouplingError as exc:  # an algebraic loop that did not converge
                failure, err = exc, math.inf
            if err <= 1.0:
                self._free_saved(saved)
                for k, (ea, ev) in enumerate(energy):
                    pscale[k] = max(pscale[k], abs(ea) / H, abs(ev) / H)
                t = t + H
                if mid is not None:
                    self._record(t - 0.5 * H, mid)
                self._record(t)
                if len(coupled):
                    scale = np.maximum(scale, np.abs(yf))
                accepted += 1
                e = max(err, 1e-10)
                fac = self.safety * e ** (-0.7 * k_exp) * max(err_prev, 1e-10) ** (0.4 * k_exp)
                h = H * min(5.0, max(0.2, fac))
                err_prev = e
                bar.update(t)
                continue
            # Rejected: roll back and retry with a smaller step.
            self._restore(saved, t)
            self._free_saved(saved)
            rejected += 1
            if H <= self.min_step * (1.0 + 1e-9):
                why = (str(failure) if failure is not None
                       else f"error estimate {err:.3g} > 1 (tol = {self.tol:g})")
                raise CouplingError(
                    f"adaptive step rejected at t = {t:.9g} s with the smallest step "
                    f"h = {H:.3g} s: {why}")
            fac = 0.25 if failure is not None else max(0.2, self.safety * err ** (-k_exp))
            h = max(self.min_step, H * min(fac, 0.9))
        return accepted, rejected
