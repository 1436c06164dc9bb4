"""Fitting: separable least squares, held-out splits, scores.

For a :class:`~shockfmu.identify.models.Model` the linear coefficients are
solved by (bounded) least squares for every trial of the nonlinear
parameters, which are searched one at a time on a grid, refined by bounded
Brent minimisation, then polished by coordinate sweeps (variable
projection). Force and voltage have separate coefficients; the loss is the
sum of their squared NRMSEs on the training samples.

Held-out data
-------------
One file: the later third of its motion cycles is held out (cut at a cycle
start). Several files: leave-one-file-out, the held-out error pooled over
the folds. ``NRMSE = RMS(error) / RMS(signal)`` on the held-out samples.

Score of an extension (an information-criterion-like penalty)::

    score = ln(NRMSE_base / NRMSE_ext) - k * (penalty + ln(n) / (2 n))

with ``k`` added parameters and ``n`` held-out samples: the BIC term for
white residuals plus a materiality floor (``penalty``, default 0.02, i.e.
every added parameter must buy 2 % of held-out NRMSE), since residuals of
real data are correlated and the BIC term alone rewards tiny changes.
"""

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import lsq_linear, minimize, minimize_scalar
from scipy.signal import lfilter, lfilter_zi

from shockfmu.identify.models import Model

CHANNELS = ("F", "V")
PENALTY = 0.02
#: the nonlinear search uses at most this many training samples per record
#: (a prefix of the training part; the final coefficients use all of it)
SEARCH_SAMPLES = 2500
#: the simplex search of several parameters starts again from its best point, with half
#: the steps, up to this many times while it ends on its evaluation budget having gained
#: at least ``RESTART_GAIN`` of the loss. Stopped on its budget in a narrow valley, where
#: it stopped depended on the last bit of every loss: the README's backlash fit ended at
#: training loss 4.6e-3 with one CPU's vector maths and 2.5e-3 with another's; the
#: valley's floor, which both now reach, is at 2.05e-3 (``test_identify_search.py``)
RESTARTS = 4
RESTART_GAIN = 1e-3


def measured(rec, ch):
    """Measured force or voltage of a record.

    Parameters
    ----------
    rec : Record
        The data.
    ch : str
        ``"F"`` or ``"V"``.

    Returns
    -------
    ndarray or None
        Force [N] or voltage [V], ``None`` when not measured.
    """
    return rec.force if ch == "F" else rec.voltage


def train_masks(records, held_out=None):
    """Training masks per record.

    Parameters
    ----------
    records : list of Record
        The data.
    held_out : int, optional
        ``None``: the later cycles of every record are held out; else the
        index of a record held out entirely.

    Returns
    -------
    list of ndarray of bool
        ``True`` for training samples [-].
    """
    masks = []
    for i, r in enumerate(records):
        if held_out is not None:
            masks.append(np.full(len(r), i != held_out))
            continue
        cs = r.cycle_starts
        k = min(max(1, int(math.floor(2.0 * r.n_cycles / 3.0))), r.n_cycles - 1)
        masks.append(r.t < r.t[cs[k]])
    return masks


#: samples at the start of a record left out of every fit and error: the core starts at
#: rest, so its first step takes the whole jump to the measured velocity (an impulse
#: ``m v_1`` over one step)
SETTLE = 2


def settled(rec):
    """Mask of the samples after the core's first step from rest (see ``SETTLE``).

    Parameters
    ----------
    rec : Record
        The data.

    Returns
    -------
    ndarray of bool
        ``False`` for the first ``SETTLE`` samples [-].
    """
    m = np.ones(len(rec), bool)
    m[:SETTLE] = False
    return m


def trained_length(mask, n):
    """How many of a record's first ``n`` samples a fit runs: up to its last training sample.

    The cores are causal (a sample's output depends on the samples up to it
    only), so the samples after the last training sample change no row of a
    fit: they need not be run.

    Parameters
    ----------
    mask : ndarray of bool
        Training samples of the record [-].
    n : int
        Samples that would be run otherwise [-].

    Returns
    -------
    int
        ``n``, or fewer when the training samples end earlier [-] (``n`` when
        there is none among the first ``n``).

    Examples
    --------
    >>> trained_length(np.array([False, True, True, False, False]), 5)
    3
    """
    idx = np.flatnonzero(mask[:n])
    return int(idx[-1]) + 1 if len(idx) else n


def lowpass(t, u, tau, h=None):
    """First-order low pass ``1 / (tau s + 1)`` of the columns of ``u`` (search smoothing).

    A signal filter (bilinear transform at the median sample step, started in
    steady state), not a model of the absorber: it only smooths the search loss.

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    u : ndarray
        Signal, samples along axis 0 (1-D or 2-D) [any unit].
    tau : float
        Time constant [s].
    h : float, optional
        Sample step [s] of the filter (default the median step of ``t``; given
        when ``u`` is the start of a longer signal, so that the filter is the
        longer signal's and its output the start of the longer one's).

    Returns
    -------
    ndarray
        The filtered signal, same shape and unit as ``u`` [any unit].
    """
    u = np.asarray(u, float)
    if h is None:
        h = float(np.median(np.diff(t)))
    k = 2.0 * tau / h
    b = np.array([1.0, 1.0]) / (1.0 + k)
    a = np.array([1.0, (1.0 - k) / (1.0 + k)])
    zi = lfilter_zi(b, a)
    zi = zi[:, None] * u[0][None, ...] if u.ndim == 2 else zi * u[0]
    y, _ = lfilter(b, a, u, axis=0, zi=zi)
    return y


@dataclass
class Solution:
    """Result of one separable solve."""

    loss: float
    beta: dict
    pred: dict = field(default_factory=dict)  # channel -> list of arrays per record


def _lstsq(X, y, lo, hi):
    s = np.sqrt(np.mean(X ** 2, axis=0))
    s[s == 0] = 1.0
    Xs = X / s
    b, *_ = np.linalg.lstsq(Xs, y, rcond=None)
    b = b / s
    if np.any(b < lo - 1e-12) or np.any(b > hi + 1e-12):
        res = lsq_linear(Xs, y, bounds=(lo * s, hi * s), method="bvls")
        b = res.x / s
    return b


def solve(model, records, th, masks, predict=False, limit=None, smooth=None):
    """Linear coefficients for fixed nonlinear ``th`` and the training loss.

    Parameters
    ----------
    model : Model
        The model.
    records : list of Record
        The data.
    th : dict
        Nonlinear parameters.
    masks : list of ndarray of bool
        Training samples per record [-].
    predict : bool
        Also return predictions on every sample.
    limit : int or None
        Use only the first ``limit`` samples of each record (search speed-up).
    smooth : float or None
        Time constant [s] of a first-order low pass applied to the measured
        signals and to every regressor (the same linear problem, seen
        through a filter): it turns the needle-like loss of impact timing
        into a smooth one for the search.

    Returns
    -------
    Solution
        Training loss (sum of the channels' squared NRMSE), coefficients and,
        with ``predict``, predictions.
    """
    if not predict:
        # a record without a training sample (the held-out file of a fold) adds no row
        # to the least squares: its core runs are left out
        keep = [i for i, m in enumerate(masks) if m.any()]
        if 0 < len(keep) < len(masks):
            records = [records[i] for i in keep]
            masks = [masks[i] for i in keep]
    ns = [len(r) if limit is None else min(len(r), limit) for r in records]
    # the low pass runs at the sample step of the samples searched (see ``limit``)
    steps = [float(np.median(np.diff(r.t[:n]))) for r, n in zip(records, ns)] if smooth else None
    if not predict:  # the same solve, bit for bit, for less core time
        ns = [trained_length(m, n) for n, m in zip(ns, masks)]
    recs = [_prefix(r, n) for r, n in zip(records, ns)]
    masks = [m[:n] & settled(r) for r, m, n in zip(recs, masks, ns)]
    cols = [model.columns(r, th) for r in recs]
    beta = {}
    loss = 0.0
    pred = {}
    for ch in CHANNELS:
        ys = [measured(r, ch) for r in recs]
        if ys[0] is None or not cols[0][ch]:
            continue
        names = [c.name for c in cols[0][ch]]
        lo = np.array([c.lo for c in cols[0][ch]])
        hi = np.array([c.hi for c in cols[0][ch]])
        mats = [np.column_stack([c.values for c in cc[ch]]) for cc in cols]
        if smooth:
            mats = [lowpass(r.t, M, smooth, h) for r, M, h in zip(recs, mats, steps)]
            ys = [lowpass(r.t, yy, smooth, h) for r, yy, h in zip(recs, ys, steps)]
        X = np.vstack([M[m] for M, m in zip(mats, masks)])
        y = np.concatenate([yy[m] for yy, m in zip(ys, masks)])
        b = _lstsq(X, y, lo, hi)
        e = X @ b - y
        loss += float(e @ e) / max(float(y @ y), 1e-300)
        beta.update(dict(zip([f"{n}" for n in names], b.tolist())))
        if predict:
            pred[ch] = [M @ b for M in mats]
    return Solution(loss, beta, pred)


def _prefix(r, n):
    """The first ``n`` samples of a record, the same object for the same record and ``n``
    (so that the core runs of :mod:`~shockfmu.identify.models` are cached per trial)."""
    from dataclasses import replace

    if len(r) <= n:
        return r
    hit = _PREFIXES.get((id(r), n))
    if hit is not None and hit[0] is r:
        return hit[1]
    sl = slice(0, n)
    out = replace(r, t=r.t[sl], x=r.x[sl], xs=r.xs[sl], v=r.v[sl], a=r.a[sl],
                  force=None if r.force is None else r.force[sl],
                  voltage=None if r.voltage is None else r.voltage[sl],
                  current=None if r.current is None else r.current[sl])
    if len(_PREFIXES) > 64:
        _PREFIXES.clear()
    _PREFIXES[(id(r), n)] = (r, out)
    return out


_PREFIXES = {}


@dataclass
class Fit:
    """A fitted model: nonlinear ``theta``, linear ``beta``, physical parameters."""

    model: Model
    theta: dict
    beta: dict
    loss: float

    @property
    def parameters(self):
        """Named parameters (:meth:`~shockfmu.identify.models.Model.physical`)."""
        return self.model.physical(self.theta, self.beta)

    def fmu(self):
        """FMU parameters and inputs of the fit (:meth:`~shockfmu.identify.models.Model.fmu`).

        Returns
        -------
        params, inputs : dict
            The complete FMU parameter set and the input start values.
        """
        return self.model.fmu(self.theta, self.beta)

    def predict(self, records):
        """Predicted force and voltage of every record.

        Parameters
        ----------
        records : list of Record
            The data.

        Returns
        -------
        dict
            ``{"F": [ndarray, ...], "V": [...]}`` per record [N], [V].
        """
        return solve_fixed(self.model, records, self.theta, self.beta)


def solve_fixed(model, records, th, beta):
    """Predictions of a model with all parameters fixed.

    Parameters
    ----------
    model : Model
        The model.
    records : list of Record
        The data.
    th : dict
        Nonlinear parameters.
    beta : dict
        Linear coefficients.

    Returns
    -------
    dict
        Channel (``"F"``, ``"V"``) to a list of predictions [N], [V] per record.
    """
    cols = [model.columns(r, th) for r in records]
    out = {}
    for ch in CHANNELS:
        if not cols[0][ch] or measured(records[0], ch) is None:
            continue
        b = np.array([beta[c.name] for c in cols[0][ch]])
        out[ch] = [np.column_stack([c.values for c in cc[ch]]) @ b for cc in cols]
    return out


def _to_u(p, x):
    return math.log(x) if p.log else x


def _from_u(p, u):
    return math.exp(u) if p.log else u


def fit(model, records, masks, warm=None, n_grid=9, fixed=(), reference=None, gate=0.995):
    """Fit ``model`` on the training samples.

    Parameters
    ----------
    model : Model
        The model.
    records : list of Record
        The data.
    masks : list of ndarray of bool
        Training samples [-].
    warm : dict or None
        Nonlinear values known from earlier fits; those are only refined
        locally (a factor 3 either way), the others are searched over
        their whole range.
    n_grid : int
        Grid points of the first search of each new parameter (6 per axis
        for two parameters searched jointly, 4 for three).
    fixed : collection of str
        Nonlinear parameters held at their ``warm`` value (not searched).
    reference : (Model, dict) or None
        A model the extension is compared with (the baseline): when the
        coarse search cannot bring the training loss below ``gate`` times
        that model's, the fit stops there instead of polishing a useless effect.
    gate : float
        Training-loss ratio to the reference the coarse search must reach [-]
        (0.995: a 0.5 % gain).

    Returns
    -------
    Fit

    Notes
    -----
    Search: grid, then bounded Brent refinement, per parameter (or per
    joint group), then (several parameters) a bounded Nelder-Mead simplex,
    started again while it runs out of evaluations and still gains
    (``RESTARTS``), then up to two coordinate sweeps with halving brackets.
    With :meth:`Model.search_smoothing` the search runs on the low-passed
    loss and a last sweep polishes on the raw loss.
    """
    all_specs = model.params()
    warm = warm or {}
    th = {p.name: float(np.clip(warm.get(p.name, p.init), p.lo, p.hi)) for p in all_specs}
    specs = [p for p in all_specs if not (p.name in fixed and p.name in warm)]
    limit = SEARCH_SAMPLES
    cache = {}
    state = {"smooth": model.search_smoothing()}

    def loss(th_):
        key = (state["smooth"],) + tuple(round(th_[p.name], 12) for p in all_specs)
        if key not in cache:
            cache[key] = solve(model, records, th_, masks, limit=limit,
                               smooth=state["smooth"]).loss
        return cache[key]

    def refine(p, lo_u, hi_u):
        if hi_u <= lo_u:
            return

        def f(u):
            t2 = dict(th)
            t2[p.name] = _from_u(p, u)
            return loss(t2)
        res = minimize_scalar(f, bounds=(lo_u, hi_u), method="bounded",
                              options={"xatol": 5e-3 * max(abs(hi_u - lo_u), 1e-12),
                                       "maxiter": 25})
        t2 = dict(th)
        t2[p.name] = _from_u(p, float(res.x))
        if loss(t2) <= loss(th):
            th[p.name] = t2[p.name]

    def axis(p, n):
        return (np.linspace(math.log(p.lo), math.log(p.hi), n) if p.log
                else np.linspace(p.lo, p.hi, n))

    def grid(ps):
        axes = [axis(p, n_grid if len(ps) == 1 else (6 if len(ps) == 2 else 4)) for p in ps]
        best = (loss(th), None)
        for combo in itertools.product(*axes):
            t2 = dict(th)
            for p, u in zip(ps, combo):
                t2[p.name] = _from_u(p, u)
            val = loss(t2)
            if val < best[0]:
                best = (val, combo)
        if best[1] is not None:
            for p, u in zip(ps, best[1]):
                th[p.name] = _from_u(p, u)
        for p, ax in zip(ps, axes):
            u = _to_u(p, th[p.name])
            st = ax[1] - ax[0]
            refine(p, max(u - st, ax[0]), min(u + st, ax[-1]))
            steps[p.name] = st

    steps = {}
    done = set()
    for p in specs:
        if p.name in done:
            continue
        if p.name in warm:
            u = _to_u(p, th[p.name])
            w = math.log(3.0) if p.log else 0.2 * (p.hi - p.lo)
            refine(p, max(u - w, _to_u(p, p.lo)), min(u + w, _to_u(p, p.hi)))
            steps[p.name] = w / 2
            done.add(p.name)
            continue
        group = [q for q in specs if p.group is not None and q.group == p.group
                 and q.name not in warm] or [p]
        grid(group)
        done.update(q.name for q in group)

    def simplex(maxfev):
        """Bounded Nelder-Mead over all searched parameters (correlated valleys)."""
        u0 = np.array([_to_u(p, th[p.name]) for p in specs])
        bounds = [(_to_u(p, p.lo), _to_u(p, p.hi)) for p in specs]
        sim = [u0]
        for j, p in enumerate(specs):
            u = u0.copy()
            st = steps[p.name]
            u[j] = u[j] + st if u[j] + st <= bounds[j][1] else u[j] - st
            sim.append(u)

        def f(u):
            t2 = dict(th)
            for p, uj in zip(specs, u):
                t2[p.name] = _from_u(p, float(np.clip(uj, *bounds[specs.index(p)])))
            return loss(t2)
        res = minimize(f, u0, method="Nelder-Mead", bounds=bounds,
                       options={"initial_simplex": np.array(sim), "maxfev": maxfev,
                                "xatol": 1e-3, "fatol": 1e-9})
        if res.fun < loss(th):
            for p, uj in zip(specs, res.x):
                th[p.name] = _from_u(p, float(uj))
        return res.success

    def hopeless():
        if reference is None or not specs:
            return False
        rm, rth = reference
        ref = solve(rm, records, rth, masks, limit=limit, smooth=state["smooth"]).loss
        return loss(th) > gate * ref

    def sweep(shrink=0.5):
        for p in specs:
            u = _to_u(p, th[p.name])
            w = steps[p.name]
            refine(p, max(u - w, _to_u(p, p.lo)), min(u + w, _to_u(p, p.hi)))
            steps[p.name] = w * shrink

    if hopeless():
        sol = solve(model, records, th, masks)
        return Fit(model, dict(th), sol.beta, sol.loss)
    if len(specs) > 1:
        maxfev = 60 if any(p.group for p in specs) else 20 * len(specs)
        for _restart in range(1 + RESTARTS):
            before = loss(th)
            if simplex(maxfev) or before - loss(th) < RESTART_GAIN * before:
                break
            for p in specs:  # not converged and still gaining: again, from here, closer
                steps[p.name] *= 0.5
        for _sweep in range(2):
            before = loss(th)
            sweep()
            if before - loss(th) < 1e-6 * max(before, 1e-12):
                break
    if state["smooth"] is not None and specs and not fixed:
        state["smooth"] = None
        for p in specs:
            steps[p.name] = min(steps[p.name], math.log(1.15) if p.log
                                else 0.02 * (p.hi - p.lo))
        sweep()
    sol = solve(model, records, th, masks)
    return Fit(model, dict(th), sol.beta, sol.loss)


def nrmse(records, pred, masks_eval, ch):
    """Pooled NRMSE of channel ``ch`` over the evaluated samples.

    Parameters
    ----------
    records : list of Record
        The data.
    pred : dict
        Channel to predictions per record.
    masks_eval : list of ndarray of bool
        Samples evaluated per record [-] (the first ``SETTLE`` are left out).
    ch : str
        ``"F"`` or ``"V"``.

    Returns
    -------
    float or None
        ``RMS(error) / RMS(signal)`` [-], ``None`` without the channel.
    """
    if ch not in pred:
        return None
    num = 0.0
    den = 0.0
    for r, p, m in zip(records, pred[ch], masks_eval):
        y = measured(r, ch)
        m = m & settled(r)
        e = p[m] - y[m]
        num += float(e @ e)
        den += float(y[m] @ y[m])
    return math.sqrt(num / den) if den > 0 else None


def combined(metrics):
    """One number from force and voltage NRMSEs: RMS over the present channels.

    Parameters
    ----------
    metrics : dict
        ``{"force_nrmse", "voltage_nrmse"}`` (``None`` for an absent channel).

    Returns
    -------
    float
        Combined NRMSE [-] (NaN without any channel).
    """
    vals = [v for v in metrics.values() if v is not None]
    return math.sqrt(sum(v * v for v in vals) / len(vals)) if vals else float("nan")


@dataclass
class Evaluation:
    """Held-out evaluation of a model structure."""

    fit: Fit  # fit on the (first fold's) training data
    metrics: dict  # {"force_nrmse": x, "voltage_nrmse": y}
    pred: dict  # held-out predictions per channel per record (for plots)
    n_held: int
    theta: dict


def evaluate(model, records, warm=None, fixed=(), reference=None, gate=0.995):
    """Fit on training data and measure NRMSE on held-out data.

    One record: later cycles held out. Several: leave one file out, pooled.

    Parameters
    ----------
    model : Model
        The model.
    records : list of Record
        The data.
    warm : dict, optional
        Nonlinear values known from earlier fits (see :func:`fit`).
    fixed : collection of str
        Nonlinear parameters held at their ``warm`` value.
    reference : (Model, dict), optional
        The model an extension is compared with (see :func:`fit`).
    gate : float
        Its training-loss gate [-] (see :func:`fit`).

    Returns
    -------
    Evaluation
        The fit, held-out metrics and predictions.
    """
    if len(records) == 1:
        masks = train_masks(records)
        f = fit(model, records, masks, warm, fixed=fixed, reference=reference, gate=gate)
        pred = f.predict(records)
        held = [~m for m in masks]
        n_held = int(sum(h.sum() for h in held))
    else:
        pred = {}
        f = None
        thetas = []
        for i in range(len(records)):
            masks = train_masks(records, held_out=i)
            fi = fit(model, records, masks, warm, fixed=fixed, reference=reference,
                     gate=gate)
            thetas.append(fi.theta)
            pi = fi.predict([records[i]])
            for ch, arr in pi.items():
                pred.setdefault(ch, [None] * len(records))[i] = arr[0]
            if f is None:
                f = fi
        held = [np.ones(len(r), bool) for r in records]
        n_held = int(sum(len(r) for r in records))
    metrics = {"force_nrmse": nrmse(records, pred, held, "F"),
               "voltage_nrmse": nrmse(records, pred, held, "V")}
    return Evaluation(f, metrics, pred, n_held, dict(f.theta))


def score(base_metrics, ext_metrics, k, n, penalty=PENALTY):
    """Penalised log improvement of the held-out NRMSE (see module notes).

    Parameters
    ----------
    base_metrics, ext_metrics : dict
        Held-out metrics of the baseline and the extension.
    k : int
        Added parameters.
    n : int
        Held-out samples.
    penalty : float
        Materiality floor per added parameter [-].

    Returns
    -------
    float
        The score [-]; ``-inf`` when a metric is missing or zero.
    """
    r0 = combined(base_metrics)
    r1 = combined(ext_metrics)
    if not (r0 > 0 and r1 > 0):
        return -math.inf
    return math.log(r0 / r1) - k * (penalty + math.log(n) / (2.0 * n))


def model_param_count(model):
    """Number of fitted parameters: linear coefficients (force and voltage)
    plus nonlinear parameters.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    int
        The count.
    """
    from shockfmu.identify.data import Record

    # the columns are structural, so a tiny synthetic record is enough to count them
    n = 64
    t = np.linspace(0.0, 1.0, n)
    x = 1e-3 * np.sin(2 * np.pi * 2 * t)
    v = np.gradient(x, t)
    a = np.gradient(v, t)
    r = Record("count", t, x, x, v, a, force=np.zeros(n), voltage=np.zeros(n))
    specs = model.params()
    cols = model.columns(r, {p.name: p.init for p in specs})
    return len(specs) + len(cols["F"]) + len(cols["V"])
