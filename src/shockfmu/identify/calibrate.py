"""The calibrated model is the FMU's own physics core, with the FMU's parameter names.

The screening fit (:mod:`shockfmu.identify.fit` on the forms of
:mod:`shockfmu.identify.models`, which are the physics cores' own outputs)
ranks the effects and gives starting values. Everything identify *reports
and writes* is then the physics core of the variant (:mod:`shockfmu.physics`),
driven over the measured trajectory exactly as a host drives the FMU
(:func:`shockfmu.physics.trajectory.drive`):

1. :meth:`shockfmu.identify.models.Model.fmu` maps the screening fit to a
   complete set of FMU parameters and input start values (lumped quantities
   through the physical ones), with every effect that is not in the model
   switched off;
2. :func:`refine` adjusts those FMU parameters by least squares on the
   training samples, the core in the loop, every channel weighted by its
   noise floor;
3. :func:`predict` is the model's prediction, so the ``.ssv`` holding
   :func:`changed` reproduces it in the FMU.
"""

import math

import numpy as np
from scipy.optimize import least_squares

from shockfmu.errors import ParameterError
from shockfmu.identify.fit import SETTLE, settled, trained_length
from shockfmu.identify.models import (defaults, is_mmr, known, load_start, run, switched_off,
                                      travel)
from shockfmu.physics import registry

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
    "compliance": ("K_b", "m_rack"),
    "clutch_engagement_lag": ("K_c", "d_clutch"),
    "asymmetric_damping": ("R_jounce",),
}
#: parameters that may change sign (refined on a linear scale)
SIGNED = {"F_offset"}
#: samples of each record used by the refinement (a prefix of its training part)
REFINE_SAMPLES = 4000
#: least-squares iterations of the refinement
REFINE_NFEV = 12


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
    """FMU parameters (and inputs) that :func:`refine` adjusts for this model.

    Parameters
    ----------
    variant : str
        Variant name.
    effects : sequence of str
        Effects in the model.
    params : dict
        FMU parameters (unused; the names depend on the structure only).
    inputs : dict
        Input start values (unused).
    records : list of Record
        The data (``k_e`` is refined only with a measured voltage).

    Returns
    -------
    list of str
        Parameter and input names.
    """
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
    variant : str
        Variant name.
    effects : sequence of str
        Effects in the model.
    params, inputs : dict
        Starting FMU parameters and inputs (:meth:`~shockfmu.identify.fit.Fit.fmu`).
    records : list of Record
        The data.
    masks : list of ndarray of bool
        Training samples per record [-].
    weights : dict
        Channel (``"F"``, ``"V"``) to the scale its residual is divided by
        (the channel's noise floor or RMS).
    names : list of str, optional
        Parameters to adjust (default :func:`refined_names`).
    max_nfev : int
        Largest number of core evaluations of the least-squares solver.

    Returns
    -------
    params, inputs : dict
        The refined copies (the start is kept when the refinement does not
        lower the training cost).
    """
    names = names or refined_names(variant, effects, params, inputs, records)
    recs, ms = [], []
    for r, m in zip(records, masks):
        n = trained_length(m, min(len(r), REFINE_SAMPLES))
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
                pr = run(variant, p, i, r)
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
    """Parameters and input start values that differ from the FMU's defaults.

    Parameters
    ----------
    variant : str
        Variant name.
    params : dict
        FMU parameters.
    inputs : dict
        Input start values [ohm].

    Returns
    -------
    params, inputs : dict
        The entries that differ from the FMU's defaults.
    """
    d = defaults(variant)
    p = {k: float(v) for k, v in params.items() if k in d and float(v) != d[k]}
    cls = registry.absorber_class(variant)
    starts = {v.name: v.start for v in cls.INPUTS}
    i = {k: float(v) for k, v in inputs.items() if float(v) != starts[k]}
    return p, i


def nrmse(records, preds, masks, ch):
    """Pooled NRMSE of channel ``ch`` over the masked samples.

    Parameters
    ----------
    records : list of Record
        The data.
    preds : list of dict
        Core predictions per record (:func:`predict`).
    masks : list of ndarray of bool
        Samples to evaluate per record [-] (the first ``SETTLE`` are left out).
    ch : str
        ``"F"`` or ``"V"``.

    Returns
    -------
    float or None
        ``RMS(error) / RMS(signal)`` [-], ``None`` without the signal.
    """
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
    """Force and voltage NRMSE of core predictions.

    Parameters
    ----------
    records : list of Record
        The data.
    preds : list of dict
        Core predictions per record.
    masks : list of ndarray of bool
        Samples to evaluate per record [-].

    Returns
    -------
    dict
        ``{"force_nrmse", "voltage_nrmse"}`` [-] (``None`` for an absent signal).
    """
    return {"force_nrmse": nrmse(records, preds, masks, "F"),
            "voltage_nrmse": nrmse(records, preds, masks, "V")}


def default_fmu(variant, meta, records):
    """The FMU as shipped (defaults, known constants, the data's load).

    Parameters
    ----------
    variant : str
        Variant name.
    meta : dict
        Known constants (sidecar and options).
    records : list of Record
        The data (for the travel ``x_max``).

    Returns
    -------
    params, inputs : dict
        FMU parameters and input start values.
    """
    p = defaults(variant)
    p.update(known(variant, meta))
    travel(p, max(float(np.max(np.abs(r.x))) for r in records))
    return p, {"R_load": load_start(variant, meta), "R_jounce": 0.0, "R_rebound": 0.0}
