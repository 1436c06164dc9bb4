"""The rack-pinion contact's two-state loop (``_step_contact2``) against its list version.

With the current algebraic (``L = 0``, or an open circuit) the contact's state
is ``(d, v_1)``, and ``_step_compliant`` takes ``_step_contact2``: the loop of
``_step_contact`` (lists of any length, ``apply``, ``generator_energy_split``)
written out on local floats, operation for operation, because identify's
backlash and compliance fits run it on every sample. The same operations in
the same order give the same floats, so the two must agree *exactly* (not to
a tolerance) on every output and state, through gap crossings, events split
inside a substep, the friction stop and the opening circuit.
"""

import math

import pytest

from shockfmu.physics.ports import ABSORBER_IN, ABSORBER_OUT
from shockfmu.physics.rack_pinion import RackPinionAbsorber

# (L = 0: the shipped rack-pinion has a 1.5 mH coil, three states in a closed circuit)
CASES = {
    "backlash, one substep per step": {"B": 5e-4, "K_b": 1e7, "C_b": 2e4, "h_max": 1e-3,
                                       "L": 0.0},
    "backlash, substeps": {"B": 1e-3, "K_b": 3e6, "C_b": 5e3, "L": 0.0},
    "compliance (no gap)": {"B": 0.0, "K_b": 1e6, "C_b": 1e3, "h_max": 5e-4, "L": 0.0},
    "backlash without gear friction": {"B": 8e-4, "K_b": 1e7, "C_b": 0.0, "f_10": 0.0,
                                       "L": 0.0},
    "coil, open circuit": {"B": 5e-4, "K_b": 1e7, "C_b": 2e4, "L": 1e-3},
}
LOADS = {"1 ohm": 1.0, "open": math.inf}


def run(params, R, lists, sampled):
    core = RackPinionAbsorber(**params)
    calls = [0]
    if lists:  # every step through the list version
        core._step_compliant = core._step_contact
    else:  # count the two-state loop's steps (the case must take it)
        loop = core._step_contact2

        def counted(*args):
            calls[0] += 1
            return loop(*args)
        core._step_contact2 = counted
    core.sampled = sampled
    inp = core.inputs
    inp[ABSORBER_IN.R_load] = R
    rows = []
    t = 0.0
    for k in range(1200):
        h = 1e-3 * (1.0 + 0.3 * math.sin(0.7 * k))  # uneven steps: events anywhere
        w1, w2 = 2 * math.pi * 1.0, 2 * math.pi * 6.0
        inp[ABSORBER_IN.x] = 0.01 * math.sin(w1 * t) + 0.001 * math.sin(w2 * t)
        inp[ABSORBER_IN.v] = 0.01 * w1 * math.cos(w1 * t) + 0.001 * w2 * math.cos(w2 * t)
        assert core.step(t, h) is None
        t += h
        rows.append(list(core.outputs))
    state = {k: v for k, v in core.s.items() if k != "hist"}
    assert lists or calls[0] == 1200
    return rows, state


# (a coil in a closed circuit is three states: the list version itself runs)
TWO_STATE = [(c, ld) for c in CASES for ld in LOADS
             if not (CASES[c].get("L", 0.0) > 0.0 and LOADS[ld] < math.inf)]


@pytest.mark.parametrize("sampled", [False, True], ids=["held", "sampled"])
@pytest.mark.parametrize("case,load", TWO_STATE, ids=[f"{c}-{ld}" for c, ld in TWO_STATE])
def test_two_state_loop_is_the_list_loop_bit_for_bit(case, load, sampled):
    params, R = CASES[case], LOADS[load]
    fast, fast_state = run(params, R, False, sampled)
    ref, ref_state = run(params, R, True, sampled)
    assert fast_state == ref_state
    for k, (a, b) in enumerate(zip(fast, ref)):
        assert a == b, (k, [ABSORBER_OUT(j).name for j, (x, y) in enumerate(zip(a, b))
                            if x != y][:3])
    # the motion crossed the gap (the case exercises the contact's events)
    assert any(abs(r[ABSORBER_OUT.F]) > 0.0 for r in fast)
