"""The calibrated model is the FMU's own physics core, with the FMU's parameter names.

The screening fit (:mod:`shockfmu.identify.fit` with the fast forms of
:mod:`shockfmu.identify.models`) ranks the effects and gives starting
values. Everything identify *reports and writes* is then the physics core
of the variant (:mod:`shockfmu.physics`), driven over the measured
trajectory exactly as a host drives the FMU
(:func:`shockfmu.physics.trajectory.drive`):

1. :func:`fmu_start` maps the screening parameters to a complete set of FMU
   parameters and input start values (lumped quantities through the
   physical ones, see below), with every effect that is not in the model
   switched off;
2. :func:`refine` adjusts those FMU parameters by least squares on the
   training samples, the core in the loop;
3. :func:`predict` is the model's prediction, so the ``.ssv`` holding
   :func:`changed` reproduces it in the FMU.

Lumped quantities through FMU parameters
----------------------------------------
``n`` is the generator speed per unit input speed, ``R_tot = R_internal + R_load``.

* voltage gain ``k_V = R_load n k_e / R_tot``: sets ``k_e``;
* generator damping ``n^2 k_t k_e / (eta R_tot)`` (``C_eq`` of ch. 2.2.5 with
  the friction terms off, ``c_g`` of ch. 4): sets ``k_t``;
* reflected (rack-pinion ``m_1``, ch. 2.2) or flywheel mass (``m_s``, ch. 4
  eq. 8): sets ``J_m`` (the other inertias are kept, and zeroed only when
  the fitted mass is smaller than they alone give);
* direction-dependent damping: the load in jounce ``R_jounce`` (input).
"""

import math

import numpy as np
from scipy.optimize import least_squares

from shockfmu.errors import ParameterError
from shockfmu.physics import registry
from shockfmu.physics.ballscrew import backdrive_efficiency
from shockfmu.physics.trajectory import drive

#: effect -> FMU parameters refined with the core in the loop (per variant family)
REFINED = {
    "inertia": ("m_rack",),
    "viscous_friction": ("k_v",),
    "coulomb_friction": ("F_c",),
    "stribeck_friction": ("F_c", "F_s", "v_s"),
    "hysteresis": ("F_hyst", "x_hyst"),
    "force_offset": ("F_offset",),
    "sensor_delay": ("t_delay",),
    "inductance": ("L",),
    "backlash": ("B", "K_b", "m_rack"),
    "compliance": ("K_b",),
    "clutch_engagement_lag": ("K_c", "d_clutch"),
    "asymmetric_damping": ("R_jounce",),
}
#: parameters that may change sign (refined on a linear scale)
SIGNED = {"F_offset"}
#: samples of each record used by the refinement (a prefix of its training part)
REFINE_SAMPLES = 4000
#: least-squares iterations of the refinement
REFINE_NFEV = 12


def is_mmr(variant):
    return variant in ("mmr", "ball_screw_mmr")


def _defaults(variant):
    return {v.name: v.start for v in registry.absorber_class(variant).PARAMETERS}


def known(variant, meta):
    """Known FMU parameters from the sidecar and options (names of the variant's FMU)."""
    d = _defaults(variant)
    return {k: float(v) for k, v in meta.items()
            if k in d and isinstance(v, (int, float)) and not isinstance(v, bool)}


def ratio(variant, p):
    """Generator speed per input speed ``n`` [rad/m] and efficiency ``eta``."""
    if variant == "rack_pinion" or variant == "mmr":
        return p["k_h"] * p["k_b"] / p["r_pinion"], p["eta"]
    if variant == "ball_screw_mmr":
        eta = p["eta_gear"] * backdrive_efficiency(p["lead"], p["d_p"], p["mu_t"], p["mu_b"])
        return 2.0 * math.pi * p["k_h"] / p["lead"], eta
    return None, None


def _off(variant):
    """Every effect switched off (the calibrated baseline's starting point)."""
    off = {"F_c": 0.0, "F_s": 0.0, "k_v": 0.0, "F_hyst": 0.0, "F_offset": 0.0, "t_delay": 0.0}
    if variant == "rack_pinion":
        off.update(f_10=0.0, L=0.0, K_b=0.0, B=0.0, C_b=0.0)
    elif is_mmr(variant):
        off.update(f_10=0.0, L=0.0, K_c=0.0, C_c=0.0, d_clutch=0.0, m_rack=0.0)
    else:
        off.update(m_rack=0.0)
    return off


def _set_mass(variant, p, mass):
    """Set ``J_m`` (and, if needed, the other inertias to 0) for a reflected ``mass`` [kg]."""
    mass = max(float(mass), 0.0)
    if variant == "rack_pinion":
        r2e = p["r_pinion"] ** 2 * p["eta"]
        g = p["k_h"] ** 2 * p["k_b"] ** 2
        J = (mass * r2e - p["J_G"]) / g
        if J < 0.0:
            p["J_G"], J = mass * r2e, 0.0
        p["J_m"] = J
    elif variant == "mmr":
        r2 = p["r_pinion"] ** 2
        g = p["k_h"] ** 2 * p["k_b"] ** 2
        J = (mass * r2 - p["J_g"] * p["k_b"] ** 2 - p["J_b"]) / g
        if J < 0.0:
            p["J_g"] = p["J_b"] = 0.0
            J = mass * r2 / g
        p["J_m"] = max(J, 1e-12)
    elif variant == "ball_screw_mmr":
        g2 = (2.0 * math.pi / p["lead"]) ** 2
        J = (mass / g2 - p["J_screw"]) / p["k_h"] ** 2
        if J < 0.0:
            p["J_screw"] = 0.0
            J = mass / g2 / p["k_h"] ** 2
        p["J_m"] = max(J, 1e-12)


def fmu_start(variant, effects, phys, meta, records):
    """FMU parameters and input start values from the screening fit.

    Parameters
    ----------
    variant : str
    effects : sequence of str
        Effects in the model; every other effect is switched off.
    phys : dict
        Screening parameters (:meth:`shockfmu.identify.models.Model.physical`).
    meta : dict
        Known constants (sidecar and options).
    records : list of Record
        The data (for the travel ``x_max``).

    Returns
    -------
    params : dict
        Complete FMU parameter set.
    inputs : dict
        ``R_load``, ``R_jounce``, ``R_rebound`` [ohm].
    """
    p = _defaults(variant)
    p.update(known(variant, meta))
    p.update(_off(variant))
    e = set(effects)
    R_e = float(meta.get("R_external", registry.absorber_class(variant).INPUTS[2].start))
    inputs = {"R_load": R_e, "R_jounce": 0.0, "R_rebound": 0.0}
    x_amp = max(float(np.max(np.abs(r.x))) for r in records)
    if x_amp >= p["x_max"]:
        p["x_max"] = 1.5 * x_amp
    g = phys.get
    if variant == "viscous":
        if "asymmetric_damping" in e:
            p["c_rebound"], p["c_jounce"] = g("c_rebound", 0.0), g("c_jounce", 0.0)
        else:
            p["c_rebound"] = p["c_jounce"] = g("c", 0.0)
    else:
        n, eta = ratio(variant, p)
        R_tot = p["R_internal"] + R_e
        if g("k_V") is not None and R_e > 0:
            p["k_e"] = max(abs(g("k_V")) * R_tot / (R_e * n), 1e-9)
        if variant == "rack_pinion":
            if "backlash" in e:
                damp = g("c_1", 0.0)
                p["m_rack"] = g("m_rack", p["m_rack"])
                mass = g("m_1", 0.0)
                p["B"], p["K_b"], p["C_b"] = g("B"), g("K_b"), g("C_b")
            else:
                damp = g("C_eq", g("c_rebound"))
                if "compliance" in e:
                    p["m_rack"] = 0.0
                    p["K_b"], p["B"], p["C_b"] = g("K_b"), 0.0, 0.0
                m_eq = g("m_eq", 0.0)
                if m_eq < p["m_rack"]:
                    p["m_rack"] = max(m_eq, 0.0)
                mass = m_eq - p["m_rack"]
            _set_mass(variant, p, mass)
        else:
            damp = g("c_g", 0.0)
            _set_mass(variant, p, g("m_s", 0.0))
            if "clutch_engagement_lag" in e or "compliance" in e:
                p["K_c"], p["C_c"] = g("K_c"), g("C_c")
                p["d_clutch"] = g("d_clutch", 0.0) if "clutch_engagement_lag" in e else 0.0
            p["m_rack"] = g("m_rack", 0.0)
        p["k_t"] = max(float(damp or 0.0), 1e-6) * eta * R_tot / (n * n * p["k_e"])
        if "asymmetric_damping" in e:
            G = n * n * p["k_t"] * p["k_e"] / eta
            cj = g("c_jounce", 0.0)
            inputs["R_jounce"] = max(G / cj - p["R_internal"], 1e-3) if cj > 0 else R_e
        if "inductance" in e:
            p["L"] = g("tau_L", 0.0) * R_tot
    for k in ("k_v", "F_c", "F_hyst", "x_hyst", "F_offset", "t_delay", "v_s"):
        if k in phys and k in p:
            p[k] = float(phys[k])
    if "stribeck_friction" in e:
        p["F_s"] = max(g("F_s", 0.0), p["F_c"])
    if "inertia" in e:
        p["m_rack"] = g("m_rack", 0.0)
    if "sensor_delay" in e:
        p["t_delay"] = min(max(p["t_delay"], 0.0), 1.0)
    return p, inputs


#: samples at the start of a record left out of every fit and error: the core starts at
#: rest, so its first step takes the whole jump to the measured velocity (an impulse
#: ``m v_1`` over one step)
SETTLE = 2


def settled(rec):
    """Mask of the samples after the core's first step from rest (see ``SETTLE``)."""
    m = np.ones(len(rec), bool)
    m[:SETTLE] = False
    return m


def predict(variant, params, inputs, rec):
    """Force and voltage of the core along one record.

    Returns
    -------
    dict
        ``{"F": ndarray, "V": ndarray}``.
    """
    core = registry.make(variant, **params)
    out = drive(core, rec.t, rec.x, rec.v, R_load=inputs["R_load"],
                R_jounce=inputs["R_jounce"], R_rebound=inputs["R_rebound"])
    return {"F": np.asarray(out["F"]), "V": np.asarray(out["V_gen"])}


def _signals(rec):
    return {"F": rec.force, "V": rec.voltage}


def _prefix(rec, n):
    from dataclasses import replace

    if len(rec) <= n:
        return rec
    sl = slice(0, n)
    return replace(rec, t=rec.t[sl], x=rec.x[sl], xs=rec.xs[sl], v=rec.v[sl], a=rec.a[sl],
                   force=None if rec.force is None else rec.force[sl],
                   voltage=None if rec.voltage is None else rec.voltage[sl],
                   current=None if rec.current is None else rec.current[sl])


def refined_names(variant, effects, params, inputs, records):
    """FMU parameters (and inputs) that :func:`refine` adjusts for this model."""
    names = []
    if variant == "viscous":
        names += ["c_rebound", "c_jounce"] if "asymmetric_damping" in effects else ["c_rebound"]
    else:
        names += ["k_t", "J_m"]
        if records[0].voltage is not None:
            names.append("k_e")
    for eff in effects:
        if variant == "viscous" and eff == "asymmetric_damping":
            continue
        if is_mmr(variant) and eff == "compliance":
            names.append("K_c")
            continue
        for k in REFINED.get(eff, ()):
            if k not in names:
                names.append(k)
    return names


def refine(variant, effects, params, inputs, records, masks, weights, names=None,
           max_nfev=REFINE_NFEV):
    """Least-squares refinement of FMU parameters with the core in the loop.

    Parameters
    ----------
    variant, effects
        The model.
    params, inputs : dict
        Starting FMU parameters and inputs (:func:`fmu_start`).
    records, masks
        Data and training masks.
    weights : dict
        Channel (``"F"``, ``"V"``) to the scale its residual is divided by
        (the channel's noise floor or RMS).
    names : list of str, optional
        Parameters to adjust (default :func:`refined_names`).

    Returns
    -------
    params, inputs : dict
        The refined copies (the start is kept when the refinement does not
        lower the training cost).
    """
    names = names or refined_names(variant, effects, params, inputs, records)
    recs, ms = [], []
    for r, m in zip(records, masks):
        n = min(len(r), REFINE_SAMPLES)
        recs.append(_prefix(r, n))
        ms.append(m[:n] & settled(r)[:n])
    p0, i0 = dict(params), dict(inputs)
    signed = [k in SIGNED for k in names]
    scale = []
    u0 = []
    for k, s in zip(names, signed):
        val = i0[k] if k in i0 else p0[k]
        if s:
            sc = max(abs(val), 1.0)
            scale.append(sc)
            u0.append(val / sc)
        else:
            scale.append(1.0)
            u0.append(math.log(max(val, 1e-12)))
    u0 = np.array(u0)

    def unpack(u):
        p, i = dict(p0), dict(i0)
        for k, s, sc, uj in zip(names, signed, scale, u):
            val = uj * sc if s else math.exp(uj)
            (i if k in i else p)[k] = val
        if variant == "rack_pinion" and p["B"] > 0.0 and p["K_b"] <= 0.0:
            p["B"] = 0.0
        if p.get("F_s", 0.0) < p.get("F_c", 0.0) and "stribeck_friction" not in effects:
            p["F_s"] = 0.0
        p["t_delay"] = min(p["t_delay"], 1.0)
        if variant == "viscous" and "asymmetric_damping" not in effects:
            p["c_jounce"] = p["c_rebound"]  # one damping coefficient both ways
        return p, i

    def resid(u):
        p, i = unpack(u)
        out = []
        try:
            for r, m in zip(recs, ms):
                pr = predict(variant, p, i, r)
                for ch, y in _signals(r).items():
                    if y is not None:
                        out.append((pr[ch][m] - y[m]) / weights[ch])
        except (ParameterError, ValueError, ArithmeticError):
            return np.full(sum(int(m.sum()) for m in ms) * len(weights), 1e3)
        res = np.concatenate(out)
        return np.where(np.isfinite(res), res, 1e3)

    r0 = resid(u0)
    c0 = float(r0 @ r0)
    try:
        sol = least_squares(resid, u0, method="trf", diff_step=1e-3, max_nfev=max_nfev,
                            x_scale=1.0)
    except (ValueError, ArithmeticError):
        return p0, i0
    if not (sol.cost * 2.0 < c0):
        return p0, i0
    return unpack(sol.x)


def changed(variant, params, inputs):
    """Parameters and input start values that differ from the FMU's defaults."""
    d = _defaults(variant)
    p = {k: float(v) for k, v in params.items() if k in d and float(v) != d[k]}
    cls = registry.absorber_class(variant)
    starts = {v.name: v.start for v in cls.INPUTS}
    i = {k: float(v) for k, v in inputs.items() if float(v) != starts[k]}
    return p, i


def nrmse(records, preds, masks, ch):
    """Pooled NRMSE of channel ``ch`` over the masked samples (``None`` without the signal)."""
    num = den = 0.0
    for r, p, m in zip(records, preds, masks):
        y = _signals(r)[ch]
        if y is None:
            return None
        m = m & settled(r)
        e = p[ch][m] - y[m]
        num += float(e @ e)
        den += float(y[m] @ y[m])
    return math.sqrt(num / den) if den > 0 else None


def metrics(records, preds, masks):
    """``{"force_nrmse", "voltage_nrmse"}`` of core predictions."""
    return {"force_nrmse": nrmse(records, preds, masks, "F"),
            "voltage_nrmse": nrmse(records, preds, masks, "V")}


def default_fmu(variant, meta, records):
    """The FMU as shipped (defaults, known constants, the data's load): parameters, inputs."""
    p = _defaults(variant)
    p.update(known(variant, meta))
    R_e = float(meta.get("R_external", registry.absorber_class(variant).INPUTS[2].start))
    x_amp = max(float(np.max(np.abs(r.x))) for r in records)
    if x_amp >= p["x_max"]:
        p["x_max"] = 1.5 * x_amp
    return p, {"R_load": R_e, "R_jounce": 0.0, "R_rebound": 0.0}
