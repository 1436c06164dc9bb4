"""The MMR's compliant-clutch fast path (``_step_compliant``) against its general path.

``_step_compliant`` is a hand-inlined copy of ``_step_general`` for ``L = 0``
and ``K_c > 0`` (the vehicle configuration), kept because it is faster
(``benchmarks/bench_absorber_step.py``). Both integrate the same equations
with the same midpoint rule, substeps and event location, so they may differ
only by the rounding of a different order of operations: ``RTOL`` allows
that, accumulated over the steps, and nothing more (a wrong term, an event
handled differently or a missed loss moves the results by far more).
"""

import math

import pytest

from shockfmu.physics.mmr import MMRAbsorber
from shockfmu.physics.ports import ABSORBER_IN, ABSORBER_OUT

RTOL = 1e-9  # rounding of the operation order, accumulated over 1500 steps
STEPS = 1500
H = 1e-3

CASES = {
    "clutch lag": {"K_c": 2e7, "C_c": 2e3, "d_clutch": 2e-4},
    "vehicle": {"K_c": 5e6, "C_c": 2e3, "h_max": 1e-3},
    "no damping": {"K_c": 5e6, "C_c": 0.0, "d_clutch": 1e-4, "f_10": 0.0},
}
LOADS = {"23.4 ohm": 23.4, "open": math.inf}


def motion(t):
    """Two tones and an offset: reversals, rests near zero speed and overruns."""
    x = 0.004 * math.sin(2 * math.pi * 1.5 * t) + 0.001 * math.sin(2 * math.pi * 7.0 * t + 1.0)
    v = (0.004 * 2 * math.pi * 1.5 * math.cos(2 * math.pi * 1.5 * t)
         + 0.001 * 2 * math.pi * 7.0 * math.cos(2 * math.pi * 7.0 * t + 1.0))
    return x, v


def run(params, R, general):
    core = MMRAbsorber(**params)
    assert core.compliant_l0  # the configuration the fast path serves
    if general:
        core.compliant_l0 = False  # the same core, stepped by _step_general
    core.inputs[ABSORBER_IN.R_load] = R
    rows = []
    for k in range(STEPS):
        core.inputs[ABSORBER_IN.x], core.inputs[ABSORBER_IN.v] = motion((k + 1) * H)
        core.evaluate()
        assert core.step(k * H, H) is None
        s = core.s
        rows.append((core.outputs[ABSORBER_OUT.F], s["phi"], s["v_s"], s["E_mech"],
                     s["E_harv"], s["E_loss"]))
    return rows, core


@pytest.mark.parametrize("R", LOADS.values(), ids=LOADS.keys())
@pytest.mark.parametrize("params", CASES.values(), ids=CASES.keys())
def test_fast_path_matches_general_path(params, R):
    fast, core_fast = run(params, R, general=False)
    general, core_general = run(params, R, general=True)
    names = ("F", "phi", "v_s", "E_mech", "E_harv", "E_loss")
    # Scale per column: its largest magnitude (a column that crosses zero has no
    # relative error there).
    scale = [max(abs(r[j]) for r in general) or 1.0 for j in range(len(names))]
    for k, (a, b) in enumerate(zip(fast, general)):
        for j, name in enumerate(names):
            assert a[j] == pytest.approx(b[j], rel=0, abs=RTOL * scale[j]), (
                f"{name} at step {k}: fast {a[j]!r}, general {b[j]!r}")
    assert core_fast.s["dir"] == core_general.s["dir"]
    assert core_fast.energy_ledger() == pytest.approx(core_general.energy_ledger(), rel=RTOL)
    # The case exercises the clutch: wound up, and fully released (overrunning).
    assert max(r[1] for r in general) > 0.0
    assert min(r[1] for r in general) <= -params.get("d_clutch", 0.0)
