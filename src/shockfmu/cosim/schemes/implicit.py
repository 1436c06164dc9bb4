"""Implicit coupling: every unit steps with its inputs' values at the end of the step.

The unknowns ``z`` are the held values of all connected inputs; one
evaluation ``g(z)`` steps every unit from its state at ``t`` with inputs
``z`` (a unit whose inputs did not change keeps its step) and maps the
outputs at ``t + h`` through the connections.  Newton on ``g(z) = z``
(:mod:`shockfmu.cosim.newton`) with a forward-difference Jacobian (one extra
step of the one unit that reads the perturbed input, per unknown), kept
between steps and renewed when a Newton step does not cut the residual
tenfold.  A ramped pair (:data:`shockfmu.cosim.plan.RAMPED`: a unit that ramps
an input by its rate over the step) keeps the value at the start of the step
and the rate at its mean.  At convergence every output at ``t + h`` is
consistent with the inputs at ``t + h`` and no input is lagged: an absorber's
inertia force (``m_eq dv/dt`` from its input ``v``) is that of the step it acts
in, which an explicit step passes on one step late.

A switch inside the step (a one-way clutch engaging or releasing) can leave
``g`` without a fixed point.  Such a step is rolled back and taken by the
explicit scheme instead (:class:`~shockfmu.cosim.schemes.explicit.ExplicitStepper`,
order 0): a consistent step with the explicit scheme's error.  Keeping the
iterate with the smallest residual instead holds a force on a unit that its
source did not give for the whole step; such steps cover a fixed stretch of
time around each switch, so their number grows as ``1/h`` and the run did not
converge (``tests/cosim/test_implicit_switch.py``).
"""

from __future__ import annotations

import numpy as np

from shockfmu.cosim.newton import (RENEW_JACOBIAN, converged, fd_jacobian, max_abs,
                                   newton_delta)
from shockfmu.cosim.schemes.explicit import ExplicitStepper
from shockfmu.errors import CouplingError

__all__ = ["IMPLICIT_MIN_DAMPING", "ImplicitStepper", "NOTES_KEPT"]

IMPLICIT_MIN_DAMPING = 0.05
"""Smallest step fraction of the backtracking line search; coarser than the loop
solver's, since a switch inside the step can leave no descent direction at all."""

STALLED_ITERATIONS = 2
"""Newton iterations without descent, even with a fresh Jacobian, after which the step
is taken as having no fixed point (a switch inside it)."""

NOTES_KEPT = 5
"""Unconverged steps described in the result's messages (the rest are counted)."""


class ImplicitStepper:
    """Implicit macro steps of a plan (fixed step, rollback by FMU state).

    Parameters
    ----------
    plan : shockfmu.cosim.plan.Plan
        The compiled plan.
    algorithm : {"gauss-seidel", "jacobi"}
        The explicit scheme that takes a step without a fixed point.
    """

    def __init__(self, plan, algorithm="gauss-seidel"):
        self.plan = plan
        self.algorithm = algorithm
        self.explicit = None  # built at the first step without a fixed point
        self.slots = []  # (unit, Connection) of every unknown
        self.by_unit = []  # (unit, [positions of its inputs in z])
        for u in plan.units:
            if not u.n_in:
                continue
            ks = []
            for c in u.conns:
                ks.append(len(self.slots))
                self.slots.append((u, c))
            self.by_unit.append((u, ks))
        self.jacobian = None
        self.notes = []
        # Ramped pairs: the value at its start, the rate at its mean (Plan.mark_start).
        self.ramped = [(k, c) for k, (_u, c) in enumerate(self.slots) if c.ramp]
        # The inputs' declared ranges: the line search keeps every iterate inside them.
        self.lo = np.array([c.lo for _u, c in self.slots])
        self.hi = np.array([c.hi for _u, c in self.slots])
        missing = [u.name for u, _ in self.by_unit if not u.iface.can_get_set_state]
        if missing:
            raise CouplingError(
                "coupling 'implicit' repeats steps with fmi2GetFMUstate/fmi2SetFMUstate, but "
                "canGetAndSetFMUstate is false for " + ", ".join(map(repr, missing)))
        plan.stats.update(coupling_evaluations=0, coupling_iterations=0,
                          coupling_jacobians=0, coupling_unconverged=0)
        plan.noset = 0  # units are rolled back

    def targets(self):
        """The input values the sources give now (a ramped pair: its value at the step's start,
        its rate the mean of the start and now).

        Returns
        -------
        numpy.ndarray
            One per unknown [input units].
        """
        big = self.plan.big
        z = np.array([c.apply(big[c.J]) for _u, c in self.slots])
        start = self.plan.start
        for k, c in self.ramped:
            z[k] = c.start_value(start[c.J], big[c.J])
        return z

    def step(self, t, h):
        """One implicit macro step from ``t`` over ``h``.

        A force that switches inside the step (a clutch engaging, Coulomb
        friction at a reversal) can leave ``g`` without a fixed point; every
        unit is then rolled back and the step taken explicitly (the
        algorithm's explicit step at order 0), counted in
        ``stats["coupling_unconverged"]`` (the first :data:`NOTES_KEPT`, with
        time and input, in :attr:`notes`).

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Step size [s].
        """
        plan = self.plan
        stats = plan.stats
        tol = plan.loop_tol
        stepped = set()
        probed = set()  # units left stepped with a perturbed input by the Jacobian
        if self.ramped:
            plan.mark_start()
        # Every unit, the buffer and the ledger at t: the iteration rolls the units with
        # inputs back, a step without a fixed point all of them.
        saved = plan.save(t)
        states = {u.name: st for u, st, _inp in saved["units"]}
        try:
            for u in plan.units:
                if not u.n_in:  # its outputs do not depend on anything the iteration changes
                    plan.step_unit(u, t, h)

            def evaluate(z, only=None):
                for u, ks in self.by_unit:
                    if only is not None and u is not only:
                        continue
                    inp = u.inp
                    changed = u.name not in stepped or u.name in probed
                    probed.discard(u.name)
                    for k in ks:
                        val = z[k]
                        i = self.slots[k][1].i
                        if val != inp[i]:
                            inp[i] = val
                            changed = True
                    if not changed:
                        continue
                    if u.name in stepped:
                        u.inst.set_state(states[u.name], t)
                    plan.set_inputs(u, t)
                    plan.step_unit(u, t, h)
                    stepped.add(u.name)
                stats["coupling_evaluations"] += 1
                return self.targets()

            # First guess: the values at t (units without inputs are at t + h already).
            z = self.targets()
            z[~np.isfinite(z)] = 0.0
            g = evaluate(z)
            r = g - z
            fresh = self.jacobian is None
            it = stalled = 0
            while not converged(z, r, tol) and it < plan.loop_max_iter:
                it += 1
                if fresh or self.jacobian is None:
                    def probe(zp, j):
                        u = self.slots[j][0]  # only the unit that reads input j steps
                        out = u.out[:]
                        gp = evaluate(zp, only=u)
                        u.out[:] = out  # the other columns see g(z), not this probe
                        probed.add(u.name)
                        return gp

                    self.jacobian = fd_jacobian(probe, z, g)
                    stats["coupling_jacobians"] += 1
                delta = newton_delta(self.jacobian, r)
                if delta is None:
                    if fresh:
                        break
                    fresh = True
                    continue
                # Backtracking: a force that switches (a clutch engaging, a direction
                # reversal) makes g only piecewise smooth.
                # An iterate outside an input's declared range (a load resistance below
                # zero) is shortened like one that does not descend; none inside: stay.
                norm0, lam = max_abs(r), 1.0
                while True:
                    zn = z + lam * delta
                    inside = bool(np.all((zn >= self.lo) & (zn <= self.hi)))
                    if inside:
                        gn = evaluate(zn)
                        rn = gn - zn
                        if max_abs(rn) < norm0:
                            break
                    if lam < IMPLICIT_MIN_DAMPING:
                        if not inside:
                            zn, gn, rn = z, g, r
                        break
                    lam *= 0.5
                stats["coupling_iterations"] += 1
                if not max_abs(rn) < norm0:
                    stalled += 1
                    if stalled >= STALLED_ITERATIONS:
                        break
                fresh = not max_abs(rn) < RENEW_JACOBIAN * norm0
                z, g, r = zn, gn, rn
            if not converged(z, r, tol):
                # No fixed point within the step: the held inputs cannot follow a switch
                # inside it. Take the step explicitly from the start (consistent, with the
                # explicit scheme's error), count it and say where the residual was.
                self.jacobian = None
                k = int(np.argmax(np.abs(r)))  # of the last iterate
                u, c = self.slots[k]
                note = (f"t = {t:.9g} s: no fixed point of the implicit step (a switch inside "
                        f"it; {u.name}.{u.in_names[c.i]} = {z[k]:.6g} held, its source gives "
                        f"{g[k]:.6g}): stepped explicitly ({self.algorithm})")
                plan.restore(saved, t)
                if self.explicit is None:
                    self.explicit = ExplicitStepper(plan, self.algorithm, 0, True)
                self.explicit.step(t, h)
                stats["coupling_unconverged"] += 1
                if stats["coupling_unconverged"] <= NOTES_KEPT:
                    self.notes.append(note)
            else:
                for u in plan.units:
                    if u.keep:
                        u.remember_step()
        finally:
            plan.free_saved(saved)
