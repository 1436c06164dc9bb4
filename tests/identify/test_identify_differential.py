"""Differential test: identify's prediction is the physics core, for every variant and effect.

For each variant and each effect of its vocabulary switched on in turn,
identify's prediction (:func:`shockfmu.identify.calibrate.predict` on the
FMU parameters :func:`~shockfmu.identify.calibrate.fmu_start` builds) is
compared with the variant's physics core stepped here by hand through the
unit protocol (inputs of sample ``k + 1`` held over ``[t_k, t_{k+1})``,
outputs read after the step). They must agree to 1e-6 of the force range.
A second check shows that the effect is really switched on in the core: it
changes the force by more than 1 % of the range.
"""

import math

import numpy as np
import pytest

from shockfmu.identify import calibrate
from shockfmu.identify.data import Record
from shockfmu.identify.models import APPLICABLE
from shockfmu.physics import registry

RTOL = 1e-6

#: screening parameters of each variant's baseline (plausible magnitudes)
BASE = {
    "rack_pinion": {"m_eq": 250.0, "C_eq": 3600.0, "k_V": 45.0},
    "mmr": {"m_s": 50.0, "c_g": 1000.0, "tau_s": 0.05, "k_V": 20.0},
    "ball_screw_mmr": {"m_s": 50.0, "c_g": 1000.0, "tau_s": 0.05, "k_V": 20.0},
    "viscous": {"c": 3000.0},
}
#: screening parameters of each effect
EFFECT = {
    "inertia": {"m_rack": 20.0},
    "viscous_friction": {"k_v": 400.0},
    "coulomb_friction": {"F_c": 60.0},
    "stribeck_friction": {"F_c": 30.0, "F_s": 90.0, "v_s": 0.01},
    "hysteresis": {"F_hyst": 60.0, "x_hyst": 1e-3},
    "force_offset": {"F_offset": 40.0},
    "sensor_delay": {"t_delay": 0.01},
    "inductance": {"tau_L": 0.02},
    "asymmetric_damping": {"c_rebound": 3600.0, "c_jounce": 1500.0},
    "compliance": {"K_b": 3e5, "K_c": 1e6, "C_c": 2e3},
    "backlash": {"m_rack": 3.0, "m_1": 247.0, "c_1": 3600.0, "B": 1e-3, "K_b": 1e7,
                 "C_b": 2e4},
    "clutch_engagement_lag": {"K_c": 1e6, "C_c": 2e3, "d_clutch": 5e-4},
}
META = {"R_internal": 0.8, "R_external": 1.0}

CASES = [(v, e) for v in ("rack_pinion", "mmr", "ball_screw_mmr", "viscous")
         for e in (None,) + APPLICABLE[v]]


def record():
    t = np.arange(0.0, 2.0, 1e-3)
    w1, w2 = 2 * math.pi * 1.5, 2 * math.pi * 4.1
    x = 0.008 * np.sin(w1 * t) + 0.002 * np.sin(w2 * t + 1.0)
    v = 0.008 * w1 * np.cos(w1 * t) + 0.002 * w2 * np.cos(w2 * t + 1.0)
    return Record("synthetic", t, x, x, v, np.gradient(v, t), force=np.zeros_like(t),
                  voltage=np.zeros_like(t))


def by_hand(variant, params, inputs, rec):
    core = registry.make(variant, **params)
    names = [o.name for o in core.OUTPUTS]
    iF = names.index("F")
    for name in ("R_load", "R_jounce", "R_rebound"):
        core.inputs[core.IN[name]] = inputs[name]
    core.inputs[core.IN.x], core.inputs[core.IN.v] = float(rec.x[0]), float(rec.v[0])
    core.evaluate()
    F = [core.outputs[iF]]
    for k in range(len(rec) - 1):
        core.inputs[core.IN.x], core.inputs[core.IN.v] = float(rec.x[k + 1]), float(rec.v[k + 1])
        assert core.step(float(rec.t[k]), float(rec.t[k + 1] - rec.t[k])) is None
        F.append(core.outputs[iF])
    return np.asarray(F)


@pytest.mark.parametrize("variant,effect", CASES, ids=[f"{v}-{e}" for v, e in CASES])
def test_identify_prediction_is_the_core(variant, effect):
    rec = record()
    effects = () if effect is None else (effect,)
    phys = dict(BASE[variant])
    if effect is not None:
        phys.update(EFFECT[effect])
    p, i = calibrate.fmu_start(variant, effects, phys, META, [rec])
    F_id = calibrate.predict(variant, p, i, rec)["F"]
    F_core = by_hand(variant, p, i, rec)
    span = float(np.ptp(F_core[calibrate.SETTLE:]))  # without the first step from rest
    assert span > 0
    assert np.max(np.abs(F_id - F_core)) <= RTOL * span
    if effect is not None:
        p0, i0 = calibrate.fmu_start(variant, (), BASE[variant], META, [rec])
        F0 = calibrate.predict(variant, p0, i0, rec)["F"]
        d = np.abs(F_id - F0)[calibrate.SETTLE:]
        assert np.max(d) > 0.01 * span, "the effect does not act in the core"


@pytest.mark.parametrize("variant", ["rack_pinion", "mmr", "ball_screw_mmr"])
def test_lumped_quantities_through_fmu_parameters(variant):
    # the baseline's lumped mass, damping and voltage gain come back from the FMU
    # parameters they were expressed through (ch. 2.2.5, ch. 4 eq. 8)
    rec = record()
    p, i = calibrate.fmu_start(variant, (), BASE[variant], META, [rec])
    core = registry.make(variant, **p)
    n, eta = calibrate.ratio(variant, p)
    R_tot = p["R_internal"] + i["R_load"]
    c_gen = n * n * p["k_t"] * p["k_e"] / (eta * R_tot)
    k_V = i["R_load"] * n * p["k_e"] / R_tot
    b = BASE[variant]
    assert k_V == pytest.approx(b["k_V"], rel=1e-12)
    if variant == "rack_pinion":
        assert c_gen == pytest.approx(b["C_eq"], rel=1e-12)
        assert core.m1 + p["m_rack"] == pytest.approx(b["m_eq"], rel=1e-12)
    else:
        assert c_gen == pytest.approx(b["c_g"], rel=1e-12)
        assert core.m_s == pytest.approx(b["m_s"], rel=1e-9)
