"""Explicit coupling: Gauss-Seidel and Jacobi macro steps with held (extrapolated) inputs.

One macro step ``t_k -> t_k + h``:

1. *Gauss-Seidel*: the units step one after the other in the graph's order;
   an input from a unit that has already stepped gets that unit's new value
   (``p = 0``) or the step mean of the polynomial through its new and old
   values; an input from a unit not yet stepped gets the step mean of the
   extrapolating polynomial of order ``p``
   (:mod:`shockfmu.cosim.extrapolation`).  *Jacobi*: every input is
   extrapolated from ``t_k`` and earlier, then every unit steps.
2. Consistency at ``t_{k+1}``: feed-through outputs are brought to the
   inputs at ``t_{k+1}`` and algebraic loops solved
   (:meth:`shockfmu.cosim.plan.Plan.sweep`).

With ``p = 0``, no loop and no rollback, a fixed-step run takes its steps in
batches through the C kernel (:mod:`shockfmu.cosim.schemes.kernel`): the same
FMI calls with the same values, one ordered pass replacing the repeated sweep
(:meth:`~shockfmu.cosim.plan.Plan.feedthrough_order`).
"""

from __future__ import annotations

from shockfmu.cosim.extrapolation import hold_weights
from shockfmu.cosim.plan import RAMPED
from shockfmu.cosim.schemes import kernel

__all__ = ["ExplicitStepper"]

WEIGHT_CACHE_SIZE = 64
"""Hold-weight sets kept (one per step size and history spacing); a variable step
makes new ones, so the cache is cleared beyond this."""
ROUGH = 1.0
"""An extrapolated source is *rough at the step* when a straight line through its last two
values missed its next one by more than its change over the step, summed over the run
(:meth:`ExplicitStepper.rough`): holding its value then predicted it better than
extrapolating did. A source smooth at the step misses by ``O(h / T)`` of its change, ``T``
its time scale (the viscous car's force at 0.1 ms: 0.02). A force that jumps from step to
step (a clutch's engagements, the report of a rigidly driven inertia) misses by about all
of it (at 0.1 ms the front forces of the shipped clutch cars and the rack-pinion car's: 1.05
to 1.5; the semi-active car's and the full car's rear ones 0.3 to 0.5), a rate that is
constant between jumps (the road's) by twice it. With extrapolation 1 the travel and E_mech
errors of those cars are 1.9 to 25 times those of holding
(``tests/cosim/test_extrapolation_rough.py``)."""


class ExplicitStepper:
    """Fixed-order explicit macro steps of a plan.

    Parameters
    ----------
    plan : shockfmu.cosim.plan.Plan
        The compiled plan.
    algorithm : {"gauss-seidel", "jacobi", "adaptive"}
        ``"adaptive"`` steps as Gauss-Seidel.
    extrapolation : int
        Order ``p`` of the held inputs (0, 1, 2).
    can_roll_back : bool
        Whether every unit can save and restore its state (the start-up
        correction of ``p > 0`` needs it).
    """

    def __init__(self, plan, algorithm, extrapolation, can_roll_back):
        self.plan = plan
        self.jacobi = algorithm == "jacobi"
        self.p = int(extrapolation)
        self.can_roll_back = can_roll_back
        self.end = None  # predicted end values during a start-up correction
        self._wcache = {}
        # A ramped pair fed by a unit that steps earlier needs the source's value at the
        # start of the step (Plan.mark_start): at order 0, and at the first steps of an
        # order p > 0, which hold as order 0 until there is history.
        self.marks = any(u.ramp_earlier for u in plan.units)
        self.simple = self.p == 0 and not plan.loops and not self.marks
        if self.p:
            # Inputs held at the source's value because the extrapolation left their range.
            plan.stats.setdefault("extrapolation_held", 0)
        # The extrapolated sources (output J -> the inputs it feeds), and per source the
        # sums of |next value - straight line through the last two| and of |change|.
        feeds = {}
        if self.p:
            for u in plan.units:
                for c in u.conns:
                    if not c.earlier and c.ramp != RAMPED:
                        feeds.setdefault(c.J, []).append(f"{u.name}.{u.in_names[c.i]}")
        self._feeds = feeds
        self._watched = sorted(feeds)
        self._miss = [0.0] * len(self._watched)
        self._change = [0.0] * len(self._watched)

    def batch(self, capacity):
        """The C kernel's batches of fixed steps for this plan, or None.

        Parameters
        ----------
        capacity : int
            The most steps of one batch.

        Returns
        -------
        shockfmu.cosim.schemes.kernel.KernelSteps or None
            None unless ``p = 0``, there is no loop, no ramped pair fed by an
            earlier unit and no rollback (:attr:`simple`), or when the kernel
            cannot be compiled here: then the run calls :meth:`step`.
        """
        function = kernel.library() if self.simple and self.plan.noset == 1 else None
        if function is None:
            return None
        return kernel.KernelSteps(self.plan, self.jacobi, self.plan.feedthrough_order(),
                                  function, capacity)

    # ------------------------------------------------------------- weights
    def weights(self, h):
        """Hold weights for this step: ``(p_eff, extrapolating, interpolating)``.

        During a start-up correction (:attr:`end` set) the "extrapolating"
        weights interpolate through the predicted end values as well.

        Parameters
        ----------
        h : float
            Step size [s].

        Returns
        -------
        tuple
            Effective order and two triples of weights [-].
        """
        plan = self.plan
        corrector = self.end is not None
        n_past = len(plan.history_t)
        p = min(self.p, n_past if corrector else n_past - 1)
        if p <= 0:
            return 0, (1.0, 0.0, 0.0), (1.0, 0.0, 0.0)
        tk = plan.history_t[0]
        past = [tj - tk for tj in plan.history_t[: p + 1]]
        key = (p, h, tuple(past), corrector)
        w = self._wcache.get(key)
        if w is None:
            wi = hold_weights([h] + past[:p], h)
            we = wi if corrector else hold_weights(past, h)
            w = (p, tuple(we) + (0.0,) * (3 - len(we)), tuple(wi) + (0.0,) * (3 - len(wi)))
            if len(self._wcache) > WEIGHT_CACHE_SIZE:
                self._wcache.clear()
            self._wcache[key] = w
        return w

    def hold(self, u, p, we, wi):
        """Set the held input values of ``u`` for this step.

        An extrapolated value outside the input's declared ``min``/``max``
        is replaced by the source's current value (what order 0 holds) and
        counted in ``stats["extrapolation_held"]``.  A ramped input
        (:data:`~shockfmu.cosim.plan.RAMPED`) is held at its source's value
        at the start of the step and its rate at the rate's mean over the
        step (order 0: the mean of the values at the start and now).

        Parameters
        ----------
        u : shockfmu.cosim.plan.Unit
            The unit.
        p : int
            Effective order (0: current source values).
        we, wi : tuple of float
            Extrapolating and interpolating weights [-].

        Returns
        -------
        bool
            Whether any input value changed.
        """
        plan = self.plan
        big = plan.big
        if p == 0:
            if not u.ramp_earlier:
                return u.take(big)
            changed = u.take(big, u.plain)
            inp, start = u.inp, plan.start
            for c in u.ramp_earlier:
                val = c.start_value(start[c.J], big[c.J])
                if val != inp[c.i]:
                    inp[c.i] = val
                    changed = True
            return changed
        inp = u.inp
        H = plan.history
        H0 = H[0]
        H1 = H[1] if len(H) > 1 else H0
        H2 = H[2] if len(H) > 2 else H1
        e0, e1, e2 = we
        i0, i1, i2 = wi
        end = self.end
        changed = False
        for c in u.conns:
            J = c.J
            if c.ramp == RAMPED:  # ramped by the unit from its value at the start
                raw = H0[J]
            elif c.earlier:
                raw = i0 * big[J] + i1 * H0[J] + i2 * H1[J]
            elif end is not None:
                raw = e0 * end[J] + e1 * H0[J] + e2 * H1[J]
            else:
                raw = e0 * H0[J] + e1 * H1[J] + e2 * H2[J]
            val = c.apply(raw)
            if not c.lo <= val <= c.hi:
                # Beyond the input's declared range (a polynomial through a jump of the
                # source overshoots): the source's value itself, as order 0 holds it.
                val = c.apply(big[J])
                plan.stats["extrapolation_held"] += 1
            if val != inp[c.i]:
                inp[c.i] = val
                changed = True
        return changed

    # --------------------------------------------------------------- steps
    def _gauss_seidel(self, t, h):
        plan = self.plan
        p, we, wi = self.weights(h)
        t1 = t + h
        for bunits, lp in plan.blocks:
            for u in bunits:
                if u.n_in and self.hold(u, p, we, wi):
                    plan.set_inputs(u, t)
                plan.step_unit(u, t, h)
                if lp is None and u.ft_earlier:
                    plan.refresh(u, u.ft_earlier, t1)
            if lp is not None:
                plan.solve_loop(lp, t1)
        plan.sweep(t1, force_loops=False)

    def _jacobi(self, t, h):
        plan = self.plan
        p, we, wi = self.weights(h)
        for u in plan.units:
            if u.n_in and self.hold(u, p, we, wi):
                plan.set_inputs(u, t)
        for u in plan.units:
            plan.step_unit(u, t, h)
        plan.sweep(t + h, force_loops=True)

    def _one_step(self, t, h):
        if self.jacobi:
            self._jacobi(t, h)
        else:
            self._gauss_seidel(t, h)

    def step(self, t, h):
        """One macro step from ``t`` over ``h`` (any order, loops, variable ``h``).

        While there are too few past values for order ``p`` (and the units
        can roll back), the step is predicted and then repeated ``p`` times
        with the inputs interpolated through the predicted end values, so
        that the first steps are as accurate as the later ones.

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Step size [s].
        """
        plan = self.plan
        plan.push_history(t, self.p)
        if self.marks and (self.p == 0 or len(plan.history_t) <= self.p):
            plan.mark_start()  # order 0 holds here (p > 0: until there is history)
        if not (self.p and len(plan.history_t) <= self.p and self.can_roll_back):
            self._one_step(t, h)
            if self._watched:
                self._measure(h)
            return
        saved = plan.save(t)
        try:
            self._one_step(t, h)
            for _ in range(self.p):
                self.end = plan.big[:]
                plan.restore(saved, t)
                self._one_step(t, h)
        finally:
            self.end = None
            plan.free_saved(saved)

    def _measure(self, h):
        """Add this step's straight-line miss and change of every extrapolated source."""
        plan = self.plan
        if len(plan.history) < 2:
            return
        dt = plan.history_t[0] - plan.history_t[1]
        if not dt > 0.0:
            return
        r = h / dt
        H0, H1, big = plan.history[0], plan.history[1], plan.big
        miss, change = self._miss, self._change
        for k, J in enumerate(self._watched):
            y0 = H0[J]
            d = big[J] - y0
            change[k] += abs(d)
            miss[k] += abs(d - r * (y0 - H1[J]))

    def rough(self):
        """The extrapolated sources that are rough at the step (:data:`ROUGH`).

        Returns
        -------
        list of tuple
            ``(output, ratio, inputs)``: the source's name, its straight-line miss over its
            change (summed over the steps so far) [-], and the inputs it feeds; largest
            ratio first.
        """
        names = self.plan.names
        out = [(names[J], self._miss[k] / self._change[k], self._feeds[J])
               for k, J in enumerate(self._watched)
               if self._change[k] > 0.0 and self._miss[k] > ROUGH * self._change[k]]
        return sorted(out, key=lambda r: -r[1])
