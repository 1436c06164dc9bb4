"""``shockfmu identify``: from measured data to a better model.

Pipeline (one module per step):

1. :mod:`~shockfmu.identify.data` -- load CSV + sidecar, validate, derive ``v``, ``a``;
2. :mod:`~shockfmu.identify.models` -- the physics cores as screening forms, linear in most parameters;
3. :mod:`~shockfmu.identify.fit` -- separable least squares, held-out NRMSE, scores;
4. :mod:`~shockfmu.identify.rank` -- ranked candidates with evidence, extended model;
5. :mod:`~shockfmu.identify.report` -- ``report.json``, ``report.html`` with plots;
6. :mod:`~shockfmu.identify.ssv` -- the extended model as an SSP parameter set.

Examples
--------
>>> from shockfmu.identify import identify                 # doctest: +SKIP
>>> rep = identify(["bench.csv"], variant="rack_pinion", out="out/bench")  # doctest: +SKIP
>>> rep.verdict                                             # doctest: +SKIP
'backlash'
"""

import math

import numpy as np

from shockfmu.errors import DataError
from shockfmu.identify import calibrate as _cal
from shockfmu.identify.data import load
from shockfmu.identify.fit import PENALTY, combined, train_masks
from shockfmu.identify.noise import floors
from shockfmu.identify.fit import evaluate as _evaluate
from shockfmu.identify.models import APPLICABLE, Context, run
from shockfmu.identify.rank import baseline_model, extend, rank
from shockfmu.identify.report import Report

__all__ = ["identify", "Report"]


def identify(paths, variant=None, out=None, penalty=None, progress=None, warn=None,
             **overrides):
    """Identify what a model of the absorber misses, from measured data.

    Parameters
    ----------
    paths : str or list of str
        CSV files of one device (each with an optional JSON sidecar); several
        files are fitted jointly and validated leave-one-file-out.
    variant : str, optional
        ``rack_pinion``, ``mmr``, ``ball_screw_mmr`` or ``viscous``; overrides
        the sidecar.
    out : str, optional
        Folder for ``report.json``, ``report.html`` (+ PNG plots) and
        ``<variant>.ssv``; nothing is written when ``None``.
    penalty : float, optional
        Materiality floor per added parameter of the score [-] (default 0.02).
    progress : callable, optional
        ``progress(stage, done, total)`` at each stage (``"baseline"``,
        ``"ranking <effect>"`` once per candidate, ``"extending"``,
        ``"calibrating with the core"``, ``"writing"``) with the count of
        candidates ranked and their number; for a status line.
    warn : callable, optional
        ``warn(message)`` with each plausibility warning of the data as soon as it
        is loaded (``Report.warnings`` has them too), before the long stages.
    **overrides : dict
        Known parameters (``R_external`` [ohm], ``R_internal`` [ohm], ``k_e``,
        ...) and ``smoothing_window`` [s]; they override the sidecars.

    Returns
    -------
    Report
        ``report.to_dict()`` is the content of ``report.json``;
        ``report.verdict`` the top-ranked effect (``"none"`` when none pays).

    Raises
    ------
    DataError
        For unusable data (naming file, row and column) or a missing variant.
    """
    if variant is not None:
        overrides["variant"] = variant
    records = load(paths, **overrides)
    if warn is not None:
        for rec in records:
            for w in rec.warnings:
                warn(w)
    meta = dict(records[0].meta)
    variant = meta.get("variant")
    if variant is None:
        raise DataError("no variant: give --variant or 'variant' in the JSON sidecar "
                        f"of {records[0].name}")
    from shockfmu.physics.registry import parameters as _fmu_parameters

    _fmu_parameters(variant, _cal.known(variant, meta))  # known constants the FMU accepts
    check_signs(variant, meta, records)
    ctx = Context(records, meta)
    total = len(APPLICABLE[variant])

    def stage(name, done=0):
        if progress is not None:
            progress(name, done, total)

    stage("baseline")
    base_eval = _evaluate(baseline_model(variant, ctx), records)
    ctx.base = dict(base_eval.fit.parameters)
    ctx.base.update(base_eval.theta)
    ranked = rank(records, variant, ctx, base_eval, penalty=penalty,
                  progress=lambda effect, done: stage(f"ranking {effect}", done))
    stage("extending", total)
    effects, ext_eval = extend(records, variant, ctx, base_eval, ranked, penalty=penalty)
    # the screening parameters reported are those of the training fits (the calibrated
    # model, refined with the core, is what the report and the .ssv give)
    base_full = base_eval.fit
    if effects:
        ext_full = ext_eval.fit
    else:
        ext_full = base_full
        ext_eval = base_eval
    stage("calibrating with the core", total)
    calib = calibrate_core(variant, records, meta, base_eval, ext_eval, effects,
                           PENALTY if penalty is None else penalty)
    if calib["rejected"]:
        effects = []
        ext_full, ext_eval = base_full, base_eval
    rep = Report(variant=variant, records=records, ctx=ctx, base_eval=base_eval,
                 base_full=base_full, ranked=ranked, effects=effects, ext_eval=ext_eval,
                 ext_full=ext_full, calib=calib)
    if out is not None:
        stage("writing", total)
        rep.write(out)
    return rep


#: a force whose work over the record's whole cycles is below minus this fraction of the
#: power that flows through the absorber (``int F v dt / int |F v| dt``) has the wrong sign
REVERSED_POWER = 0.1
#: a voltage whose correlation with the shipped FMU's voltage for the same motion is below
#: minus this has the wrong polarity
REVERSED_VOLTAGE = 0.5


def check_signs(variant, meta, records):
    """Refuse a force or a voltage whose sign is the opposite of the format's.

    An absorber takes power in: over whole cycles ``int F v dt`` is what it
    dissipates and harvests, positive whatever its model, so a force whose work is
    negative there (below :data:`REVERSED_POWER` of ``int |F v| dt``) is measured
    with the opposite sign. A voltage's sign is the generator's wiring: one whose
    correlation with the shipped FMU's voltage for the same motion is below minus
    :data:`REVERSED_VOLTAGE` has the opposite polarity (a rectifier's is one-signed,
    a rack-pinion's follows the velocity). Fitted as they are, either leaves every
    model at an NRMSE of 1 or more, and the report would say that nothing pays.

    Parameters
    ----------
    variant : str
        Variant name.
    meta : dict
        Known constants (sidecar and options).
    records : list of Record
        The data.

    Raises
    ------
    DataError
        Naming the file and the column, with the measure and what to do.
    """
    problems = []
    pred = None
    for k, rec in enumerate(records):
        if rec.force is not None:
            cs = rec.cycle_starts
            i0, i1 = (int(cs[0]), int(cs[-1])) if len(cs) >= 2 else (0, len(rec.t) - 1)
            p = (rec.force * rec.v)[i0:i1 + 1]
            pm, dt = 0.5 * (p[1:] + p[:-1]), np.diff(rec.t[i0:i1 + 1])
            work, flow = float(np.sum(pm * dt)), float(np.sum(np.abs(pm) * dt))
            if flow > 0.0 and work < -REVERSED_POWER * flow:
                problems.append(
                    f"{rec.name}: column 'force': the absorber gives out {-work:.4g} J over "
                    f"the record's whole cycles ({-work / flow:.0%} of the power that flows "
                    "through it), but an absorber takes power in: the force has the opposite "
                    "sign of the format's (the force the rig applies, positive in the "
                    "direction of 'displacement', so that force x velocity is power into the "
                    "absorber); negate the column")
        if rec.voltage is not None:
            if pred is None:
                p, i = _cal.default_fmu(variant, meta, records)
                pred = [run(variant, p, i, r)["V"] for r in records]
            vp = pred[k]
            norm = math.sqrt(float(np.dot(rec.voltage, rec.voltage)) * float(np.dot(vp, vp)))
            corr = float(np.dot(rec.voltage, vp)) / norm if norm > 0.0 else 0.0
            if corr < -REVERSED_VOLTAGE:
                problems.append(
                    f"{rec.name}: column 'voltage': correlation {corr:.2f} with the voltage "
                    f"the shipped {variant} FMU gives for this motion: the generator's "
                    "polarity is the opposite of the FMU's V_gen (the voltage across the "
                    "load); negate the column")
    if problems:
        raise DataError("\n".join(problems))


#: a calibrated baseline within this factor of the noise floor leaves nothing to explain
AT_FLOOR = 1.2


def calibrate_core(variant, records, meta, base_eval, ext_eval, effects, penalty=PENALTY):
    """The baseline and the extended model as FMU parameter sets, refined with the core.

    Parameters
    ----------
    variant : str
        Variant name.
    records : list of Record
        The data.
    meta : dict
        Known constants (sidecar and options).
    base_eval, ext_eval : Evaluation
        Screening evaluations of the baseline and of the extended model.
    effects : sequence of str
        Effects of the extended model.
    penalty : float
        Materiality floor per refined parameter [-].

    Returns
    -------
    dict
        ``noise`` (:func:`~shockfmu.identify.noise.floors`), ``default``,
        ``baseline`` and ``extended``, each with ``params``, ``inputs``,
        ``preds`` (per record) and held-out ``metrics``; ``masks`` (training);
        ``rejected``: the screening's effects when they do not pay in the FMU's
        core (``extended`` is then the baseline).

    Notes
    -----
    The effects the screening found must pay again with the core: the held-out
    combined NRMSE (force and voltage) must fall by more than ``penalty`` per
    refined parameter, ``ln(e_base / e_ext) > k penalty``, and the baseline must
    not be at the noise floor already (within ``AT_FLOOR`` of the combined
    floor), else none is kept.
    """
    masks = train_masks(records)
    held = [~m for m in masks]
    nz = floors(records)
    weights = {}
    for ch, key, sig in (("F", "force_std", "force"), ("V", "voltage_std", "voltage")):
        ys = [getattr(r, sig) for r in records]
        if any(y is None for y in ys):
            continue
        rms = float(np.sqrt(np.mean(np.concatenate(ys) ** 2))) or 1.0
        # the noise floor, but never below 0.3 % of RMS (a channel this clean would
        # otherwise outweigh the other by its sensor alone)
        weights[ch] = max(nz[key] or 0.0, 3e-3 * rms)
    out = {"noise": nz, "masks": masks}
    p, i = _cal.default_fmu(variant, meta, records)
    preds = [run(variant, p, i, r) for r in records]
    all_ = [np.ones(len(r), bool) for r in records]
    out["default"] = {"params": p, "inputs": i, "preds": preds,
                      "metrics": _cal.metrics(records, preds, all_)}
    for key, ev, eff in (("baseline", base_eval, ()), ("extended", ext_eval, tuple(effects))):
        if key == "extended" and not eff:
            out[key] = out["baseline"]
            continue
        p, i = ev.fit.fmu()
        if "h_max" in p:  # the screening's coarse substep back to the FMU's own
            p["h_max"] = _cal.default_fmu(variant, meta, records)[0]["h_max"]
        p, i = _cal.refine(variant, eff, p, i, records, masks, weights)
        preds = [run(variant, p, i, r) for r in records]
        out[key] = {"params": p, "inputs": i, "preds": preds,
                    "metrics": _cal.metrics(records, preds, held)}
    out["rejected"] = []
    if effects:
        b = combined(out["baseline"]["metrics"])
        e = combined(out["extended"]["metrics"])
        k = (len(_cal.refined_names(variant, tuple(effects), p, i, records))
             - len(_cal.refined_names(variant, (), p, i, records)))
        floor = combined({"force_nrmse": nz["force_nrmse_floor"] if "F" in weights else None,
                          "voltage_nrmse": nz["voltage_nrmse_floor"] if "V" in weights
                          else None})
        at_floor = b <= AT_FLOOR * floor  # nothing left for an effect to explain
        if at_floor or not (b > 0 and e > 0 and math.log(b / e) > max(k, 1) * penalty):
            out["rejected"] = list(effects)
            out["extended"] = out["baseline"]
    return out
