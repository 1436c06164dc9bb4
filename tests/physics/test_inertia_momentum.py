"""A host that holds the absorber's force receives each velocity jump's impulse ``m dv``.

Source: momentum. A mass ``m`` driven rigidly at the input velocity takes the
impulse ``m dv`` when the held input jumps by ``dv``; the host that holds each
reported force over its step must receive the same. The force reports the
jump for a hold as long as the last step (``m dv / h_prev``); when the step
then changes, the cores book what the hold left undelivered (or delivered
twice) and add it to the next reports. Before, a jump followed by a step three
times longer delivered ``3 m dv``.

Both hosts of the master: one that reads the force after each step and holds
it over the next (Jacobi, libcosim, ``physics.trajectory``), and one that sets
the new velocity, reads the force again (feed-through) and holds that over the
step (Gauss-Seidel).
"""

import math

import pytest

from shockfmu.physics import registry

H = 1e-4
DV = 0.1


def _cores():
    """Absorbers whose only force is inertia (no damping, no friction, open circuit)."""
    yield 2.0, registry.make("viscous", c_rebound=0.0, c_jounce=0.0, m_rack=2.0)
    rp = registry.make("rack_pinion", K_b=0.0, B=0.0, f_10=0.0, m_rack=3.0, k_v=0.0, F_c=0.0,
                       F_s=0.0)  # rigid: the gears' and generator's reflected mass m1 too
    yield 3.0 + rp.m1, rp


def _hosted_impulse(core, steps, velocity, reread):
    """Impulse [N s] the host applied, holding each force it read over the next step."""
    inp, out = core.inputs, core.outputs
    iv, iF = int(core.IN.v), int(core.OUT.F)
    inp[int(core.IN.R_load)] = math.inf
    t = 0.0
    inp[iv] = velocity(t)
    core.evaluate()
    F = out[iF]
    impulse = 0.0
    for h in steps:
        inp[iv] = velocity(t)  # held over [t, t + h]: the velocity at its start
        if reread:
            core.evaluate()
            F = out[iF]
        impulse += F * h
        assert core.step(t, h) is None
        t += h
        F = out[iF]
    return impulse


@pytest.mark.parametrize("reread", [False, True], ids=["hold-after-step", "reread"])
@pytest.mark.parametrize("ratio", [3.0, 0.2])
def test_a_jump_before_a_changed_step_delivers_m_dv(ratio, reread):
    steps = [H] * 5 + [ratio * H] * 30

    def velocity(t):  # at rest, then DV from the first changed step on
        return DV if t >= 5 * H * (1 - 1e-9) else 0.0

    for m, core in _cores():
        impulse = _hosted_impulse(core, steps, velocity, reread)
        # The debt is paid within two steps of the change (tau follows the step).
        assert impulse == pytest.approx(m * DV, rel=1e-9), f"m = {m:g} kg"


def test_equal_steps_report_m_dv_over_h():
    """Constant steps: no catch-up term; the inertia force is ``m dv / h``, exactly."""
    core = registry.make("viscous", c_rebound=0.0, c_jounce=0.0, m_rack=2.0)
    inp, out = core.inputs, core.outputs
    v_prev = 0.0
    for k, v in enumerate([0.0, 0.1, 0.3, 0.2, 0.2]):
        inp[int(core.IN.v)] = v
        assert core.step(k * H, H) is None
        assert out[int(core.OUT.F)] == 2.0 * (v - v_prev) / H
        assert core.s["held"][2] == 0.0  # no debt
        v_prev = v
