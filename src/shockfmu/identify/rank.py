"""Rank candidate effects against a baseline and build the extended model.

Every applicable effect of the vocabulary is fitted as *baseline + effect*
on the training data and scored on held-out data
(:func:`shockfmu.identify.fit.score`). ``none`` is the candidate with score
0: effects ranked below it do not pay for their parameters. The extended
model adds the paying effects one at a time, best first, each refitted
together with those already in, while the next one still pays.

Evidence says where the baseline residual concentrates (reversals, high
speed, rebound or jounce) and how much of it the effect removes there.
"""

import math
from dataclasses import dataclass

import numpy as np

from shockfmu.identify.fit import PENALTY, combined, evaluate, measured, model_param_count, score
from shockfmu.identify.models import APPLICABLE, EXCLUSIVE, Model

#: at most this many effects in the extended model
MAX_EFFECTS = 4
#: regions of the motion used for evidence (fractions of the 99.5th
#: percentile of |v|)
REVERSAL = 0.15
HIGH_SPEED = 0.6


@dataclass
class Candidate:
    """One scored effect."""

    effect: str
    score: float
    evidence: str
    parameters: dict
    metrics: dict
    evaluation: object = None
    k: int = 0


def regions(records, v_max):
    """Boolean masks (concatenated over records) of the evidence regions.

    Parameters
    ----------
    records : list of Record
        The data.
    v_max : float
        Speed scale [m/s] (99.5th percentile of ``|v|``).

    Returns
    -------
    dict
        Region name to a mask [-] over the concatenated samples.
    """
    v = np.concatenate([r.v for r in records])
    av = np.abs(v)
    return {
        "at reversals": av < REVERSAL * v_max,
        "at high speed": av > HIGH_SPEED * v_max,
        "in rebound": v > 0,
        "in jounce": v < 0,
    }


def residuals(records, pred, ch):
    """Concatenated residual ``predicted - measured`` of channel ``ch``.

    Parameters
    ----------
    records : list of Record
        The data.
    pred : dict
        Channel to predictions per record.
    ch : str
        ``"F"`` or ``"V"``.

    Returns
    -------
    ndarray
        Residual [N] or [V].
    """
    return np.concatenate([p - measured(r, ch) for r, p in zip(records, pred[ch])])


def concentration(records, pred, ctx):
    """Where the residual of a prediction concentrates, per channel.

    Parameters
    ----------
    records : list of Record
        The data.
    pred : dict
        Channel to predictions per record.
    ctx : Context
        Scales of the data.

    Returns
    -------
    dict
        ``{channel: {region: {"energy_share", "sample_share", "factor",
        "rms"}, "correlation": {...}}}``
    """
    out = {}
    reg = regions(records, ctx.v_max)
    x = np.concatenate([r.xs for r in records])
    v = np.concatenate([r.v for r in records])
    a = np.concatenate([r.a for r in records])
    for ch in pred:
        e = residuals(records, pred, ch)
        tot = float(e @ e) or 1e-300
        d = {}
        for name, m in reg.items():
            es = float(e[m] @ e[m]) / tot
            ss = float(m.mean())
            d[name] = {"energy_share": es, "sample_share": ss,
                       "factor": es / ss if ss > 0 else 0.0,
                       "rms": float(np.sqrt(np.mean(e[m] ** 2))) if m.any() else 0.0}
        corr = {}
        for nm, s in (("displacement", x - x.mean()), ("velocity", v),
                      ("acceleration", a), ("direction", np.sign(v))):
            sd = float(np.std(s) * np.std(e))
            corr[nm] = float(np.mean((s - s.mean()) * (e - e.mean())) / sd) if sd > 0 else 0.0
        d["correlation"] = corr
        out[ch] = d
    return out


def describe_concentration(conc, ch="F"):
    """One sentence on where a residual concentrates.

    Parameters
    ----------
    conc : dict
        :func:`concentration` of a prediction.
    ch : str
        Channel to describe (``"F"``, else the first present).

    Returns
    -------
    str
        The sentence.
    """
    if ch not in conc:
        ch = next(iter(conc))
    d = conc[ch]
    label = "force" if ch == "F" else "voltage"
    parts = []
    rv = d["at reversals"]
    hs = d["at high speed"]
    if rv["factor"] >= hs["factor"]:
        parts.append(f"{100 * rv['energy_share']:.0f} % of the {label} residual energy lies "
                     f"at reversals ({100 * rv['sample_share']:.0f} % of samples)")
    else:
        parts.append(f"{100 * hs['energy_share']:.0f} % of the {label} residual energy lies "
                     f"at high speed ({100 * hs['sample_share']:.0f} % of samples)")
    rb, jc = d["in rebound"]["rms"], d["in jounce"]["rms"]
    if rb > 0 and jc > 0:
        parts.append(f"rebound/jounce residual RMS ratio {rb / jc:.2f}")
    c = d["correlation"]
    best = max(c, key=lambda k: abs(c[k]))
    if abs(c[best]) >= 0.3:
        parts.append(f"residual correlates with {best} (r = {c[best]:+.2f})")
    return "; ".join(parts)


def removal(records, pred0, pred1, ctx, ch):
    """Fraction of the baseline residual energy an extension removes, per region.

    Parameters
    ----------
    records : list of Record
        The data.
    pred0, pred1 : dict
        Predictions of the baseline and of the extension.
    ctx : Context
        Scales of the data.
    ch : str
        ``"F"`` or ``"V"``.

    Returns
    -------
    dict
        Region name to the removed fraction [-].
    """
    e0 = residuals(records, pred0, ch)
    e1 = residuals(records, pred1, ch)
    out = {}
    for name, m in regions(records, ctx.v_max).items():
        d0 = float(e0[m] @ e0[m])
        out[name] = 1.0 - float(e1[m] @ e1[m]) / d0 if d0 > 0 else 0.0
    return out


def _fmt_metrics(m0, m1):
    parts = []
    for key, label in (("force_nrmse", "force"), ("voltage_nrmse", "voltage")):
        if m0.get(key) is not None and m1.get(key) is not None:
            r = 1.0 - m1[key] / m0[key] if m0[key] > 0 else 0.0
            parts.append(f"held-out {label} NRMSE {m0[key]:.3f} -> {m1[key]:.3f} "
                         f"({-100 * r:+.0f} %)")
    return ", ".join(parts)


def evidence(records, base_eval, ev, ctx, k, base_pred=None):
    """Evidence string of one candidate.

    Parameters
    ----------
    records : list of Record
        The data.
    base_eval, ev : Evaluation
        The baseline's and the candidate's held-out evaluation.
    ctx : Context
        Scales of the data.
    k : int
        Parameters the candidate adds.
    base_pred : dict, optional
        ``base_eval.fit.predict(records)`` when the caller has it already.

    Returns
    -------
    str
        Held-out metrics and where the gain lies.
    """
    p0 = base_eval.fit.predict(records) if base_pred is None else base_pred
    p1 = ev.fit.predict(records)
    ch = "F" if "F" in p0 else "V"
    rem = removal(records, p0, p1, ctx, ch)
    conc = concentration(records, p0, ctx)[ch]
    where = max(("at reversals", "at high speed", "in rebound", "in jounce"),
                key=lambda r: rem[r] * conc[r]["energy_share"])
    s = _fmt_metrics(base_eval.metrics, ev.metrics) + f" with {k:+d} parameter(s); "
    s += (f"removes {100 * rem['at reversals']:.0f} % of the baseline residual at reversals, "
          f"{100 * rem['at high speed']:.0f} % at high speed, "
          f"{100 * rem['in rebound']:.0f} % in rebound, {100 * rem['in jounce']:.0f} % in jounce")
    s += f"; most of its gain is {where}"
    return s


def baseline_model(variant, ctx):
    """The baseline model of a variant.

    Parameters
    ----------
    variant : str
        Variant name.
    ctx : Context
        Scales of the data.

    Returns
    -------
    Model
        The variant's model without effects.
    """
    return Model(variant, (), ctx)


def rank(records, variant, ctx, base_eval, effects=None, penalty=None, progress=None):
    """Score every applicable effect; return candidates ranked best first.

    ``none`` is included with score 0. A candidate whose coarse search has not yet
    bought half the held-out gain the score asks of its ``k`` added parameters
    (a training loss above ``exp(-k penalty)`` times the baseline's: the loss is a
    squared NRMSE) is not polished (:func:`~shockfmu.identify.fit.fit`'s gate; it was
    0.5 % whatever ``k``). Measured: the core runs of the hidden rack-pinion backlash
    (weak) and rectifier clutch-lag (strong) cases fell by 8 and 16 %, with the same
    ranking, top scores and extended model, and the identify tests' time by 11 %
    (hidden-effect tests 665 to 586 s), every one of them passing as before.

    Parameters
    ----------
    records : list of Record
        The data.
    variant : str
        Variant name.
    ctx : Context
        Scales of the data.
    base_eval : Evaluation
        The baseline's held-out evaluation.
    effects : sequence of str, optional
        Effects to score (default every applicable one).
    penalty : float, optional
        Materiality floor per added parameter [-] (default ``PENALTY``).
    progress : callable, optional
        ``progress(effect, done)`` before each candidate is fitted, ``done`` of
        them already scored.

    Returns
    -------
    list of Candidate
        Best first.
    """
    penalty = PENALTY if penalty is None else penalty
    base_model = base_eval.fit.model
    k0 = model_param_count(base_model)
    base_pred = base_eval.fit.predict(records)  # the same for every candidate's evidence
    cands = []
    for eff in effects or APPLICABLE[variant]:
        if progress is not None:
            progress(eff, len(cands))
        model = Model(variant, (eff,), ctx)
        k = model_param_count(model) - k0
        ev = evaluate(model, records, warm=_warm(base_eval.theta, model),
                      reference=(base_model, base_eval.theta),
                      gate=min(0.995, math.exp(-k * penalty)))
        s = score(base_eval.metrics, ev.metrics, k, base_eval.n_held, penalty=penalty)
        if not math.isfinite(s):
            s = -1e9
        cands.append(Candidate(eff, s, evidence(records, base_eval, ev, ctx, k, base_pred),
                               ev.fit.parameters, ev.metrics, ev, k))
    cands.append(Candidate("none", 0.0, "no effect pays for its added parameters "
                           "on held-out data beyond this point", {}, base_eval.metrics,
                           base_eval, 0))
    cands.sort(key=lambda c: -c.score)
    return cands


def _warm(theta, model):
    names = {p.name for p in model.params()}
    return {k: v for k, v in theta.items() if k in names}


def extend(records, variant, ctx, base_eval, ranked, penalty=None):
    """Add effects one at a time, best first, while the next one still pays.

    The first effect is the top-ranked one; after each addition every
    remaining compatible effect is refitted together with those already in
    (an effect can pay only once another is in, e.g. hysteresis behind a
    large force offset). A refit whose coarse search cannot beat the current
    model's training loss by 0.5 % stops there (:func:`~shockfmu.identify.fit.fit`'s
    ``reference``): it cannot pay the score's floor of 2 % per added parameter.

    Parameters
    ----------
    records : list of Record
        The data.
    variant : str
        Variant name.
    ctx : Context
        Scales of the data.
    base_eval : Evaluation
        The baseline's held-out evaluation.
    ranked : list of Candidate
        :func:`rank`'s result.
    penalty : float, optional
        Materiality floor per added parameter [-] (default ``PENALTY``).

    Returns
    -------
    effects : list of str
        The effects added, in order.
    evaluation : Evaluation
        The extended model's held-out evaluation.
    """
    kw = {} if penalty is None else {"penalty": penalty}
    by_name = {c.effect: c for c in ranked if c.effect != "none"}
    chosen = []
    current = base_eval
    warm = dict(base_eval.theta)
    while len(chosen) < MAX_EFFECTS:
        best = None
        for name, c in by_name.items():
            if name in chosen or any(frozenset((name, e)) in EXCLUSIVE for e in chosen):
                continue
            if not chosen:
                if c.score <= 0:
                    continue
                ev = c.evaluation  # already fitted alone
            else:
                # compare candidates with the chosen effects' nonlinear
                # parameters held; the winner is refitted with all free
                model = Model(variant, tuple(chosen) + (name,), ctx)
                w = dict(c.evaluation.theta)
                w.update(warm)
                ev = evaluate(model, records, warm=_warm(w, model), fixed=set(warm),
                              reference=(current.fit.model, current.theta))
            k = model_param_count(ev.fit.model) - model_param_count(current.fit.model)
            s = score(current.metrics, ev.metrics, k, base_eval.n_held, **kw)
            if best is None or s > best[0]:
                best = (s, name, ev)
        if best is None or best[0] <= 0:
            break
        _, name, ev = best
        chosen.append(name)
        if len(chosen) > 1:
            ev2 = evaluate(ev.fit.model, records, warm=ev.theta)
            if combined(ev2.metrics) < combined(ev.metrics):
                ev = ev2
        current = ev
        warm.update(ev.theta)
    return chosen, current
