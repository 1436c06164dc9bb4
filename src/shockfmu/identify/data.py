"""Measured data: CSV + JSON sidecar loading, validation, differentiation.

File format (header row, one sample per row; SI units unless a header gives another):

========================  =====  ==============================================
column                    unit   meaning
========================  =====  ==============================================
``time``                  s      strictly increasing; uneven sampling allowed
``displacement``          m      absorber extension (port ``x``)
``force``                 N      force the rig applies, same sign as ``x``
                                 (``force * velocity`` is power into the absorber)
``voltage``               V      across the external load
``current`` (optional)    A      generator current
``velocity`` (optional)   m/s    when absent it is derived from ``displacement``
========================  =====  ==============================================

A header may give a column in another unit, ``displacement [mm]`` or ``force (kN)``
(the units of :data:`shockfmu.tables.SCALED`), which scales it to SI; names are read in
any case; ``;`` or tab as delimiter (then with a decimal comma), a byte-order mark and
``#`` comment lines are read too (:mod:`shockfmu.tables`).

At least one of ``force`` and ``voltage`` is required. An optional JSON
sidecar with the same stem gives ``variant`` (``rack_pinion``, ``mmr``,
``ball_screw_mmr``, ``viscous``), ``R_external`` and ``R_internal`` [ohm],
``units`` (column: unit, for headers that give none, e.g. ``{"displacement": "mm"}``)
and any known parameter; keyword overrides win over the sidecar.

Differentiator
--------------
Velocity and acceleration are derivatives of a local cubic least-squares fit
of the displacement over a sliding window (Savitzky-Golay; on uneven sampling
the same local fit is done in the actual sample times). The window spans
1/40 of the dominant motion period (at least 7 samples) unless
``smoothing_window`` [s] is given. The fitted value itself is the smoothed
displacement used by the hysteresis state.
"""

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import savgol_filter

from shockfmu.errors import DataError
from shockfmu.tables import factor_to_si, header_name, read_rows, scale_of, to_float, units_of

VARIANTS = ("rack_pinion", "mmr", "ball_screw_mmr", "viscous")
REQUIRED = ("time", "displacement")
SIGNALS = ("force", "voltage")
OPTIONAL = ("current", "velocity")
#: every column read, and its SI unit (a header may give another: :mod:`shockfmu.tables`)
COLUMNS = {"time": "s", "displacement": "m", "force": "N", "voltage": "V", "current": "A",
           "velocity": "m/s"}

#: sidecar keys that are not model parameters
_META_KEYS = {"variant", "description", "source", "sample_rate_hz", "notes", "units"}


@dataclass
class Record:
    """One measured file, ready for fitting (all arrays of equal length).

    Attributes
    ----------
    name : str
        File name (for messages and plots).
    t, x : ndarray
        Time [s] and displacement [m] as measured.
    xs, v, a : ndarray
        Smoothed displacement [m], velocity [m/s], acceleration [m/s^2].
    force, voltage, current : ndarray or None
        Measured signals [N], [V], [A] when present.
    meta : dict
        Sidecar merged with overrides (``variant``, ``R_external``, ...).
    velocity_derived : bool
        ``True`` when the velocity was derived from the displacement.
    n_cycles : int
        Number of full motion cycles found.
    """

    name: str
    t: np.ndarray
    x: np.ndarray
    xs: np.ndarray
    v: np.ndarray
    a: np.ndarray
    force: np.ndarray | None = None
    voltage: np.ndarray | None = None
    current: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    velocity_derived: bool = True
    n_cycles: int = 0
    cycle_starts: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    warnings: list = field(default_factory=list)

    def __len__(self):
        return len(self.t)

    @property
    def uniform(self):
        """``True`` when the sampling interval is constant (to 1e-6 relative)."""
        h = np.diff(self.t)
        return bool(np.all(np.abs(h - h.mean()) <= 1e-6 * h.mean()))


def read_csv(path, units=None):
    """Read a measurement CSV into float columns in SI units, checking every cell.

    The dialects of :mod:`shockfmu.tables` are read: a byte-order mark, ``;`` or
    tab as delimiter (then with a decimal comma), ``#`` comment lines, header names
    in any case, and a unit in a header (``displacement [mm]``, ``force (kN)``),
    which scales the column to SI; a header without a unit is in the SI unit of
    :data:`COLUMNS`.

    Parameters
    ----------
    path : str
        CSV file with a header row.
    units : dict, optional
        Column name to unit (the sidecar's ``units``), for columns whose header
        gives none; a header that gives another unit is an error.

    Returns
    -------
    dict
        Column name to float array [SI unit], for the known columns present.

    Raises
    ------
    DataError
        Listing every problem found, each naming its row (the file's line
        number) and column: missing or repeated column, a unit that is not one
        of the column's, non-numeric cell, NaN/inf, time not strictly
        increasing.
    """
    name = os.path.basename(path)
    try:
        numbers, rows, delimiter = read_rows(path)
    except OSError as exc:
        raise DataError(f"{path}: cannot read: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise DataError(f"{name}: not UTF-8 text (byte {exc.start}: "
                        f"{exc.object[exc.start:exc.start + 1]!r}); save it as UTF-8 CSV") from exc
    if not rows:
        raise DataError(f"{name}: empty file (a header row is required)")
    header_line, header = numbers[0], rows[0]
    shown = ", ".join(header)
    problems = []
    idx, factor = {}, {}
    named = set()  # known columns in the header, with a usable unit or not
    for j, cell in enumerate(header):
        col, unit = header_name(cell)
        if col not in COLUMNS:
            continue
        if col in named:
            problems.append(f"{name}: row {header_line}: column {col!r} appears twice "
                            f"(header: {shown})")
            continue
        named.add(col)
        given = (units or {}).get(col)
        if given is not None and unit is not None and given != unit:
            problems.append(f"{name}: row {header_line}, column {col!r}: the header says "
                            f"{unit!r}, the sidecar's units say {given!r}")
            continue
        unit = unit if unit is not None else given
        try:
            idx[col], factor[col] = j, factor_to_si(unit, COLUMNS[col])
        except ValueError as exc:
            problems.append(f"{name}: row {header_line}, column {col!r}: {exc}")
    for col in REQUIRED:
        if col not in named:
            problems.append(f"{name}: missing column {col!r} (header: {shown}; expected "
                            f"{', '.join(REQUIRED)} and {' and/or '.join(SIGNALS)})")
    if not any(s in named for s in SIGNALS):
        problems.append(f"{name}: needs a 'force' or a 'voltage' column (header: {shown})")
    if problems:
        raise DataError("\n".join(problems))
    wanted = [c for c in REQUIRED + SIGNALS + OPTIONAL if c in idx]
    number = float if delimiter == "," else (lambda cell: to_float(cell, True))
    body = rows[1:]
    data = {c: np.empty(len(body)) for c in wanted}
    for r, row in enumerate(body):
        line = numbers[r + 1]
        for c in wanted:
            j = idx[c]
            if j >= len(row):
                problems.append(f"{name}: row {line}, column {c!r}: missing cell")
                data[c][r] = np.nan
                continue
            cell = row[j]
            try:
                val = number(cell)
            except ValueError:
                problems.append(f"{name}: row {line}, column {c!r}: {cell!r} is not a number")
                data[c][r] = np.nan
                continue
            if not math.isfinite(val):
                problems.append(f"{name}: row {line}, column {c!r}: {cell} is not finite")
            data[c][r] = val * factor[c]
        if len(problems) > 20:
            problems.append("... (further problems not listed)")
            break
    if not problems and len(body) < 8:
        problems.append(f"{name}: only {len(body)} data rows; at least 8 are needed")
    if not problems:
        t = data["time"]
        bad = np.nonzero(np.diff(t) <= 0.0)[0]
        for k in bad[:5]:
            problems.append(f"{name}: row {numbers[k + 2]}, column 'time': "
                            f"{float(t[k + 1])!r} s does not increase (previous row "
                            f"{float(t[k])!r} s); time must be strictly increasing")
        if len(bad) > 5:
            problems.append(f"... ({len(bad) - 5} more rows where time does not increase)")
    if problems:
        raise DataError("\n".join(problems))
    return data


def read_sidecar(csv_path):
    """Read the JSON sidecar beside ``csv_path`` (same stem), or ``{}``.

    Parameters
    ----------
    csv_path : str
        The CSV file.

    Returns
    -------
    dict
        The sidecar's content.

    Raises
    ------
    DataError
        When the sidecar is not valid JSON, not an object, names an unknown
        variant, or gives a non-numeric parameter.
    """
    stem, _ = os.path.splitext(csv_path)
    path = stem + ".json"
    if not os.path.exists(path):
        return {}
    try:
        with open(path) as fh:
            meta = json.load(fh)
    except json.JSONDecodeError as exc:
        raise DataError(f"{os.path.basename(path)}: line {exc.lineno}: invalid JSON: "
                        f"{exc.msg}") from exc
    if not isinstance(meta, dict):
        raise DataError(f"{os.path.basename(path)}: must hold a JSON object")
    check_meta(meta, os.path.basename(path))
    return meta


#: sidecar and option keys beside the FMU parameters of the variants
_KNOWN_KEYS = _META_KEYS | {"smoothing_window", "R_external"}

#: scale of the data beyond which identify warns (it is not what a shock absorber does:
#: likely millimetres or another unit read as SI) and beyond which it refuses
WARN_AMPLITUDE = 0.5  # m, displacement half range
REFUSE_AMPLITUDE = 5.0  # m
WARN_SPEED = 10.0  # m/s
WARN_SLOW = 1.0e-3  # m/s, peak speed: slower than a bench test of a shock absorber
REFUSE_SLOW = 1.0e-4  # m/s (a 1 kHz record whose time is in ms: 1 s between samples)
WARN_FORCE = 1.0e5  # N


def _parameter_names():
    from shockfmu.physics.registry import ABSORBERS

    return {v.name for cls in ABSORBERS.values() for v in cls.PARAMETERS}


def check_meta(meta, where):
    """Check the keys and values of a sidecar or of the options.

    Every key must be a sidecar key (``variant``, ``description``, ...,
    ``smoothing_window``, ``R_external``) or a parameter of an absorber FMU;
    parameters must be finite numbers; ``smoothing_window`` a finite time > 0;
    ``units`` an object of column: unit, each unit one of the column's
    (:data:`COLUMNS`, :mod:`shockfmu.tables`).

    Parameters
    ----------
    meta : dict
        Sidecar or options.
    where : str
        What ``meta`` came from (for the message).

    Raises
    ------
    DataError
        Listing every problem, each naming the key and its value.
    """
    problems = []
    v = meta.get("variant")
    if v is not None and v not in VARIANTS:
        problems.append(f"{where}: variant = {v!r}: must be one of {', '.join(VARIANTS)}")
    names = _parameter_names()
    for k, val in meta.items():
        if k not in _KNOWN_KEYS and k not in names:
            problems.append(f"{where}: unknown key {k!r} (= {val!r}): neither a sidecar key "
                            f"({', '.join(sorted(_KNOWN_KEYS))}) nor a parameter of an "
                            "absorber FMU")
            continue
        if k in _META_KEYS:
            continue
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            problems.append(f"{where}: {k} = {val!r}: must be a number")
        elif not math.isfinite(val):
            problems.append(f"{where}: {k} = {val}: must be finite")
    units = meta.get("units")
    if units is not None:
        if not isinstance(units, dict):
            problems.append(f"{where}: units = {units!r}: must be an object of column: unit")
        else:
            for col, unit in units.items():
                if col not in COLUMNS:
                    problems.append(f"{where}: units: {col!r} is not a column "
                                    f"({', '.join(COLUMNS)})")
                elif not isinstance(unit, str) or scale_of(unit, COLUMNS[col]) is None:
                    problems.append(f"{where}: units: {col} = {unit!r} is not one of "
                                    f"{', '.join(units_of(COLUMNS[col]))}")
    sw = meta.get("smoothing_window")
    if isinstance(sw, (int, float)) and not isinstance(sw, bool) and math.isfinite(sw) \
            and not sw > 0:
        problems.append(f"{where}: smoothing_window = {sw:g} s: must be > 0")
    for k in ("R_external", "R_internal"):
        if isinstance(meta.get(k), (int, float)) and not meta[k] >= 0:
            problems.append(f"{where}: {k} = {meta[k]:g} ohm: must be >= 0")
    if problems:
        raise DataError("\n".join(problems))


def plausibility(rec):
    """Warnings about the scale of a record; raises for what cannot be right.

    Parameters
    ----------
    rec : Record
        The data.

    Returns
    -------
    list of str
        Messages (without the ``warning:`` prefix), each naming the column.

    Raises
    ------
    DataError
        For a displacement half range over ``REFUSE_AMPLITUDE``, a peak speed under
        ``REFUSE_SLOW`` or a measured signal that is zero in every row.
    """
    out = []
    amp = 0.5 * float(np.ptp(rec.x))
    if amp > REFUSE_AMPLITUDE:
        raise DataError(f"{rec.name}: column 'displacement': half range {amp:g} m; no shock "
                        "absorber moves that far (if it is in mm, say so in its header: "
                        "'displacement [mm]')")
    if amp > WARN_AMPLITUDE:
        out.append(f"{rec.name}: column 'displacement': half range {amp:g} m is more than "
                   f"{WARN_AMPLITUDE:g} m (if it is in mm, say so in its header: "
                   "'displacement [mm]')")
    vmax = float(np.max(np.abs(rec.v)))
    col = "'velocity'" if not rec.velocity_derived else "'velocity' (from 'displacement')"
    if vmax > WARN_SPEED:
        out.append(f"{rec.name}: column {col}: peak {vmax:g} m/s is more than "
                   f"{WARN_SPEED:g} m/s (check the units of time and displacement)")
    elif vmax < REFUSE_SLOW:
        raise DataError(f"{rec.name}: column 'time': the motion's peak speed is {vmax:.3g} "
                        f"m/s with {float(np.median(np.diff(rec.t))):.3g} s between samples; "
                        "no bench test of a shock absorber is that slow (if time is in ms, "
                        "say so in its header: 'time [ms]')")
    elif vmax < WARN_SLOW:
        out.append(f"{rec.name}: column {col}: peak {vmax:.3g} m/s is less than "
                   f"{WARN_SLOW:g} m/s, slower than a bench test of a shock absorber (if "
                   "time is in ms, say so in its header: 'time [ms]')")
    for col, y in (("force", rec.force), ("voltage", rec.voltage), ("current", rec.current)):
        if y is None:
            continue
        if not np.any(y != 0.0):
            raise DataError(f"{rec.name}: column {col!r} is 0 in every row: nothing to fit "
                            "(drop the column if it was not measured)")
        if col == "force" and float(np.max(np.abs(y))) > WARN_FORCE:
            out.append(f"{rec.name}: column 'force': peak {float(np.max(np.abs(y))):g} N is "
                       f"more than {WARN_FORCE:g} N (is it in N?)")
    return out


def local_poly_derivatives(t, x, half_width, degree=3):
    """Smoothed value and first two derivatives by a local polynomial fit.

    Parameters
    ----------
    t, x : ndarray
        Sample times [s] (strictly increasing) and values.
    half_width : int
        Half window in samples (window ``2 * half_width + 1``); windows are
        shifted inwards at the ends.
    degree : int
        Polynomial degree (>= 2).

    Returns
    -------
    xs, dx, ddx : ndarray
        Fitted value, first and second derivative at each sample [x's unit, per s,
        per s^2].

    Notes
    -----
    Uniform sampling uses :func:`scipy.signal.savgol_filter` (``mode="interp"``,
    the same estimator); uneven sampling solves the local least-squares
    problems in the sample times, vectorised over samples.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 201)
    >>> xs, dx, ddx = local_poly_derivatives(t, t ** 2, 5)
    >>> bool(np.allclose(dx, 2 * t) and np.allclose(ddx, 2.0))
    True
    """
    n = len(t)
    k = int(min(half_width, (n - 1) // 2))
    w = 2 * k + 1
    degree = min(degree, w - 1)
    h = np.diff(t)
    if np.all(np.abs(h - h.mean()) <= 1e-6 * h.mean()):
        dt = h.mean()
        xs = savgol_filter(x, w, degree, mode="interp")
        dx = savgol_filter(x, w, degree, deriv=1, delta=dt, mode="interp")
        ddx = savgol_filter(x, w, degree, deriv=2, delta=dt, mode="interp")
        return xs, dx, ddx
    xs = np.empty(n)
    dx = np.empty(n)
    ddx = np.empty(n)
    centre = np.clip(np.arange(n), k, n - 1 - k)
    for lo in range(0, n, 8192):
        i = np.arange(lo, min(n, lo + 8192))
        idx = centre[i, None] + np.arange(-k, k + 1)[None, :]
        scale = (t[idx[:, -1]] - t[idx[:, 0]])[:, None] / 2.0
        tau = (t[idx] - t[i, None]) / scale
        V = tau[:, :, None] ** np.arange(degree + 1)[None, None, :]
        A = np.einsum("nwi,nwj->nij", V, V)
        b = np.einsum("nwi,nw->ni", V, x[idx])
        c = np.linalg.solve(A, b[:, :, None])[:, :, 0]
        s = scale[:, 0]
        xs[i] = c[:, 0]
        dx[i] = c[:, 1] / s
        ddx[i] = 2.0 * c[:, 2] / s ** 2
    return xs, dx, ddx


def find_cycles(x, band=0.1):
    """Start indices of full motion cycles (upward crossings, Schmitt trigger).

    A cycle starts where ``x`` rises through its median after having been
    below ``median - band * amplitude``; crossings need to alternate above
    ``median + band * amplitude``, so noise does not count as motion.

    Parameters
    ----------
    x : ndarray
        Displacement [m].
    band : float
        Hysteresis band as a fraction of the half range (5th-95th percentile) [-].

    Returns
    -------
    ndarray of int
        Sample indices where cycles start [-]; ``len - 1`` full cycles.
    """
    lo, hi = np.percentile(x, [5.0, 95.0])
    amp = 0.5 * (hi - lo)
    if not amp > 0.0:
        return np.zeros(0, int)
    mid = 0.5 * (hi + lo)
    xl, xh = mid - band * amp, mid + band * amp
    # Schmitt trigger: the samples outside the band, labelled above/below
    ev = np.nonzero((x < xl) | (x > xh))[0]
    if len(ev) == 0:
        return np.zeros(0, int)
    lab = (x[ev] > xh).astype(int)
    starts = []
    for j in np.nonzero(np.diff(lab) > 0)[0] + 1:  # below -> above transitions
        i0, i1 = ev[j - 1], ev[j]
        seg = np.nonzero(x[i0:i1 + 1] >= mid)[0]
        starts.append(i0 + (seg[0] if len(seg) else 0))
    return np.asarray(starts, int)


def _end_match(t, x, window):
    """Cubic through the value and slope of ``x`` at both ends (local cubic fits over
    ``window`` [s]): subtracted, the rest starts and ends at rest, so its mirror
    extension is smooth to the second derivative and its spectrum has no leakage."""
    T = t[-1] - t[0]
    m = int(min(max(8, round(window / (t[1] - t[0]))), len(t) // 2))
    ends = []
    for sl in (slice(0, m), slice(len(t) - m, len(t))):
        tc = t[sl] - t[sl][0 if sl.start == 0 else -1]
        c = np.polyfit(tc, x[sl], 3)
        ends.append((c[-1], c[-2]))
    (x0, d0), (x1, d1) = ends
    s = (t - t[0]) / T
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    p = h00 * x0 + h10 * T * d0 + h01 * x1 + h11 * T * d1
    dp = ((6 * s ** 2 - 6 * s) * x0 + (3 * s ** 2 - 4 * s + 1) * T * d0
          + (-6 * s ** 2 + 6 * s) * x1 + (3 * s ** 2 - 2 * s) * T * d1) / T
    ddp = ((12 * s - 6) * x0 + (6 * s - 4) * T * d0 + (-12 * s + 6) * x1
           + (6 * s - 2) * T * d1) / T ** 2
    return p, dp, ddp


def spectral_derivatives(t, x, sigma, f_min=0.0, end_window=0.05):
    """Smoothed value and first two derivatives of a motion signal, by its spectrum.

    A cubic through the value and slope at both ends is subtracted, the rest
    extended by its mirror image (so the periodic extension is smooth) and
    transformed. White noise of standard deviation ``sigma`` puts the same
    expected power ``N sigma^2`` into every bin of the ``N``-point transform;
    the motion's bins stand above it. Every bin above the cut-off
    frequency (the highest at which the spectrum exceeds 20 times the noise
    level, plus 25 %, at least ``f_min``) is dropped; below it each bin is
    weighted by the Wiener gain ``max(0, 1 - N sigma^2 / |X|^2)``, the least
    squares trade between the motion's bias and the noise's variance. The
    derivatives are ``i omega`` and ``-omega^2`` times the weighted spectrum.

    Parameters
    ----------
    t, x : ndarray
        Sample times [s] and values (uneven sampling is resampled to the median
        interval and back).
    sigma : float
        Noise standard deviation of ``x`` [x's unit]
        (:func:`shockfmu.identify.noise.noise_std`).
    f_min : float
        Lowest cut-off [Hz].
    end_window : float
        Window [s] of the local fits that match the ends (see ``_end_match``).

    Returns
    -------
    xs, dx, ddx, f_cut : ndarray, ndarray, ndarray, float
        Smoothed value, first and second derivative, and the cut-off [Hz].

    Examples
    --------
    >>> t = np.arange(0.0, 4.0, 1e-3)
    >>> rng = np.random.default_rng(0)
    >>> x = 0.01 * np.sin(2 * np.pi * 1.5 * t) + rng.normal(0.0, 5e-6, len(t))
    >>> xs, v, a, fc = spectral_derivatives(t, x, 5e-6)
    >>> a_true = -0.01 * (2 * np.pi * 1.5) ** 2 * np.sin(2 * np.pi * 1.5 * t)
    >>> bool(np.sqrt(np.mean((a - a_true)[500:-500] ** 2)) < 0.01)
    True
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    h = np.diff(t)
    uniform = bool(np.all(np.abs(h - h.mean()) <= 1e-6 * h.mean()))
    if uniform:
        tt, xx, dt = t, x, float(h.mean())
    else:
        # A uniform grid from the first sample to the last, its interval the nearest to
        # the median: a grid that overshot the last sample would hold x constant there
        # (np.interp), and the end match would take that for the motion's end slope.
        n_int = max(int(round((t[-1] - t[0]) / float(np.median(h)))), 1)
        tt = np.linspace(t[0], t[-1], n_int + 1)
        dt = float(tt[1] - tt[0])
        xx = np.interp(tt, t, x)
    n = len(xx)
    trend, dtrend, ddtrend = _end_match(tt, xx, end_window)
    y = xx - trend
    ext = np.concatenate([y, y[-2:0:-1]])
    N = len(ext)
    X = np.fft.rfft(ext)
    f = np.fft.rfftfreq(N, dt)
    P = np.abs(X) ** 2
    noise = N * max(float(sigma), 1e-300) ** 2
    # the spectrum smoothed over 5 bins, so a single noisy bin does not set the cut-off
    Ps = np.convolve(P, np.ones(5) / 5.0, mode="same")
    strong = np.nonzero(Ps > 20.0 * noise)[0]
    f_cut = 1.25 * f[strong[-1]] if len(strong) else f[-1]
    f_cut = min(max(f_cut, f_min), f[-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        G = np.where(P > 0, np.clip(1.0 - noise / P, 0.0, 1.0), 0.0)
    G[f > f_cut] = 0.0
    G[0] = 1.0
    Xg = X * G
    w = 2.0 * np.pi * f
    xs = np.fft.irfft(Xg, N)[:n] + trend
    dx = np.fft.irfft(1j * w * Xg, N)[:n] + dtrend
    ddx = np.fft.irfft(-(w ** 2) * Xg, N)[:n] + ddtrend
    if not uniform:
        xs, dx, ddx = (np.interp(t, tt, c) for c in (xs, dx, ddx))
    return xs, dx, ddx, float(f_cut)


def make_record(name, cols, meta, smoothing_window=None):
    """Build a :class:`Record` from columns (validated), deriving ``v`` and ``a``.

    Without ``smoothing_window`` the derivatives are spectral, with the
    cut-off chosen from the noise of the displacement (or of the measured
    velocity) estimated from the data (:func:`spectral_derivatives`); with
    it, a local cubic fit over that window (Savitzky-Golay).

    Parameters
    ----------
    name : str
        File name (for messages).
    cols : dict
        Column name to values (SI).
    meta : dict
        Sidecar merged with the options.
    smoothing_window : float, optional
        Savitzky-Golay window [s].

    Returns
    -------
    Record
        The validated record.

    Raises
    ------
    DataError
        When the motion has fewer than two full cycles.
    """
    from shockfmu.identify.noise import noise_std

    t = np.asarray(cols["time"], float)
    x = np.asarray(cols["displacement"], float)
    starts = find_cycles(x)
    ncyc = max(len(starts) - 1, 0)
    if ncyc < 2:
        raise DataError(f"{name}: column 'displacement': only {ncyc} full cycle(s) of motion "
                        "found; at least two are needed (one to fit, one to check)")
    period = float(np.median(np.diff(t[starts])))
    dt = float(np.median(np.diff(t)))
    derived = "velocity" not in cols
    if smoothing_window is not None:
        span = float(t[-1] - t[0])
        if not smoothing_window <= 0.5 * span:
            raise DataError(f"{name}: smoothing_window = {smoothing_window:g} s: must be at "
                            f"most half the record ({0.5 * span:g} s)")
        half = max(3, int(round(0.5 * smoothing_window / dt)))
        xs, v, a = local_poly_derivatives(t, x, half, 3)
        if not derived:
            vm = np.asarray(cols["velocity"], float)
            _, a, _ = local_poly_derivatives(t, vm, half, 2)
            v = vm
    else:
        f_min = 2.0 / period
        # the ends are matched by local fits over 0.4 / f_cut (a pass with a tenth of
        # the period finds f_cut): short enough to follow the motion's fastest tone,
        # long enough to average the noise
        sx = noise_std(x)
        fc = spectral_derivatives(t, x, sx, f_min, 0.1 * period)[3]
        xs, v, a, _ = spectral_derivatives(t, x, sx, f_min, 0.4 / fc)
        if not derived:
            vm = np.asarray(cols["velocity"], float)
            sv = noise_std(vm)
            fc = spectral_derivatives(t, vm, sv, f_min, 0.1 * period)[3]
            v, a, _, _ = spectral_derivatives(t, vm, sv, f_min, 0.4 / fc)
    return Record(name=name, t=t, x=x, xs=xs, v=v, a=a,
                  force=cols.get("force"), voltage=cols.get("voltage"),
                  current=cols.get("current"), meta=dict(meta),
                  velocity_derived=derived, n_cycles=ncyc, cycle_starts=starts)


def load(paths, **overrides):
    """Load and validate one or several measured files of one device.

    Parameters
    ----------
    paths : str or list of str
        CSV files; each may have a JSON sidecar with the same stem.
    **overrides : dict
        Values that win over every sidecar (``variant``, ``R_external``, ...,
        ``smoothing_window`` [s]).

    Returns
    -------
    list of Record
        One per file.

    Raises
    ------
    DataError
        Naming the file, row and column of every problem, or when files
        disagree on the variant or on which signals they carry.
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [os.fspath(p) for p in paths]
    if not paths:
        raise DataError("no data file given")
    check_meta(overrides, "options")
    records = []
    problems = []
    for p in paths:
        try:
            meta = read_sidecar(p)
            cols = read_csv(p, overrides.get("units") or meta.get("units"))
            meta.update({k: v for k, v in overrides.items() if v is not None})
            sw = meta.get("smoothing_window")
            rec = make_record(os.path.basename(p), cols, meta, sw)
            rec.warnings = plausibility(rec)
            records.append(rec)
        except DataError as exc:
            problems.append(str(exc))
    if problems:
        raise DataError("\n".join(problems))
    variants = {r.meta.get("variant") for r in records}
    if len(variants) > 1:
        raise DataError("files disagree on the variant: "
                        + ", ".join(f"{r.name}: {r.meta.get('variant')}" for r in records))
    for s in SIGNALS:
        have = [r.force is not None if s == "force" else r.voltage is not None for r in records]
        if any(have) and not all(have):
            raise DataError(f"column {s!r} is in some files but not in others: "
                            + ", ".join(r.name for r, h in zip(records, have) if not h))
    return records
