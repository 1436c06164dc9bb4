"""A rigidly driven mass's force, as the host reads it, is Newton's ``m a``.

Source: momentum. A mass ``m`` driven rigidly at the input velocity pushes back
with ``m dv/dt``; a velocity rising at a constant rate ``A`` gives ``m A`` at
every instant, whatever steps the host takes. Three hosts read the absorber:

* ``end``: it steps the driving unit first and sets the absorber's input to that
  unit's velocity at the end of the step, then steps the absorber and reads the
  force after the step, to hold over the next one (Gauss-Seidel, the order of
  shockfmu's master, whose adaptive steps change from one to the next);
* ``reread``: it sets the velocity at the start of the step and reads the force
  again (feed-through) before stepping, to hold over that step.
* ``mean``: it re-reads the force at the velocity's value at the start of the
  step, as a sample to extrapolate the next force from, and then holds the
  velocity's mean over the step (shockfmu's master with ``extrapolation`` 1 or 2).
  Measured from the held mean, whose jump to the sample spans half a step, its
  re-reads carried ``m A / 2`` (``tests/cosim/test_extrapolation_inertia.py``).

Each report divides the velocity's jump by the interval the jump spans for its
host, so each reads ``m A`` to rounding on steps alternating 1:3 (``mean`` from its
second re-read on). Before, the report after a step divided the jump by the previous
step: the ``end`` host read ``m A / 3`` and ``3 m A`` in turn, and a catch-up term that
paid back what a hold of another length left undelivered made the force jump by about
``m A`` at every retry of a rejected step however short, which stopped the adaptive
master's energy estimate at its smallest step on every absorber with inertia
(``tests/cosim/test_adaptive_systems.py``).

Momentum over a velocity change: with equal steps the host receives every jump's
impulse ``m dv`` exactly; on changing steps it receives ``m dv h_{k+1} / h_k``
for each, an error of the coupling's order that falls with the step. Before, on
steps alternating 1:3 the catch-up term grew from step to step instead of being
paid off: over the smooth ramp below the ``end`` host received -2.4 N s for the
2 kg rack's 0.2 N s at 0.1 ms, and -3.6e3 N s at 0.05 ms (the ``reread`` host
received 0.2 N s exactly; now 0.2 N s to 2e-3 of it).
"""

import math

import pytest

from shockfmu.physics import registry

H = 1e-4
A = 250.0  # m/s^2, about the wheel's acceleration on the shipped road's edge
STEPS = [H, 3 * H] * 20  # alternating 1:3


def _cores():
    """Absorbers whose only force is inertia (no damping, no friction, open circuit)."""
    yield 2.0, registry.make("viscous", c_rebound=0.0, c_jounce=0.0, m_rack=2.0)
    rp = registry.make("rack_pinion", K_b=0.0, B=0.0, f_10=0.0, m_rack=3.0, k_v=0.0, F_c=0.0,
                       F_s=0.0)  # rigid: the gears' and generator's reflected mass m1 too
    yield 3.0 + rp.m1, rp


def _forces(core, steps, velocity, host):
    """``(t, F, h_held)`` of every force the host reads, and the step it holds it over."""
    inp, out = core.inputs, core.outputs
    iv, iF = int(core.IN.v), int(core.OUT.F)
    inp[int(core.IN.R_load)] = math.inf
    t, read = 0.0, []
    for k, h in enumerate(steps):
        if host == "end":
            inp[iv] = velocity(t + h)
            assert core.step(t, h) is None
            if k + 1 < len(steps):
                read.append((t + h, out[iF], steps[k + 1]))
        else:
            inp[iv] = velocity(t)
            core.evaluate()
            if k > 0:  # before the first step no step length is known: no inertia term
                read.append((t, out[iF], h))
            if host == "mean":
                inp[iv] = 0.5 * (velocity(t) + velocity(t + h))
            assert core.step(t, h) is None
        t += h
    return read


@pytest.mark.parametrize("host", ["end", "reread", "mean"])
def test_a_constant_acceleration_reads_m_a_on_changing_steps(host):
    for m, core in _cores():
        read = _forces(core, STEPS, lambda t: A * t, host)
        if host == "mean":
            # The first re-read has no sample before the step to measure from (the read
            # at t = 0 comes before any step length is known): the held mean's jump.
            (t, F, _h), read = read[0], read[1:]
            assert F == pytest.approx(0.5 * m * A, rel=1e-9)
        for t, F, _h in read:
            assert F == pytest.approx(m * A, rel=1e-9), f"m = {m:g} kg, t = {t:.4g} s"


def _ramp(t, T=4e-3, dv=0.1):
    """A smooth velocity change by ``dv`` over ``T`` (cosine ramp), constant after."""
    return dv * (0.5 - 0.5 * math.cos(math.pi * min(t, T) / T))


@pytest.mark.parametrize("host", ["end", "reread"])
def test_the_impulse_of_a_velocity_change_converges_on_changing_steps(host):
    for m, core in _cores():
        errors = []
        for h in (H, H / 2):
            steps = [h, 3 * h] * int(round(3e-3 / h))  # 12 ms, the ramp and after it
            core.reset()
            impulse = sum(F * h_held for _t, F, h_held in _forces(core, steps, _ramp, host))
            errors.append(abs(impulse - m * 0.1))
        # Measured: -4.1e-4 and -1.0e-4 N s for the 2 kg rack, -5.2e-2 and -1.3e-2 N s for
        # the rigid rack-pinion's 253 kg, a quarter at half the step (the ramp's
        # acceleration starts and ends at zero, so the first-order terms cancel); the
        # bound asks for no more than first order.
        assert errors[1] <= 0.55 * errors[0], f"m = {m:g} kg: {errors}"


def test_equal_steps_report_m_dv_over_h():
    """Constant steps: the inertia force is ``m dv / h``, exactly."""
    core = registry.make("viscous", c_rebound=0.0, c_jounce=0.0, m_rack=2.0)
    inp, out = core.inputs, core.outputs
    v_prev = 0.0
    for k, v in enumerate([0.0, 0.1, 0.3, 0.2, 0.2]):
        inp[int(core.IN.v)] = v
        assert core.step(k * H, H) is None
        assert out[int(core.OUT.F)] == 2.0 * (v - v_prev) / H
        v_prev = v
