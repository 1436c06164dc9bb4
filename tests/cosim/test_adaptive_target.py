"""Issue 10 item 4's target: the adaptive run of each shipped vehicle system reaches the
accuracy of the fixed 0.1 ms run with fewer steps than it.

Checked on short runs (0.25 s; the full car 0.1 s) against a fixed 12.5 us run.
The reference is good enough to rank the two: the coupling error is first order,
so the reference's own error is about 1/8 of the 0.1 ms run's; measured against
a 6.25 us run over 0.25 s it is at most 6.9e-4 in E_mech and 2.3e-3 in travel
(ball screw), against 8.2e-3 and 2.6e-2 for the 0.1 ms run.

Errors compared, relative: E_mech and E_harvested of every absorber at the end
(the energy totals), and the largest travel error over the run against the
largest travel. Reported too (not compared): the largest E_mech error over the
run against the final E_mech; the error of the cumulative work oscillates through
zero, so its end value alone can flatter a run (ball screw: adaptive 9.9e-3
against fixed 9.3e-3 by that measure, 6.8e-3 against 7.5e-3 at the end). "Fewer steps":
accepted steps, as the target says; each accepted adaptive step costs three macro
steps (one of H and two of H/2), reported in the failure messages too.

Measured (default options, tol 1e-3): no shipped vehicle system holds it; each is a strict
expected failure with its numbers, so the test fails as soon as one of them holds.

The numbers in ``CASES`` are measured with the rigid inertias' force after a step taken
from the step's own velocity jump over that step, with no catch-up of what a changed hold
left undelivered (``physics/absorber.py``; ``test_variable_step_momentum.py``). The
catch-up made the force jump at every retry of a rejected step. Against the catch-up's
numbers (the paragraph below) the ball screw's E_harvested fell (2.4e-2 -> 2.05e-2) and
its travel rose (1.1e-2 -> 2.1e-2); the rack-pinion's E_mech fell (9.6e-3 -> 8.1e-3); the
semi-active car's travel rose (2.5e-2 -> 3.1e-2) and its E_harvested now misses too
(3.2e-4 -> 1.24e-3 against 1.12e-3); the steps fell by 1-10 % (ball screw 695 -> 652).
The viscous car, with no rigid inertia, did not change.

The numbers in ``CASES`` are measured with the car's road held at its value at the start
of the step in every scheme (``test_source_order.py``: the car declares ``dz_r`` the
derivative of ``z_r``). Before, the adaptive scheme, which steps sources first, handed
the car the road at the end of the step, a whole step ahead. That change cut E_mech
and travel on every system but the rack-pinion's E_mech (6.4e-3 -> 9.6e-3); the
E_harvested of the clutch variants rose a little (mmr 1.5e-2 -> 1.7e-2, ball screw
1.6e-2 -> 2.4e-2). What misses now: E_harvested of the three systems with a clutch
(mmr, ball screw, full car), the semi-active car's travel, and every error of the
rack-pinion and the viscous car. At tol 1e-4 the full car reaches the accuracy (E_mech
1.8e-3, E_harvested 5.2e-3, travel 4.3e-3) with more steps (1290 against 1000); the
mmr's E_harvested (8.1e-3 with 1842 steps), the ball screw's (1.1e-2, 1996), the
semi-active car's (1.6e-2, 1782) and the rack-pinion's E_mech (2.3e-3 with 3110 steps)
still miss. With ``extrapolation=2`` at tol 1e-4 the viscous car meets the target
(E_mech 2.5e-4, travel 5.0e-4 with 298 accepted steps: the last case, which must
pass); the other five do worse with extrapolated forces at every tol from 1e-3 to 1e-4
(mmr travel 2.2e-2 to 2.6e-1, rack-pinion 1.1e-2 to 2.6e-2), and the semi-active car
failed at 1e-4 (error estimate 2e3 at the smallest step, t = 8.9 ms: a jump of its E_loss,
now accepted there, ``test_adaptive_jump.py``; it then ends with E_mech 7.0e-3,
E_harvested 3.0e-2, travel 3.5e-2 and 6453 accepted steps, 5971 of them in the first
9.5 ms, where the cumulative energies' scale is still near zero). The paragraphs
below were measured before, with the road a step ahead in the adaptive runs.

Since the fixed-step Gauss-Seidel order steps the road after the vehicle
(``tests/cosim/test_source_order.py``) the fixed runs no longer carry the road one
step ahead, and their errors fell: travel 4.3e-3 -> 1.2e-3 (viscous), 5.1e-3 -> 2.6e-3
(rack-pinion), 1.7e-2 -> 1.3e-2 (semi-active), E_mech 4.7e-4 -> 1.3e-3 (rack-pinion;
its end value passes through zero, 3.2e-3 -> 2.8e-3 as its largest over the run). The
adaptive runs keep the sources first and did not change. With the sources last in the
adaptive runs as well, and a reference run the same way, only the semi-active car met
the target at tol 1e-3 (E_mech 4.1e-3, E_harvested 9.1e-4, travel 1.0e-2 against 4.4e-3,
1.1e-3, 1.3e-2 with 676 accepted steps); the others missed as below, and a force step
late in an adaptive step then went unseen (``test_cosim_algorithms.py``'s event test).

The numbers below this paragraph were measured before that change, against the
fixed runs of the old order.
The per-step error control at tol 1e-3 leaves an energy error 1.1-14 times the
fixed run's with 25-52 % of its accepted steps (1.0-20 times before the cores paid
the inertia impulse that a changed step leaves undelivered,
``test_variable_step_momentum.py``; rack-pinion E_mech 9.1e-3 then, 6.7e-3 now).
At tol 1e-4, over 1 s (measured before that change), the energy errors are 2-6
times the fixed run's (rack-pinion E_harvested 20) with 48-70 % of its accepted
steps but 1.5-2.6 times its macro steps (``benchmarks/bench_adaptive_accuracy.py``).

Tried and not kept: the sources first in the step of ``H`` only, last in the two of
``H/2`` (the graph's fixed-step order), so that the accepted halves hold the road as the
fixed runs do while the whole step still sees a late source change. At tol 1e-3 the
semi-active car met the target (travel 8.3e-3 against 1.3e-2, 816 accepted steps) and
most errors of the others fell, by up to 7 times (viscous E_mech 2.8e-3 -> 3.9e-4, travel
1.2e-2 -> 4.5e-3; the ball screw's E_mech and travel rose, 2.2e-3 -> 4.7e-3 and 1.4e-2 ->
1.7e-2), but the other five still missed (mmr E_harvested 8.8e-3 against
5.1e-3; rack-pinion travel 6.4e-3 against 2.6e-3), and at tol 1e-4 the mmr's E_harvested
(5.6e-3 against 5.1e-3 with 2338 steps) and the rack-pinion's steps (3706) still did. The
two step orders then differ by the whole source jump, however small the step: the event
test's mass, at rest (compared scale 0) when its force steps, was rejected down to the
smallest step (error 80 at h = 1e-7 s), and the backlash bench took 42477 steps.

Tried and not kept: leaving the absorbers' cumulative energies out of step doubling
(they start at zero, so measured against the largest magnitude so far they hold the
start to microsecond steps). Over 0.25 s (full car 0.1 s), with the energies' error
taken as its largest over the run (as the travel's), the six systems meet the target at
tol 1e-4 except the full car (travel 1.7e-2 against 1.6e-2). The misses move with the
tolerance: at 9e-5 the mmr (E_mech 6.0e-3 against 5.7e-3), the ball screw (1.0e-2
against 9.3e-3) and the semi-active car (travel 2.3e-2 against 1.7e-2) miss, at 8e-5
the full car (travel 1.7e-2), at 7e-5 and 6e-5 the rack-pinion's steps (2545 and 2885
accepted against 2500). By the energies' end values the mmr misses at every tol from
1e-4 to 3e-5 (E_mech 4.9e-3 to 2.0e-3 against 3.0e-3, the latter with 2935 steps). No
one tolerance holds for all six, each accepted step costs three macro steps; and the
clutch engagements are then no longer refined (``quarter_car_mmr`` over 0.3 s: median
step 93 us where the force changes fastest against 283 us elsewhere, 7 us against
212 us with the energies compared, ``test_adaptive_systems.py``): the vehicle's states
do not see the engagement at that step.

What a schedule known in advance reaches (a probe, not shipped: fixed-step Gauss-Seidel
stepped over a given list of steps). With ``h(t)`` proportional to ``1/sqrt(c(t))``,
``c`` the reference run's ``|dF/dt| / max |F| + |dv/dt| / max |v|`` averaged over 0.5 or
2 ms (an error per step held constant, with a step that changes smoothly), 2000 steps
(the full car 800) meet the target on five systems, and no step is doubled: averaged
over 2 ms, mmr E_mech, E_harvested, travel 1.0e-3, 1.3e-3, 2.9e-3 against 3.9e-3,
5.1e-3, 1.6e-2; ball screw 1.4e-3, 1.3e-3, 1.0e-2 against 7.7e-3, 8.7e-3, 1.6e-2;
viscous 7.6e-4, travel 1.1e-3 against 8.0e-4, 1.2e-3; the full car (0.5 ms average)
2.4e-3, 4.0e-3, 4.8e-3 against 5.9e-3, 5.6e-3, 8.0e-3; the semi-active car (0.5 ms
average) 1.5e-3, 3.4e-4, 3.6e-3 against 4.4e-3, 1.1e-3, 1.3e-2 (over 2 ms its
E_harvested is 1.5e-2). The rack-pinion misses with either average (2 ms: 2.4e-3,
1.8e-3, 3.1e-3 against 1.3e-3, 7.0e-4, 2.6e-3). The same error per step estimated as the
run goes, the zero-order hold's defect ``H |y(t + H) - y(t)|`` of every connected output
(no step doubling), misses: mmr at tol 1e-2 E_harvested 1.3e-2 with 1907 accepted and
746 rejected steps, the viscous car's travel 7.3e-3 with 1684; with the rate held at its
peak over the last ms and steps rejected only above 4 times the tolerance, the mmr meets
the target at tol 1.5e-2 (2.7e-3, 4.2e-3, 1.1e-2 with 2387 steps), the other five do not
at 1e-2, 1.5e-2 or 2e-2 (viscous travel 5.2e-3 with 3249 steps at 1e-2; the semi-active
car's E_harvested 1.1e-2 to 2.0e-2). A causal controller cannot shrink the step before a
clutch engages, so its steps change from one to the next, and the coupling pays for
every change: fixed-step Gauss-Seidel over random steps of 0.05 to 0.15 ms leaves the
rack-pinion's E_mech 2.4e-3 off, against 1.3e-3 at a uniform 0.1 ms.

A schedule planned by a coarse pilot run instead of the reference (the same probe and
``c``, from a fixed Gauss-Seidel run of 1 or 0.5 ms over the whole interval; the pilot's
steps counted, 96 % of the fixed run's steps in all) meets the target on three systems
at any one setting, four over the settings tried. Pilot 1 ms (250 steps) and 2150
planned: mmr 7.9e-4, 2.2e-4, 3.8e-3; ball screw 1.1e-3, 1.5e-3, 7.4e-3; full car (100 +
860) 3.6e-3, 3.7e-3, 5.8e-3; it misses on the semi-active car (E_harvested 1.5e-2), the
viscous car (E_mech 9.7e-4 against 8.0e-4) and the rack-pinion (2.0e-3, 1.4e-3, 2.4e-3).
Pilot 0.5 ms averaged over 2 ms: the semi-active car meets it (2.6e-3, 2.5e-4, 6.8e-3),
the full car does not (travel 1.4e-2), the viscous car still misses (E_mech 8.5e-4).
Fixed Gauss-Seidel with ``extrapolation=1`` is worse on the rack-pinion too (E_mech
2.8e-3, E_harvested 1.7e-3, travel 9.4e-3 against 1.3e-3, 7.0e-4, 2.6e-3 with the
zero-order hold), so neither a schedule nor a higher-order hold gets it to the target.

Probes of 2026-12-24 (not shipped; the same ``_run``/``_errors``, 0.25 s):

* An accepted step is two halves, so the stepper with its controller held at
  ``H = 0.2 ms`` (halves of 0.1 ms, 1250 accepted steps) is the fixed 0.1 ms run by
  another name: its errors are the fixed run's within 4 % on five systems (mmr E_mech
  4.00e-3 against 3.93e-3, ball screw 7.78e-3 against 7.74e-3, semi-active 4.57e-3 against
  4.41e-3, full car 6.00e-3 against 5.93e-3, viscous 7.7e-4 against 8.0e-4) and smaller on
  the rack-pinion (E_mech 9.6e-4 against 1.3e-3, travel 8.2e-4 against 2.6e-3). At
  ``H = 0.16 ms`` (1563 accepted steps) the ball screw, semi-active and viscous cars meet
  the target; the mmr's E_mech (3.95e-3 against 3.93e-3) and the full car's travel (8.9e-3
  against 8.0e-3, 625 steps) do not. The target is therefore one of where the steps go: a
  controller meets it when its steps are worth at least as much as uniform ones, and the
  error-controlled ones are worth less.
* The fixed runs' errors do not fall smoothly with the step. The mmr against a 3.125 us
  run: E_mech 4.45e-3, 4.42e-3, 2.52e-3 at 100, 80, 50 us; travel 1.61e-2, 6.5e-3,
  5.4e-3. One step size can be a lucky or an unlucky point.
* Steps that change cost the rack-pinion accuracy: pairs of halves drawn at random between
  2 x 0.05 and 2 x 0.15 ms give E_mech 2.3e-3, pairs alternating 3:1 around 0.2 ms 2.2e-3,
  against 9.6e-4 for uniform pairs of the same mean.
* A controller that only doubles (after 4 accepted steps whose estimate would stay below
  the safety factor at twice the step) or halves, with the absorbers' energies (outputs in
  J) scaled by at least their largest rate so far times the run's length, so that the start
  is not held to microsecond steps: rack-pinion at tol 1e-4, 1812 accepted steps, E_mech
  3.8e-3 against 1.3e-3 (travel 2.4e-3 meets 2.6e-3); at tol 1e-3, 438 steps and 1.5e-2.

Probes of 2026-12-25 (not shipped; the same ``_run``/``_errors``, 0.25 s):

* Why uniform steps are hard to beat on the energies. A velocity held at its value at the
  end of each interval integrates ``c v^2`` with a first-order error ``(h / 2) d(c v^2)/dt``
  per step; summed over uniform steps that is a boundary term, ``h c v^2 / 2`` at the ends,
  while a step that varies leaves ``-int h'(t) c v^2 / 2 dt``, which grows with the run.
  Measured on the rack-pinion with pairs of halves around H = 0.2 ms: uniform, E_mech
  9.6e-4 and E_harvested 1.2e-5; H following one sine period over the whole run (+-50 %,
  1444 steps) 1.9e-3 and 1.2e-3; one period per 62.5 ms 2.4e-3 and 2.1e-3; random (+-50 %)
  2.3e-3 and 5.4e-4. So an adaptive step pays for every change of the step in the
  energies, however slow. Steps that change rarely do not escape it: the default
  controller with every change of the step deferred to an instant where the bonds carry
  under 5 % (1 %) of their largest power so far stays at the steps its rejections leave,
  29000 to 33000 accepted steps of mostly a few us, and still ends with E_mech 2.2e-3 to
  7.2e-3 at tol 1e-4 to 1e-3, against 1.1e-6 for uniform pairs of 12.5 us.
* The absorbers' own ramp between samples (``sampled = 1``) in every run: the fixed 0.1 ms
  run's rack-pinion E_mech error rises from 1.3e-3 to 5.4e-3, and the adaptive runs miss
  as before.
* A predictor-corrector: each step repeated once from the saved states with every input
  held at the mean of its start value and its predicted end value (two macro steps per
  step). The viscous car at 0.4 ms (625 steps) meets the target by far (E_mech 3.5e-4,
  travel 2.7e-4); the rack-pinion at 0.2 ms misses (E_mech 9.8e-3, 9.9e-3 iterated to a
  fixed point), and the clutch cars end 6e-2 to 6e-1 off. Cause, in part: an absorber's
  force report after new inputs is the mean of the coming step for that velocity, its
  inertia part from that velocity's jump; a host that reads it and then steps with another
  velocity is handed ``m (v_read - v_prev)``, not ``m (v_step - v_prev)``: a 2 kg rack read
  and stepped 0.02 m/s apart loses 80 N s in 2000 steps. Booking the difference as debt
  (tried, not kept) closes that (0.09 N s), but the extrapolated cars' errors then moved
  both ways (mmr travel 2.2e-1 -> 5.2e-2, ball screw 1.6e-1 -> 2.4e-1, rack-pinion E_mech
  3.6e-3 -> 7.0e-3; order 0 and the implicit coupling bit for bit unchanged) and the
  semi-active car's jump of ``test_adaptive_jump.py`` no longer occurs there.
* Extrapolated holds of order 1 at 0.1 ms are worse than holding on every car with a
  clutch or a reflected inertia: their forces jump from step to step, and the run now says
  so (``test_extrapolation_rough.py``).

Later probes of 2026-12-25 (not shipped; the same ``_run``/``_errors``, 0.25 s; fixed-step
Gauss-Seidel over a given list of steps where a schedule is named):

* On the rack-pinion the end values are luck at the level of the target. Over random
  steps of 0.05 to 0.15 ms (mean 0.1 ms), three seeds give E_mech end errors of 2.4e-3,
  2.2e-3 and 7.7e-4; the largest error over each run is 2.5e-3 to 3.2e-3, against 2.75e-3
  for the fixed 0.1 ms run, which ends at 1.3e-3. Only uniform steps of 50 us bring the
  largest error (1.0e-3) under that end value. So on this car the target asks for the
  accuracy of 5000 half steps in fewer than 2500 accepted ones.
* A changing step does not cost accuracy in general. On the viscous car, random steps of
  0.05 to 0.15 ms give E_mech 8.3e-4 and travel 1.21e-3, against 8.0e-4 and 1.18e-3 for
  uniform steps. The rectangle rule's ``-int h' c v^2 / 2`` is therefore not what costs the
  rack-pinion. Its cost moves with the housing friction and the rack mass: without
  friction, uniform steps give 1.5e-3, and the three seeds give 2.7e-4, 5.9e-4 and 3.6e-3.
* At the default tolerance, half of the adaptive's accepted steps fall in the first 10 ms:
  302 of 596 on the rack-pinion (median 8 us) and 261 of 636 on the mmr. The cause is the
  absorbers' energies. They start at zero, and against their own magnitude so far the
  rectangle rule's error is ``h / t`` of it. One alternative measures them instead against
  that magnitude projected to the end of the run, ``|E|max (t_end - t0) / (t - t0)``,
  which is today's scale at the end. That moves those steps into the run. At tol 5e-5 it
  meets the target on three systems:
  - the mmr, with 1882 steps (E_mech 1.75e-3, E_harvested 5.08e-3, travel 2.05e-3);
  - the ball screw, with 2023;
  - the full car, with 872.

  It misses on the other three:
  - the semi-active car, on E_harvested (3.4e-3 against 1.1e-3);
  - the viscous car, on travel (1.75e-3 against 1.18e-3); it meets at 2e-5 with 1380 steps;
  - the rack-pinion, on E_mech (2.4e-3); at 3e-5 it needs 4465 steps for 1.31e-3.

  Over 10 s of the built-in scenario it cuts the accepted steps by 2 %, from 9474 to
  9256. It helps the short runs of this test, not a user's run, and was not kept.
  Measuring the energies per unit step instead (``tol`` times the largest rate so far
  times ``H``) takes more steps for the same errors (mmr at 1e-4: 1963 steps, E_mech
  4.9e-3), and stops the rack-pinion at the smallest step at tol 1e-3.
* Two other couplings at fixed steps are worse on the rack-pinion. The implicit coupling
  gives E_mech 1.2e-2 at 0.1 ms against 1.3e-3, as ``test_implicit_switch.py`` finds too;
  the viscous car gains a little with it (7.8e-4 against 8.0e-4). The absorber stepped
  before the vehicle, with extrapolated velocities and the force's mean over the step,
  gives travel 1.0e-2 at 0.1 ms with order 2.
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]
X_SIGNALS = ("vehicle.x", "car.x_fl")
TARGET = ("E_mech", "E_harvested", "x")
"""The errors the target compares; ``E_mech_sup`` is only reported."""


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(name, algorithm, step, stop_time, **options):
    return Master(read_ssd(ROOT / "ssp" / f"{name}.ssd"), algorithm, step=step,
                  **options).run(stop_time, progress=False)


def _errors(r, ref):
    """Target errors (``E_mech``, ``E_harvested`` at the end, travel ``x``) and ``E_mech_sup``."""
    out = {"E_mech": 0.0, "E_harvested": 0.0, "E_mech_sup": 0.0}
    for k in ref.values:
        kind = k.rsplit(".", 1)[-1]
        if kind not in ("E_mech", "E_harvested"):
            continue
        total = ref[k][-1] - ref[k][0]
        if total == 0.0:  # a passive damper harvests nothing
            continue
        out[kind] = max(out[kind], abs((r[k][-1] - r[k][0]) / total - 1.0))
        if kind == "E_mech":
            e = np.interp(ref.time, r.time, r[k] - r[k][0])
            sup = float(np.max(np.abs(e - (ref[k] - ref[k][0]))) / abs(total))
            out["E_mech_sup"] = max(out["E_mech_sup"], sup)
    name = next(k for k in X_SIGNALS if k in ref.values)
    x = np.interp(ref.time, r.time, r[name])
    out["x"] = float(np.max(np.abs(x - ref[name])) / np.max(np.abs(ref[name])))
    return out


def _measure(name, stop_time, options):
    ref = _run(name, "gauss-seidel", 1.25e-5, stop_time)
    fixed = _run(name, "gauss-seidel", 1e-4, stop_time)
    adaptive = _run(name, "adaptive", 1e-3, stop_time, **options)
    return _errors(fixed, ref), _errors(adaptive, ref), fixed, adaptive


def _xfail(why):
    return pytest.mark.xfail(strict=True, reason=why)


CASES = [  # measured errors: adaptive (tol 1e-3) against fixed 0.1 ms
    pytest.param("quarter_car_ball_screw_mmr", 0.25, {}, id="ball_screw_mmr", marks=_xfail(
        "E_harvested 2.05e-2 against 8.7e-3, travel 2.1e-2 against 1.6e-2 (E_mech 2.5e-3 "
        "against 7.7e-3), 652 accepted steps against 2500")),
    pytest.param("quarter_car_mmr", 0.25, {}, id="mmr", marks=_xfail(
        "E_harvested 1.95e-2 against 5.1e-3 (E_mech 1.5e-3 against 3.9e-3, travel 1.1e-2 "
        "against 1.6e-2), 630 accepted steps against 2500")),
    pytest.param("quarter_car_rack_pinion", 0.25, {}, id="rack_pinion", marks=_xfail(
        "E_mech 8.1e-3 against 1.3e-3, E_harvested 2.1e-3 against 7.0e-4, travel 1.2e-2 "
        "against 2.6e-3, 541 accepted steps against 2500")),
    pytest.param("quarter_car_semiactive", 0.25, {}, id="semiactive", marks=_xfail(
        "travel 3.1e-2 against 1.3e-2, E_harvested 1.24e-3 against 1.12e-3 (E_mech 1.2e-4 "
        "against 4.4e-3), 636 accepted steps against 2500")),
    pytest.param("quarter_car_viscous", 0.25, {}, id="viscous", marks=_xfail(
        "E_mech 1.5e-3 against 8.0e-4, travel 7.7e-3 against 1.2e-3, 461 accepted steps "
        "against 2500")),
    pytest.param("full_car_mmr", 0.1, {}, id="full_car_mmr", marks=_xfail(
        "E_harvested 1.1e-2 against 5.6e-3 (E_mech 4.1e-3 against 5.9e-3, travel 5.4e-3 "
        "against 8.0e-3), 483 accepted steps against 1000")),
    # Measured: E_mech 2.5e-4 against 8.0e-4, travel 5.0e-4 against 1.2e-3, 298 accepted
    # steps against 2500 (with the road a step ahead it missed).
    pytest.param("quarter_car_viscous", 0.25, {"extrapolation": 2, "tol": 1e-4},
                 id="viscous_extrapolated"),
]


@pytest.mark.parametrize("name, stop_time, options", CASES)
def test_adaptive_reaches_fixed_accuracy_with_fewer_steps(name, stop_time, options):
    fixed, adaptive, rf, ra = _measure(name, stop_time, options)
    text = (f"fixed 0.1 ms {fixed}, {rf.accepted_steps} steps; adaptive {adaptive}, "
            f"{ra.accepted_steps} accepted / {ra.rejected_steps} rejected "
            f"({3 * (ra.accepted_steps + ra.rejected_steps)} macro steps)")
    assert ra.accepted_steps < rf.accepted_steps, text
    for k in TARGET:
        assert adaptive[k] <= fixed[k], f"{k}: {text}"
