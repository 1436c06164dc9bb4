"""Differential test: every prediction identify makes is the physics core's.

For each variant and each effect of its vocabulary switched on in turn:

* the **screening form** (the linear-in-parameters model that ranks the
  effects, :func:`shockfmu.identify.fit.solve_fixed` on
  :class:`~shockfmu.identify.models.Model`) predicts the same force and
  voltage as the variant's core with the FMU parameters
  :meth:`~shockfmu.identify.models.Model.fmu` maps the fit to;
* that core, as identify drives it (:func:`shockfmu.identify.models.run`),
  equals the core stepped here by hand through the unit protocol, with the
  parameter ``sampled = 1`` that identify's ``.ssv`` sets (inputs of sample
  ``k + 1`` set before the step over ``[t_k, t_{k+1})``, outputs read after it).

Both to 1e-6 of the force (voltage) range. A third check shows that the effect
really acts in the core: it changes the force by more than 1 % of the range.
The screening's fitted coefficients are not special values: after a fit to
data made by the core itself, the form and the core still agree.
"""

import math

import numpy as np
import pytest

from shockfmu.identify.data import Record
from shockfmu.identify.fit import SETTLE, fit, solve_fixed, train_masks
from shockfmu.identify.models import (APPLICABLE, SAMPLED, Context, Model, input_gains,
                                      reflected_mass, run, set_mass)
from shockfmu.physics import registry
from shockfmu.physics.transmission import (equivalent_damping, flywheel_mass_ch4,
                                           rack_pinion_ratio)

RTOL = 1e-6

#: nonlinear parameters (plausible magnitudes)
THETA = {"tau_s": 0.05, "v_s": 0.01, "x_hyst": 1e-3, "tau_L": 0.02, "R_jounce": 2.5,
         "t_delay": 0.01, "B": 1e-3, "tau_1": 0.07, "f_contact": 60.0, "d_clutch": 5e-4,
         "f_clutch": 30.0}
#: linear coefficients (Table 2.1 magnitudes for the rack-pinion)
BETA = {"c": 3000.0, "c_rebound": 3600.0, "c_jounce": 1500.0, "m_eq": 250.0,
        "k_t": 0.055 * 0.07, "k_e": 0.07, "c_g": 1000.0, "m_s": 50.0, "m_rack": 20.0,
        "m_1": 247.0, "k_v": 400.0, "F_c": 30.0, "dF_s": 60.0, "F_hyst": 60.0,
        "F_offset": 40.0}
META = {"R_internal": 0.8, "R_external": 1.0}

CASES = [(v, e) for v in ("rack_pinion", "mmr", "ball_screw_mmr", "viscous")
         for e in (None,) + APPLICABLE[v]]


def record():
    t = np.arange(0.0, 2.0, 1e-3)
    w1, w2 = 2 * math.pi * 1.5, 2 * math.pi * 4.1
    x = 0.008 * np.sin(w1 * t) + 0.002 * np.sin(w2 * t + 1.0)
    v = 0.008 * w1 * np.cos(w1 * t) + 0.002 * w2 * np.cos(w2 * t + 1.0)
    return Record("synthetic", t, x, x, v, np.gradient(v, t), force=np.zeros_like(t),
                  voltage=np.zeros_like(t), n_cycles=3, cycle_starts=np.array([0, 667, 1333]))


def by_hand(variant, params, inputs, rec):
    core = registry.make(variant, **dict(params, **SAMPLED))  # as the written .ssv sets it
    names = [o.name for o in core.OUTPUTS]
    iF, iV = names.index("F"), names.index("V_gen")
    values = dict(inputs)
    inp = [v.name for v in core.INPUTS]

    def set_inputs(k):
        values.update(x=float(rec.x[k]), v=float(rec.v[k]))
        core.inputs[:] = [values[n] for n in inp]
    set_inputs(0)
    core.evaluate()
    F, V = [core.outputs[iF]], [core.outputs[iV]]
    for k in range(len(rec) - 1):
        set_inputs(k + 1)
        assert core.step(float(rec.t[k]), float(rec.t[k + 1] - rec.t[k])) is None
        F.append(core.outputs[iF])
        V.append(core.outputs[iV])
    return np.asarray(F), np.asarray(V)


def model_of(variant, effect, rec):
    m = Model(variant, () if effect is None else (effect,), Context([rec], META))
    th = {p.name: THETA[p.name] for p in m.params()}
    cols = m.columns(rec, th)
    beta = {c.name: BETA[c.name] for ch in cols for c in cols[ch]}
    return m, th, beta


def _close(a, b, span):
    return float(np.max(np.abs(a - b))) <= RTOL * span


@pytest.mark.parametrize("variant,effect", CASES, ids=[f"{v}-{e}" for v, e in CASES])
def test_screening_form_is_the_core(variant, effect):
    rec = record()
    m, th, beta = model_of(variant, effect, rec)
    screening = solve_fixed(m, [rec], th, beta)
    p, i = m.fmu(th, beta)
    core = run(variant, p, i, rec)
    F_hand, V_hand = by_hand(variant, p, i, rec)
    span = float(np.ptp(F_hand[SETTLE:]))  # without the first step from rest
    assert span > 0
    assert _close(screening["F"][0], F_hand, span)
    assert _close(core["F"], F_hand, span)
    if variant != "viscous":
        vspan = float(np.ptp(V_hand))
        assert vspan > 0
        assert _close(screening["V"][0], V_hand, vspan)
        assert _close(core["V"], V_hand, vspan)
    if effect is not None:
        m0, th0, beta0 = model_of(variant, None, rec)
        F0 = run(variant, *m0.fmu(th0, beta0), rec)["F"]
        d = np.abs(core["F"] - F0)[SETTLE:]
        assert np.max(d) > 0.01 * span, "the effect does not act in the core"


@pytest.mark.parametrize("variant,effect", [("rack_pinion", "backlash"), ("mmr", "compliance"),
                                            ("rack_pinion", "asymmetric_damping"),
                                            ("ball_screw_mmr", "sensor_delay")])
def test_fitted_screening_is_the_core(variant, effect):
    # coefficients from a fit to data the core made (not hand-picked values)
    rec = record()
    m, th, beta = model_of(variant, effect, rec)
    F, V = by_hand(variant, *m.fmu(th, beta), rec)
    rng = np.random.default_rng(3)
    rec.force = F + rng.normal(0.0, 0.01 * np.std(F), len(F))
    rec.voltage = V + rng.normal(0.0, 0.01 * np.std(V), len(V))
    f = fit(m, [rec], train_masks([rec]), warm=th, fixed=set(th))
    pred = f.predict([rec])
    p, i = f.fmu()
    F2, V2 = by_hand(variant, p, i, rec)
    assert _close(pred["F"][0], F2, float(np.ptp(F2[SETTLE:])))
    assert _close(pred["V"][0], V2, float(np.ptp(V2)))


def test_lumped_quantities_through_fmu_parameters():
    # the baseline's lumped mass, damping and voltage gain, read from the cores, are the
    # thesis's expressions of the FMU parameters (ch. 2.2.5 eq. 10, ch. 4 eq. 8)
    p = registry.parameters("rack_pinion", {"K_b": 0.0, "B": 0.0, "L": 0.0})
    R = 1.8 - p["R_internal"]
    n = rack_pinion_ratio(p["k_h"], p["k_b"], p["r_pinion"])
    damping, gain = input_gains("rack_pinion", p, R)
    # (k_b = 1 in Table 2.1, so k_h alone is the gear ratio of eq. 10)
    assert damping == pytest.approx(equivalent_damping(p["k_h"], p["k_t"], p["k_e"],
                                                       p["r_pinion"], p["eta"], 1.8), rel=1e-12)
    assert gain == pytest.approx(R * n * p["k_e"] / 1.8, rel=1e-12)
    q = registry.parameters("mmr")
    assert reflected_mass("mmr", q) == pytest.approx(
        flywheel_mass_ch4(q["J_m"], q["J_g"], q["J_b"], q["k_h"], q["k_b"], q["r_pinion"]),
        rel=1e-12)
    for variant in ("rack_pinion", "mmr", "ball_screw_mmr"):
        q = registry.parameters(variant, {"B": 0.0} if variant == "rack_pinion" else {})
        set_mass(variant, q, 123.0)
        assert reflected_mass(variant, q) == pytest.approx(123.0, rel=1e-12)
        set_mass(variant, q, 1e-3)  # below the other inertias alone: they go to 0
        assert reflected_mass(variant, q) == pytest.approx(1e-3, rel=1e-9)
