"""Adaptive coupling: Gauss-Seidel macro steps whose size a PI controller chooses.

The error estimate is *step doubling* (one step of ``H`` against two of
``H/2``, rolling every unit back with ``fmi2GetFMUstate``/``fmi2SetFMUstate``)
or the *energy residual* of the force-velocity power bonds
(``|int F v_used - int F_used v|``, see :mod:`shockfmu.cosim.ledger`), or
both.  A rejected step is rolled back and repeated with a smaller ``H``.

Step doubling compares the outputs without direct feed-through (the units'
states), each against the largest magnitude reached so far by the compared
outputs of its unit of measure: a feed-through output jumps with its inputs
(a force at a clutch engagement, a tire force under a road that starts away
from the wheel), and such a jump is no step error; its effect reaches the
states of the units it feeds.

Symbols
-------
H : the step tried [s];  err : the scaled error estimate (accept if <= 1)
q : order of the coupling error (1 for zero-order hold, 2 with extrapolation)
k = 1 / (q + 1) : the controller's exponent unit
"""

from __future__ import annotations

import math

import numpy as np

from shockfmu.cosim.fmi import FMIStatusError
from shockfmu.cosim.plan import DISCARD
from shockfmu.errors import CouplingError

__all__ = ["ERROR_ESTIMATES", "AdaptiveStepper", "compared_outputs", "doubling_error",
           "is_jump", "reject_factor", "step_factor"]

ERROR_ESTIMATES = ("doubling", "energy", "both")

SAFETY = 0.9
"""Default safety factor: the next step aims at 0.9 of the size the estimate allows."""
PROPORTIONAL = 0.7
"""Exponent of the current error in the PI controller, in units of ``k``."""
INTEGRAL = 0.4
"""Exponent of the previous error in the PI controller, in units of ``k``: damps the
oscillation of a pure ``err^-k`` controller."""
MAX_GROWTH = 5.0
"""Largest factor by which an accepted step lets the next one grow."""
MIN_SHRINK = 0.2
"""Smallest factor to which one step may shrink the next (accepted or rejected)."""
MAX_AFTER_REJECT = 0.9
"""A rejected step is retried at most this fraction of its size, even if the estimate
says it nearly passed."""
FAILURE_SHRINK = 0.25
"""A step a unit refused (fmi2Discard) or whose loop did not converge is retried at this
fraction of its size: there is no error estimate to scale by."""
ERROR_FLOOR = 1e-10
"""Smallest error the controller divides by (an exact step would ask for infinite growth)."""
JUMPS_NOTED = 5
"""Steps accepted across a jump that are described in the result's messages (the rest are
counted in ``stats["adaptive_jumps"]``)."""


def is_jump(err, H, last):
    """Whether a step rejected at the smallest step straddles a jump rather than a step error.

    A step error of the coupling falls with the step as ``H^(q + 1)`` (``q >= 1``),
    by at least ``(H / H_prev)^2`` from one attempt to the next. Across a jump the
    difference between one step of ``H`` and two of ``H/2`` falls slower: not at all
    for a jump of a state (a compliant clutch's wound-up energy booked as loss when
    the velocity reverses, on one side of the reversal and not on the other), and
    as ``H`` for a jump of a force inside the step (a clutch that switches, a contact
    that closes), which the two runs apply at different instants, so that the
    states it drives differ by the jump times a part of the step. Here: the estimate
    fell by less than ``(H / H_prev)^1.5``, between the two.

    Parameters
    ----------
    err : float
        Scaled error of the attempt at the smallest step [-].
    H : float
        Its step [s].
    last : tuple or None
        ``(H_prev, err_prev)`` of the attempt rejected before it in the same step
        ([s], [-]); ``None`` when it is the first.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_jump(6.0e3, 1e-7, (2.9e-7, 6.0e3))  # the same difference at a third of the step
    True
    >>> is_jump(1.30, 1e-7, (1.08e-7, 1.41))  # fell as the step: a force that jumps
    True
    >>> is_jump(2.0, 1e-7, (4e-7, 40.0))  # fell 20-fold for a step 4 times smaller
    False
    >>> is_jump(2.0, 1e-7, None)  # nothing to compare with: no
    False
    """
    if last is None or not math.isfinite(err):
        return False
    H_prev, err_prev = last
    return H < H_prev and err >= err_prev * (H / H_prev) ** 1.5


def step_factor(err, err_prev, k, safety=SAFETY):
    """Factor for the next step after an accepted one: a PI controller.

    Parameters
    ----------
    err : float
        Scaled error of the step just accepted [-] (<= 1).
    err_prev : float
        Scaled error of the step accepted before [-].
    k : float
        Exponent unit ``1 / (q + 1)`` [-].
    safety : float
        Safety factor [-].

    Returns
    -------
    float
        ``H_next / H`` [-], within [:data:`MIN_SHRINK`, :data:`MAX_GROWTH`].

    Examples
    --------
    >>> step_factor(1.0, 1.0, 0.5)  # on target: only the safety factor
    0.9
    >>> step_factor(0.0, 1e-3, 0.5)  # an exact step grows by the largest factor
    5.0
    >>> round(step_factor(1.0, 1e-2, 0.5), 3)  # the error grew a hundredfold: shrink
    0.358
    """
    fac = (safety * max(err, ERROR_FLOOR) ** (-PROPORTIONAL * k)
           * max(err_prev, ERROR_FLOOR) ** (INTEGRAL * k))
    return min(MAX_GROWTH, max(MIN_SHRINK, fac))


def reject_factor(err, k, failed, safety=SAFETY):
    """Factor for the retry of a rejected step.

    Parameters
    ----------
    err : float
        Scaled error of the rejected step [-] (> 1, ``inf`` for a failure).
    k : float
        Exponent unit ``1 / (q + 1)`` [-].
    failed : bool
        The step failed (no estimate): :data:`FAILURE_SHRINK`.
    safety : float
        Safety factor [-].

    Returns
    -------
    float
        ``H_retry / H`` [-].
    """
    fac = FAILURE_SHRINK if failed else max(MIN_SHRINK, safety * err ** (-k))
    return min(fac, MAX_AFTER_REJECT)


def compared_outputs(plan):
    """What step doubling compares, and which of them share a scale.

    Every output that is a function of the units' states alone (no direct
    feed-through), connected or not: a bench rig's ``x, v`` are exact
    whatever the step while the absorber it drives is not.  Not the
    feed-through ones: such an output jumps with its inputs (an absorber's
    force when a clutch engages, the tire force under a road that starts away
    from the wheel at t = 0), and a switch that falls at slightly different
    times in one step of ``H`` and in two of ``H/2`` differs by the whole
    jump however small the step; an output computed from a held input's
    finite difference depends on the step itself.  Their error reaches the
    states of the units they feed, which are compared.  Compared outputs of
    one unit of measure share a scale: a quantity that starts at zero (a
    wheel at rest on a road that does not) has no magnitude of its own yet.

    Parameters
    ----------
    plan : shockfmu.cosim.plan.Plan
        The compiled plan.

    Returns
    -------
    tuple
        ``(slots, groups)``: buffer positions of the compared outputs, and per
        compared output the positions (in ``slots``) of its scale group.
    """
    ifaces = plan.interfaces
    slots = sorted(J for (name, o), J in plan.index.items()
                   if not ifaces[name].feedthrough.get(o))
    unit_of = [ifaces[plan.owner[J]].unit_of(plan.names[J].split(".", 1)[1]) for J in slots]
    groups = [np.array([k for k, w in enumerate(unit_of) if w == u]) for u in unit_of]
    return slots, groups


def _scaled_differences(yc, yf, scale, groups, atol, tol):
    """``|yf - yc| / (atol + tol s)`` of every compared output, arguments as for
    :func:`doubling_error` (which is their largest)."""
    s = np.maximum(scale, np.maximum(np.abs(yf), np.abs(yc)))
    s = np.array([s[g].max() for g in groups])
    return np.abs(yf - yc) / (atol + tol * s)


def doubling_error(yc, yf, scale, groups, atol, tol):
    """Largest ``|yf - yc| / (atol + tol s)`` over the compared outputs.

    Parameters
    ----------
    yc, yf : numpy.ndarray
        Compared outputs after one step of ``H`` and after two of ``H/2``
        [output units].
    scale : numpy.ndarray
        Largest magnitude of each compared output before this step [output units].
    groups : list of numpy.ndarray
        Scale groups (:func:`compared_outputs`): positions in ``yc`` [-].
    atol : float
        Absolute floor [output units].
    tol : float
        Relative tolerance [-].

    Returns
    -------
    float
        The scaled error [-]; ``s`` of an output is the largest magnitude
        reached so far (this step included) by any compared output with the
        same unit.
    """
    return float(np.max(_scaled_differences(yc, yf, scale, groups, atol, tol)))


class AdaptiveStepper:
    """Variable Gauss-Seidel steps with rollback, in the manner of an ODE solver's ``step()``.

    Parameters
    ----------
    plan : shockfmu.cosim.plan.Plan
        The compiled plan (every unit can save its state).
    explicit : shockfmu.cosim.schemes.explicit.ExplicitStepper
        Takes the macro steps.
    t0, t_end : float
        Start and end time [s].
    h0 : float
        First step tried [s].
    min_step, max_step : float
        Bounds of the step [s].
    tol : float
        Relative tolerance [-].
    atol : float
        Absolute floor of step doubling [output units].
    energy_atol : float
        Absolute floor of the energy residual [J].
    error_estimate : {"doubling", "energy", "both"}
        What is measured.
    safety : float
        Safety factor [-].
    record : callable
        ``record(t, row=None)`` is called with every accepted point (and the
        midpoint of a doubled step).

    Attributes
    ----------
    t : float
        Time reached [s].
    status : {"running", "finished", "failed"}
        After the last :meth:`step`.
    accepted, rejected : int
        Step counts.
    notes : list of str
        The first :data:`JUMPS_NOTED` steps accepted at the smallest step across a
        jump (:func:`is_jump`), with time and output.
    """

    def __init__(self, plan, explicit, t0, t_end, h0, *, min_step, max_step, tol, atol,
                 energy_atol, error_estimate, safety, record):
        self.plan = plan
        self.explicit = explicit
        self.t, self.t_end, self.h = t0, t_end, h0
        self.min_step, self.max_step = min_step, max_step
        self.tol, self.atol, self.energy_atol = tol, atol, energy_atol
        self.safety = safety
        self.record = record
        q = 1 if explicit.p == 0 else 2
        self.k = 1.0 / (q + 1)
        self.richardson = 2.0 ** q - 1.0
        self.ledger = plan.ledger
        self.use_doubling = error_estimate in ("doubling", "both")
        self.use_energy = error_estimate in ("energy", "both") and self.ledger is not None
        if error_estimate == "energy" and self.ledger is None:
            raise CouplingError("error_estimate 'energy' needs force-velocity bonds (an absorber "
                                "with input v and output F connected to a vehicle unit); "
                                "this system has none")
        self.compared, self.groups = compared_outputs(plan)
        self.scale = np.zeros(len(self.compared))
        self.pscale = [0.0] * (len(self.ledger.bonds) if self.ledger is not None else 0)
        self.err_prev = 1.0
        self.accepted = self.rejected = 0
        self.notes = []
        plan.stats.setdefault("adaptive_jumps", 0)
        self.eps = 1e-12 * max(1.0, abs(t_end))
        self.status = "running" if t0 < t_end - self.eps else "finished"
        plan.noset = 0

    def _attempt(self, t, H, saved):
        """Steps of one attempt: ``(err, parts, energy, mid, yc, yf)``; may raise.

        ``parts`` is ``(err_doubling, err_energy)``: the estimate of each measure (0
        when not measured), which :meth:`step`'s jump test reads apart. ``yc``
        (``None`` without step doubling) and ``yf`` are the compared outputs after the
        step of ``H`` and after the two of ``H/2``.
        """
        plan, ledger, step = self.plan, self.ledger, self.explicit.step
        big = plan.big
        err_d = err_e = 0.0
        mid = yc = None
        if self.use_doubling:
            step(t, H)
            yc = np.array([big[J] for J in self.compared])
            plan.restore(saved, t)
            step(t, 0.5 * H)
            e1 = ledger.step(0.5 * H) if ledger is not None else []
            mid = plan.big_np.copy()
            step(t + 0.5 * H, 0.5 * H)
            e2 = ledger.step(0.5 * H) if ledger is not None else []
            yf = np.array([big[J] for J in self.compared])
            if len(self.compared):
                err_d = doubling_error(yc, yf, self.scale, self.groups, self.atol,
                                       self.tol) / self.richardson
            energy = [(a1 + a2, v1 + v2) for (a1, v1), (a2, v2) in zip(e1, e2)]
        else:
            step(t, H)
            energy = ledger.step(H) if ledger is not None else []
            yf = np.array([big[J] for J in self.compared])
        if self.use_energy:
            # Each bond's residual against the energy the bond would carry in this step
            # at the largest power seen so far: near a reversal or a clutch release it
            # carries almost none, and a residual measured against that shrinks the
            # steps there for nothing.
            for k, (ea, ev) in enumerate(energy):
                p_big = max(self.pscale[k], abs(ea) / H, abs(ev) / H)
                err_e = max(err_e, abs(ea - ev) / (self.energy_atol + self.tol * p_big * H))
        err = max(err_d, err_e)
        if not math.isfinite(err):
            err = math.inf
        return err, (err_d, err_e), energy, mid, yc, yf

    def step(self):
        """Take one accepted step (retrying rejected ones).

        A step rejected at the smallest step whose estimate did not fall with the
        step (:func:`is_jump`) straddles a jump, located to within the smallest
        step: it is accepted, counted in ``stats["adaptive_jumps"]`` and noted
        (:attr:`notes`), and the next step is chosen as after an estimate on target.

        Returns
        -------
        str or None
            ``None``, or why the run failed (then :attr:`status` is
            ``"failed"``): a step rejected at the smallest step size (a unit's
            refusal, a loop that did not converge, or an error that still falls
            with the step).
        """
        plan = self.plan
        t, t_end = self.t, self.t_end
        last = None  # (H, parts) of the attempt rejected before, in this step
        while True:
            H = min(self.h, self.max_step, t_end - t)
            if t_end - (t + H) < self.min_step:
                H = t_end - t
            saved = plan.save(t)
            failure = None
            energy, parts = [], None
            try:
                err, parts, energy, mid, yc, yf = self._attempt(t, H, saved)
            except FMIStatusError as exc:
                if exc.status != DISCARD:
                    plan.free_saved(saved)
                    raise
                failure, err = exc, math.inf  # the unit refused the step: try a smaller one
            except CouplingError as exc:  # an algebraic loop that did not converge
                failure, err = exc, math.inf
            smallest = H <= self.min_step * (1.0 + 1e-9)
            jump = (err > 1.0 and failure is None and smallest
                    and self._straddles_jump(H, parts, last))
            if jump:
                self._note_jump(t, H, err, parts, energy, yc, yf)
                err = 1.0  # the controller goes on as after an estimate on target
            if err <= 1.0:
                plan.free_saved(saved)
                for k, (ea, ev) in enumerate(energy):
                    self.pscale[k] = max(self.pscale[k], abs(ea) / H, abs(ev) / H)
                self.t = t = t + H
                if mid is not None:
                    self.record(t - 0.5 * H, mid)
                self.record(t)
                if len(self.compared):
                    self.scale = np.maximum(self.scale, np.abs(yf))
                self.accepted += 1
                self.h = H * step_factor(err, self.err_prev, self.k, self.safety)
                self.err_prev = max(err, ERROR_FLOOR)
                if not t < t_end - self.eps:
                    self.status = "finished"
                return None
            # Rejected: roll back and retry with a smaller step.
            plan.restore(saved, t)
            plan.free_saved(saved)
            self.rejected += 1
            last = (H, parts)
            if smallest:
                why = (str(failure) if failure is not None
                       else f"error estimate {err:.3g} > 1 (tol = {self.tol:g})")
                self.status = "failed"
                return (f"adaptive step rejected at t = {t:.9g} s with the smallest step "
                        f"h = {H:.3g} s: {why}")
            self.h = max(self.min_step, H * reject_factor(err, self.k, failure is not None,
                                                          self.safety))

    @staticmethod
    def _straddles_jump(H, parts, last):
        """Whether every measure over 1 in ``parts`` is a jump (:func:`is_jump`).

        Each measure is judged on its own: with both measured, a step error in one
        and a jump in the other is a step error.
        """
        if last is None or last[1] is None:
            return False
        H_prev, prev = last
        return all(e <= 1.0 or is_jump(e, H, (H_prev, e_prev)) for e, e_prev in zip(parts, prev))

    def _note_jump(self, t, H, err, parts, energy, yc, yf):
        """Count a step accepted across a jump and describe the first ones.

        The description names the measure that was over 1: the compared output that
        differed most between one step and two halves, or else the bond whose energy
        residual was largest against its tolerance.
        """
        stats = self.plan.stats
        stats["adaptive_jumps"] += 1
        if stats["adaptive_jumps"] > JUMPS_NOTED:
            return
        if parts[0] > 1.0 and yc is not None and len(yf):
            k = int(np.argmax(_scaled_differences(yc, yf, self.scale, self.groups,
                                                  self.atol, self.tol)))
            name = self.plan.names[self.compared[k]]
            what = (f"{name}: {yc[k]:.6g} after one step of {H:.3g} s, {yf[k]:.6g} after "
                    "two of half")
        else:
            rel = [abs(ea - ev) / max(self.pscale[k], abs(ea) / H, abs(ev) / H, 1e-300)
                   for k, (ea, ev) in enumerate(energy)]
            k = int(np.argmax(rel))
            (ea, ev), bond = energy[k], self.ledger.bonds[k]
            what = (f"energy of the bond {bond.absorber}-{bond.vehicle} over a step of "
                    f"{H:.3g} s: {ea:.6g} J on the absorber's side, {ev:.6g} J on the "
                    f"vehicle's")
        self.notes.append(
            f"t = {t:.9g} s: a jump inside the step ({what}; error estimate {err:.3g}, "
            "falling slower than a step error): accepted at the smallest step")
