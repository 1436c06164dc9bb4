"""Fast models for identification: baselines of each variant plus effect terms.

Every model is *separable*: for fixed nonlinear parameters ``theta``
(time constants, gaps, delays) the predicted force and voltage are linear
in the remaining coefficients ``beta`` (masses, dampings, friction levels),
so :mod:`shockfmu.identify.fit` solves ``beta`` by least squares and searches
only ``theta``. The kinematics ``x, v, a`` are measured, so algebraic terms
are columns computed at once with numpy; terms with memory (Dahl state,
flywheel, backlash, clutch) are short loops or scans over the samples.

Sign convention (the port contract): ``F * v > 0`` is power into the
absorber; ``v > 0`` is rebound, ``v < 0`` jounce.

Baselines
---------
``viscous``       ``F = c v``                                    (``c``)
``rack_pinion``   ``F = m_eq a + C_eq v``, ``V = k_V v``          (ch. 2.2.5)
``mmr``           ideal-clutch rectifier (ch. 4): a flywheel of equivalent
                  mass ``m_s`` at the rack end, free decay under the generator
                  damping ``c_g`` when ``|v|`` falls below its speed ``w``;
                  ``F = m_s a + c_g v`` when engaged, else 0; ``V = k_V w``
``ball_screw_mmr`` as ``mmr`` (lead-based ratio)

Effects (parameter names of the physics cores)
----------------------------------------------
``inertia``               ``m_rack a``                       (viscous, mmr)
``viscous_friction``      ``k_v v``                          (mmr)
``coulomb_friction``      ``F_c tanh(v / v_eps)``
``stribeck_friction``     ``(F_c + (F_s - F_c) exp(-(|v|/v_s)^2)) tanh(v / v_eps)``
``hysteresis``            Dahl ``F_hyst z``, ``dz/dx = (sign(v) - z) / x_hyst``
``force_offset``          ``F_offset``
``sensor_delay``          force and voltage lag the motion by ``t_delay``
``asymmetric_damping``    ``c_rebound`` for ``v > 0``, ``c_jounce`` for ``v < 0``
``inductance``            generator current lags: damping and voltage act on
                          ``v`` low-passed with ``tau = L / (R_internal + R_external)``;
                          mmr: the current lags the flywheel speed, which then
                          decays as a second-order system (:func:`flywheel_inductive`)
``compliance``            a spring ``K_b`` in series: ``F = H(s) F_rigid``,
                          ``H = K_b / (m s^2 + c s + K_b)``; mmr: a compliant
                          clutch ``K_c`` without dead travel (:func:`clutch_lag`
                          with ``d_clutch = 0``)
``backlash``              gap ``2 B`` between the rack (``m_rack``) and the
                          driven mass ``m_1`` (damping ``c_1``), Hunt-Crossley
                          contact ``K_b delta + C_b d(delta)/dt`` (ch. 2.2.3)
``clutch_engagement_lag`` clutch dead travel ``d_clutch`` and engagement
                          stiffness ``K_c`` between input and flywheel (mmr)
"""

import math

import numpy as np
from scipy.signal import lfilter, lfilter_zi

EFFECTS = ("inertia", "viscous_friction", "coulomb_friction", "stribeck_friction",
           "backlash", "inductance", "asymmetric_damping", "clutch_engagement_lag",
           "compliance", "hysteresis", "force_offset", "sensor_delay")

#: effects that make sense for each variant (others are already in the
#: baseline or have no physical meaning there)
APPLICABLE = {
    # no compliance: the viscous FMU has no series spring, and every effect identify
    # names is an option of the FMU it calibrates
    "viscous": ("inertia", "coulomb_friction", "stribeck_friction", "asymmetric_damping",
                "hysteresis", "force_offset", "sensor_delay"),
    "rack_pinion": ("coulomb_friction", "stribeck_friction", "backlash", "inductance",
                    "asymmetric_damping", "compliance", "hysteresis", "force_offset",
                    "sensor_delay"),
    "mmr": ("inertia", "viscous_friction", "coulomb_friction", "stribeck_friction",
            "inductance", "clutch_engagement_lag", "compliance", "hysteresis", "force_offset",
            "sensor_delay"),
}
APPLICABLE["ball_screw_mmr"] = APPLICABLE["mmr"]

#: pairs that are not combined in one extended model (one replaces the
#: structure the other modifies)
EXCLUSIVE = {
    frozenset(("backlash", "inductance")), frozenset(("backlash", "asymmetric_damping")),
    frozenset(("backlash", "compliance")), frozenset(("coulomb_friction", "stribeck_friction")),
    frozenset(("inductance", "compliance")),
    # mmr: both modify the clutch model; the clutch model has no coil current
    frozenset(("compliance", "clutch_engagement_lag")),
    frozenset(("inductance", "clutch_engagement_lag")),
}

#: units of every parameter that identify reports
UNITS = {
    "m_eq": "kg", "C_eq": "N.s/m", "c": "N.s/m", "m_s": "kg", "c_g": "N.s/m",
    "k_V": "V.s/m", "m_rack": "kg", "k_v": "N.s/m", "F_c": "N", "F_s": "N", "v_s": "m/s",
    "F_hyst": "N", "x_hyst": "m", "F_offset": "N", "t_delay": "s", "c_rebound": "N.s/m",
    "c_jounce": "N.s/m", "L": "H", "tau_L": "s", "K_b": "N/m", "C_b": "N.s/m", "B": "m",
    "m_1": "kg", "c_1": "N.s/m", "d_clutch": "m", "K_c": "N/m", "C_c": "N.s/m", "R_jounce": "ohm",
    "R_rebound": "ohm", "J_G": "kg.m2", "tau_s": "s", "tau_1": "s",
}

#: damping ratio of the backlash contact, C_b = 2 ZETA_CONTACT sqrt(K_b m_1): not
#: searched (the contact ringing is barely sampled), only K_b is
ZETA_CONTACT = 0.2

#: damping ratio of the clutch engagement spring, not searched (only K_c is)
ZETA_CLUTCH = 0.05

#: smoothing of sign(v) in the friction terms, as a fraction of RMS velocity
V_EPS_FRACTION = 0.01


def is_mmr(variant):
    """``True`` for the motion-rectifier variants."""
    return variant in ("mmr", "ball_screw_mmr")


# --------------------------------------------------------------------------
# signal helpers
# --------------------------------------------------------------------------

def _uniform(t):
    h = np.diff(t)
    return bool(np.all(np.abs(h - h.mean()) <= 1e-6 * h.mean()))


def tustin(num, den, h):
    """Bilinear (Tustin) discretisation of a transfer function of order <= 2.

    Parameters
    ----------
    num, den : sequence of float
        Coefficients in descending powers of ``s`` (at most 3 each).
    h : float
        Sampling interval [s].

    Returns
    -------
    b, a : ndarray
        Discrete coefficients with ``a[0] = 1``.
    """
    n = max(len(num), len(den))
    if n > 3:
        raise ValueError("tustin: order > 2 not supported")
    k = 2.0 / h
    if n <= 2:
        b1, b0 = ([0.0] * (2 - len(num)) + list(num))
        a1, a0 = ([0.0] * (2 - len(den)) + list(den))
        b = np.array([b1 * k + b0, -b1 * k + b0])
        a = np.array([a1 * k + a0, -a1 * k + a0])
    else:
        b2, b1, b0 = ([0.0] * (3 - len(num)) + list(num))
        a2, a1, a0 = ([0.0] * (3 - len(den)) + list(den))
        kk = k * k
        b = np.array([b2 * kk + b1 * k + b0, 2.0 * (b0 - b2 * kk), b2 * kk - b1 * k + b0])
        a = np.array([a2 * kk + a1 * k + a0, 2.0 * (a0 - a2 * kk), a2 * kk - a1 * k + a0])
    return b / a[0], a / a[0]


def lti(t, u, num, den):
    """Response of a continuous transfer function ``num(s)/den(s)`` (order <= 2).

    Tustin discretisation; the filter starts in steady state for the first
    input sample. ``u`` may be 2-D (samples along axis 0, columns filtered
    at once). Uneven sampling is resampled to the median step and back.

    Examples
    --------
    A first-order lag of 10 ms passes a 1 Hz sine with gain
    ``1 / sqrt(1 + (2 pi 0.01)^2) = 0.998``:

    >>> t = np.arange(0.0, 3.0, 1e-3)
    >>> y = lti(t, np.sin(2 * np.pi * t), [1.0], [0.01, 1.0])
    >>> round(float(np.max(y[1000:])), 3)
    0.998
    """
    u = np.asarray(u, float)
    uniform = _uniform(t)
    if uniform:
        tt, uu = t, u
    else:
        dt = float(np.median(np.diff(t)))
        tt = np.arange(t[0], t[-1] + 0.5 * dt, dt)
        uu = (np.interp(tt, t, u) if u.ndim == 1
              else np.column_stack([np.interp(tt, t, c) for c in u.T]))
    h = float(tt[1] - tt[0])
    b, a = tustin(num, den, h)
    zi = lfilter_zi(b, a)
    zi = zi[:, None] * uu[0][None, ...] if uu.ndim == 2 else zi * uu[0]
    y, _ = lfilter(b, a, uu, axis=0, zi=zi)
    if uniform:
        return y
    if y.ndim == 1:
        return np.interp(t, tt, y)
    return np.column_stack([np.interp(t, tt, c) for c in y.T])


def lowpass(t, u, tau):
    """First-order low pass ``1 / (tau s + 1)`` of ``u`` (``tau`` [s])."""
    if tau <= 0.0:
        return np.asarray(u, float)
    return lti(t, u, [1.0], [tau, 1.0])


def delayed(t, u, delay):
    """``u(t - delay)`` by linear interpolation (held at the first sample)."""
    if delay == 0.0:
        return u
    return np.interp(t - delay, t, u)


def smooth_sign(v, v_eps):
    """``tanh(v / v_eps)``: the sign of ``v`` with a smooth zero crossing."""
    return np.tanh(v / v_eps)


def dahl_state(xs, x_hyst):
    """Dahl hysteresis state along the displacement path, exact per sample.

    ``dz/dx = (sign(dx) - z) / x_hyst``, so over a monotonic step
    ``z_k = e_k z_{k-1} + (1 - e_k) s_k`` with ``e_k = exp(-|dx_k| / x_hyst)``
    and ``z(0) = 0``. Unrolled, ``z_k = sum_j (1 - e_j) s_j exp(-(S_k - S_j) / x_hyst)``
    with ``S`` the travelled path; the positive and negative parts are
    accumulated in log space (``logaddexp.accumulate``), so there is no loop
    and no overflow.

    Parameters
    ----------
    xs : ndarray
        Displacement [m] (smoothed, so noise does not reset the state).
    x_hyst : float
        Characteristic displacement [m].

    Examples
    --------
    >>> z = dahl_state(np.linspace(0.0, 0.01, 101), 1e-3)
    >>> round(float(z[-1]), 4)
    1.0
    """
    dx = np.diff(xs)
    adx = np.abs(dx)
    S = np.cumsum(adx) / x_hyst
    u = -np.expm1(-adx / x_hyst)
    z = np.zeros(len(xs))
    with np.errstate(divide="ignore"):
        for sgn in (1.0, -1.0):
            m = (np.sign(dx) == sgn)
            if not m.any():
                continue
            lp = np.where(m, np.log(np.where(m, u, 1.0)) + S, -np.inf)
            acc = np.logaddexp.accumulate(lp)
            z[1:] += sgn * np.exp(acc - S)
    return z


def _memo(fn):
    """Cache a loop model's output per (input arrays, parameters).

    The searches call the same record with the same parameters many times
    (every coefficient refit, every combination); entries keep a reference
    to their input arrays so an id cannot be reused while cached.
    """
    cache = {}
    order = []

    def wrapper(t, *args):
        arrays = tuple(a for a in args if isinstance(a, np.ndarray))
        scalars = tuple(float(a) for a in args if not isinstance(a, np.ndarray))
        key = (id(t),) + tuple(id(a) for a in arrays) + scalars
        hit = cache.get(key)
        if hit is not None and hit[0] is t and all(x is y for x, y in zip(hit[1], arrays)):
            return hit[2]
        out = fn(t, *args)
        cache[key] = (t, arrays, out)
        order.append(key)
        if len(order) > 48:
            cache.pop(order.pop(0), None)
        return out
    wrapper.__doc__ = fn.__doc__
    wrapper.__name__ = fn.__name__
    wrapper.__wrapped__ = fn
    return wrapper


def flywheel_ideal(t, v, tau):
    """Flywheel speed of the ideal-clutch rectifier and the engagement mask.

    The flywheel (rack-equivalent speed ``w`` [m/s]) decays freely as
    ``exp(-t / tau)`` (``tau = m_s / c_g``) and is driven whenever ``|v|``
    reaches it, so ``w_k = max_{j<=k} |v_j| exp(-(t_k - t_j) / tau)``: a
    running maximum, computed in log space without a loop.

    Returns
    -------
    w : ndarray
        Flywheel speed [m/s].
    engaged : ndarray of bool
        ``True`` where the clutch drives the flywheel (``w == |v|``).
    """
    with np.errstate(divide="ignore"):
        lv = np.log(np.abs(v)) + (t - t[0]) / tau
    cm = np.maximum.accumulate(lv)
    engaged = lv >= cm
    w = np.exp(cm - (t - t[0]) / tau)
    return w, engaged & (np.abs(v) > 0.0)


@_memo
def flywheel_inductive(t, v, a, tau, tau_L):
    """Ideal-clutch rectifier with an inductive generator (coil time constant ``tau_L``).

    In rack-speed units, ``i`` is the generator current (``c_g i`` its force,
    ``tau = m_s / c_g``, ``tau_L = L / (R_internal + R_external)``)::

        tau_L di/dt = w - i
        dw/dt = -i / tau          (clutch overrunning, w > |v|)
        w = |v|                   (engaged)

    Each sample interval is integrated exactly: free, the 2x2 linear system
    (:func:`expm2`); engaged, the current lag with ``|v|`` linear over the
    step. A free clutch engages at a sample when the free flywheel would fall
    below the input speed there (a step in which it engages is split at the
    crossing, by linear interpolation); an engaged clutch releases when the
    force it must transmit, ``m_s d|v|/dt + c_g i``, would turn negative (with
    the measured acceleration ``a``: noise in ``v`` alone does not make it
    chatter). ``tau_L -> 0`` is :func:`flywheel_ideal`.

    Returns
    -------
    w : ndarray
        Flywheel speed [m/s].
    i : ndarray
        Current in rack-speed units [m/s] (force per ``c_g``, voltage per ``k_V``).
    engaged : ndarray of bool
        ``True`` where the clutch drives the flywheel.
    """
    tt, dt = _resampled(t)
    vv = v if dt is None else np.interp(tt, t, v)
    aa = a if dt is None else np.interp(tt, t, a)
    u = np.abs(vv).tolist()
    ua_abs = (tau * np.sign(vv) * aa).tolist()  # tau d|v|/dt
    h = float(tt[1] - tt[0])
    P = expm2(np.array([[0.0, -1.0 / tau], [1.0 / tau_L, -1.0 / tau_L]]), h)
    p00, p01, p10, p11 = float(P[0, 0]), float(P[0, 1]), float(P[1, 0]), float(P[1, 1])
    # engaged: i' = (u - i) / tau_L with u = ua + (ub - ua) s / h, exactly
    dec = math.exp(-h / tau_L)
    c1 = tau_L / h * (1.0 - dec)
    A = np.array([[0.0, -1.0 / tau], [1.0 / tau_L, -1.0 / tau_L]])
    n = len(tt)
    wo = [0.0] * n
    io = [0.0] * n
    eng = [False] * n
    w = i = 0.0
    free = True
    for k in range(1, n):
        ua, ub = u[k - 1], u[k]
        if not free:  # engaged: stays so while the transmitted force is positive
            ie = i * dec + ub * (1.0 - c1) + ua * (c1 - dec)
            if ua_abs[k] + ie >= 0.0 and ub > 0.0:
                w, i = ub, ie
                wo[k], io[k], eng[k] = w, i, True
                continue
        wf = p00 * w + p01 * i
        if wf > ub or not free:
            w, i = wf, p10 * w + p11 * i
            free = True
            wo[k], io[k] = w, i
            continue
        g0 = w - ua
        if free and g0 > 0.0:  # engages within the step: split at the crossing
            f = g0 / (g0 - (wf - ub))
            hs = f * h
            Ps = expm2(A, hs)
            i = float(Ps[1, 0]) * w + float(Ps[1, 1]) * i
            um, hr = ua + f * (ub - ua), h - hs
            ds = math.exp(-hr / tau_L)
            cs = tau_L / hr * (1.0 - ds) if hr > 0.0 else 1.0
            i = i * ds + ub * (1.0 - cs) + um * (cs - ds)
        else:
            i = i * dec + ub * (1.0 - c1) + ua * (c1 - dec)
        w = ub
        free = False
        eng[k] = ub > 0.0
        wo[k] = w
        io[k] = i
    wo, io, eng = np.asarray(wo), np.asarray(io), np.asarray(eng)
    if dt is not None:
        wo, io = np.interp(t, tt, wo), np.interp(t, tt, io)
        eng = np.interp(t, tt, eng.astype(float)) > 0.5
    return wo, io, eng


def expm2(A, h):
    """``exp(A h)`` of a 2x2 matrix in closed form.

    With ``A h = s I + N``, ``s = tr(A h) / 2``, ``N^2 = q^2 I``:
    ``exp(A h) = e^s (cosh(q) I + sinh(q) / q N)`` (``q`` may be imaginary).

    Examples
    --------
    >>> from scipy.linalg import expm
    >>> A = np.array([[0.0, 1.0], [-400.0, -3.0]])
    >>> bool(np.allclose(expm2(A, 0.01), expm(A * 0.01)))
    True
    """
    M = np.asarray(A, float) * h
    s = 0.5 * (M[0, 0] + M[1, 1])
    N = M - s * np.eye(2)
    q2 = N[0, 0] ** 2 + N[0, 1] * N[1, 0]
    q = np.sqrt(complex(q2))
    if abs(q) < 1e-8:
        c, sq = 1.0 + q2 / 2.0, 1.0 + q2 / 6.0
    else:
        c, sq = np.cosh(q).real, (np.sinh(q) / q).real
    return math.exp(s) * (c * np.eye(2) + sq * N)


def foh_map(a00, a01, a10, a11, b0, b1, h):
    """Exact step of ``y' = A y + B u`` with ``u`` linear over the step (2 states).

    Returns ``(Phi00, Phi01, Phi10, Phi11, G0_0, G0_1, G1_0, G1_1)`` so that
    ``y(h) = Phi y0 + G0 u0 + G1 (u1 - u0)`` with
    ``G0 = A^-1 (Phi - I) B`` and ``G1 = (A^-2 (Phi - I) - h A^-1) B / h``.
    Plain floats (it is called at every contact event).

    Examples
    --------
    >>> m = foh_map(0.0, 1.0, -100.0, -2.0, 0.0, 1.0, 1e-3)
    >>> round(m[0], 9), round(m[4], 12)
    (0.999950034, 4.99663e-07)
    """
    s = 0.5 * (a00 + a11) * h
    n00, n01, n10, n11 = a00 * h - s, a01 * h, a10 * h, a11 * h - s
    q2 = n00 * n00 + n01 * n10
    if abs(q2) < 1e-16:
        c, sq = 1.0 + 0.5 * q2, 1.0 + q2 / 6.0
    elif q2 > 0.0:
        q = math.sqrt(q2)
        c, sq = math.cosh(q), math.sinh(q) / q
    else:
        q = math.sqrt(-q2)
        c, sq = math.cos(q), math.sin(q) / q
    es = math.exp(s)
    p00, p01 = es * (c + sq * n00), es * sq * n01
    p10, p11 = es * sq * n10, es * (c + sq * n11)
    det = a00 * a11 - a01 * a10
    i00, i01, i10, i11 = a11 / det, -a01 / det, -a10 / det, a00 / det
    # (Phi - I) B
    e0 = (p00 - 1.0) * b0 + p01 * b1
    e1 = p10 * b0 + (p11 - 1.0) * b1
    g0 = i00 * e0 + i01 * e1
    g1 = i10 * e0 + i11 * e1
    # A^-2 (Phi - I) B - h A^-1 B
    f0 = i00 * g0 + i01 * g1 - h * (i00 * b0 + i01 * b1)
    f1 = i10 * g0 + i11 * g1 - h * (i10 * b0 + i11 * b1)
    return p00, p01, p10, p11, g0, g1, f0 / h, f1 / h


def _resampled(t):
    if _uniform(t):
        return t, None
    dt = float(np.median(np.diff(t)))
    return np.arange(t[0], t[-1] + 0.5 * dt, dt), dt


@_memo
def clutch_lag(t, v, tau, d_clutch, omega_c):
    """Rectifier with clutch dead travel and engagement stiffness.

    Engagement coordinate ``e`` (input travel ahead of the flywheel, in rack
    metres) grows with ``|v| - w`` and is held at 0 while the flywheel
    overruns; beyond the dead travel ``d_clutch`` the clutch spring
    (stiffness ``K_c``, damping ratio :data:`ZETA_CLUTCH`) transmits force.
    Normalised by ``m_s`` (``omega_c^2 = K_c / m_s``, ``q = e - d_clutch``)::

        de/dt = |v| - w
        dw/dt = omega_c^2 q + 2 zeta omega_c dq/dt - w / tau     (q > 0)
        dw/dt = -w / tau                                         (q <= 0)

    Each sample interval is integrated exactly (first-order hold on
    ``|v|``); steps in which the clutch engages or releases are split at the
    crossing.

    Returns
    -------
    w : ndarray
        Flywheel speed [m/s].
    g : ndarray
        Transmitted force per unit ``m_s`` [m/s^2], signed with ``v``.
    """
    tt, dt = _resampled(t)
    vv = v if dt is None else np.interp(tt, t, v)
    u = np.abs(vv).tolist()
    h = float(tt[1] - tt[0])
    w2 = omega_c * omega_c
    cz = 2.0 * ZETA_CLUTCH * omega_c
    a10, a11 = w2, -cz - 1.0 / tau

    def contact_map(hs):
        return foh_map(0.0, -1.0, a10, a11, 1.0, cz, hs)

    full = contact_map(h)

    def contact(q, w, ua, ub, m):
        p00, p01, p10, p11, g0, g1, r0, r1 = m
        du = ub - ua
        return p00 * q + p01 * w + g0 * ua + r0 * du, p10 * q + p11 * w + g1 * ua + r1 * du

    def free(e, w, ua, ub, hs):
        dec = math.exp(-hs / tau)
        return e + 0.5 * (ua + ub) * hs - w * tau * (1.0 - dec), w * dec

    d = d_clutch
    n = len(tt)
    wo = [0.0] * n
    go = [0.0] * n
    e = 0.0
    w = 0.0
    for k in range(1, n):
        ua, ub = u[k - 1], u[k]
        if e > d:  # clutch spring loaded
            q1, w1 = contact(e - d, w, ua, ub, full)
            if q1 <= 0.0:  # releases within the step: split at q = 0
                f = (e - d) / ((e - d) - q1)
                um = ua + f * (ub - ua)
                q1, w1 = contact(e - d, w, ua, um, contact_map(max(f * h, 1e-12)))
                e1, w1 = free(d, w1, um, ub, (1.0 - f) * h)
                e, w = max(e1, 0.0), w1
                if e > d:
                    e = d
            else:
                e, w = d + q1, w1
        else:
            e1, w1 = free(e, w, ua, ub, h)
            if e1 > d:  # engages within the step: split at e = d
                f = (d - e) / (e1 - e)
                um = ua + f * (ub - ua)
                _, wm = free(e, w, ua, um, f * h)
                q1, w1 = contact(0.0, wm, um, ub, contact_map(max((1.0 - f) * h, 1e-12)))
                e, w = d + max(q1, 0.0), w1
            else:
                e, w = max(e1, 0.0), w1
        wo[k] = w
        if e > d:
            go[k] = max(w2 * (e - d) + cz * (ub - w), 0.0)
    wo = np.asarray(wo)
    go = np.asarray(go) * np.sign(vv)
    if dt is not None:
        wo = np.interp(t, tt, wo)
        go = np.interp(t, tt, go)
    return wo, go


@_memo
def backlash_driven(t, x, v, B, tau1, omega_c, zeta):
    """Driven part behind a backlash gap (thesis ch. 2.2.3, Hunt-Crossley contact).

    The rack (driving part) moves as measured; the driven mass ``m_1`` with
    damping ``c_1`` (``tau1 = m_1 / c_1``) is pushed through the contact
    spring-damper only when the relative displacement leaves the gap::

        delta = x - x_1 - B  (x - x_1 > B),  x - x_1 + B  (x - x_1 < -B),  else 0
        x_1'' = -x_1' / tau1 + omega_c^2 delta + 2 zeta omega_c delta'

    with ``omega_c^2 = K_b / m_1`` and ``2 zeta omega_c = C_b / m_1``. Each
    sample interval is integrated exactly in contact (first-order hold: the
    rack's position and velocity linear within it) and in free flight; a step in which contact starts or ends is
    split at the crossing (located by linear interpolation), so impacts are
    not snapped to the sample grid. The driven part starts at rest with the
    rack centred in the gap.

    Returns
    -------
    v1 : ndarray
        Driven-part velocity [m/s] (the generator speed times ``r / k_h``).
    g : ndarray
        Contact force per unit ``m_1`` [m/s^2].
    """
    tt, dt = _resampled(t)
    if dt is None:
        xx, vv = x, v
    else:
        xx, vv = np.interp(tt, t, x), np.interp(tt, t, v)
    h = float(tt[1] - tt[0])
    w2 = omega_c * omega_c
    cz = 2.0 * zeta * omega_c
    a10, a11 = -w2, -1.0 / tau1 - cz

    def contact_map(hs):
        # exact step with the input w2 (x - sB) + cz v linear over the step
        return foh_map(0.0, 1.0, a10, a11, 0.0, 1.0, hs)

    full = contact_map(h)

    def contact(x1, v1, xa, va, xb_, vb_, sB, m):
        p00, p01, p10, p11, g0, g1, q0, q1 = m
        ua = w2 * (xa - sB) + cz * va
        du = w2 * (xb_ - xa) + cz * (vb_ - va)
        return (p00 * x1 + p01 * v1 + g0 * ua + q0 * du,
                p10 * x1 + p11 * v1 + g1 * ua + q1 * du)

    dec_h = math.exp(-h / tau1)
    cdec_h = tau1 * (1.0 - dec_h)

    def coast(x1, v1, hs):
        dec = math.exp(-hs / tau1)
        return x1 + v1 * tau1 * (1.0 - dec), v1 * dec

    F00, F01, F10, F11, G0, G1, Q0, Q1 = full
    xl = xx.tolist()
    vl = vv.tolist()
    n = len(tt)
    x1 = xl[0]
    v1 = 0.0
    vo = [0.0] * n
    go = [0.0] * n
    for k in range(1, n):
        xa, xb, va, vb = xl[k - 1], xl[k], vl[k - 1], vl[k]
        rel0 = xa - x1
        if rel0 > B or rel0 < -B:  # in contact at the start of the step
            sB = B if rel0 > B else -B
            ua = w2 * (xa - sB) + cz * va  # (inlined full-step contact: the hot path)
            du = w2 * (xb - xa) + cz * (vb - va)
            x1n = F00 * x1 + F01 * v1 + G0 * ua + Q0 * du
            v1n = F10 * x1 + F11 * v1 + G1 * ua + Q1 * du
            d0 = rel0 - sB
            d1 = xb - x1n - sB
            if d0 * d1 < 0.0:  # contact ends within the step: split it
                f = d0 / (d0 - d1)
                hs = f * h
                xm, vm = xa + f * (xb - xa), va + f * (vb - va)
                x1n, v1n = contact(x1, v1, xa, va, xm, vm, sB, contact_map(hs))
                x1n, v1n = coast(x1n, v1n, h - hs)
        else:
            x1n, v1n = x1 + v1 * cdec_h, v1 * dec_h
            rel1 = xb - x1n
            if rel1 > B or rel1 < -B:  # contact starts within the step
                sB = B if rel1 > B else -B
                d0 = rel0 - sB
                d1 = rel1 - sB
                f = d0 / (d0 - d1) if d0 != d1 else 0.0
                hs = f * h
                x1n, v1n = coast(x1, v1, hs)
                xs0, vs0 = xa + f * (xb - xa), va + f * (vb - va)
                x1n, v1n = contact(x1n, v1n, xs0, vs0, xb, vb, sB, contact_map(h - hs))
        x1, v1 = x1n, v1n
        vo[k] = v1
        rel = xb - x1
        if rel > B:
            go[k] = w2 * (rel - B) + cz * (vb - v1)
        elif rel < -B:
            go[k] = w2 * (rel + B) + cz * (vb - v1)
    vo = np.asarray(vo)
    go = np.asarray(go)
    if dt is not None:
        vo = np.interp(t, tt, vo)
        go = np.interp(t, tt, go)
    return vo, go


# --------------------------------------------------------------------------
# the composable model
# --------------------------------------------------------------------------

class Context:
    """Scales of the data that set search ranges and initial values.

    Attributes
    ----------
    f_dom : float
        Dominant motion frequency [Hz].
    v_rms, x_amp, a_rms, F_rms : float
        RMS velocity [m/s], displacement half range [m], RMS acceleration,
        RMS force [N] (1 when no force).
    base : dict
        Fitted baseline parameters (``tau_s``, ``m_eq``, ...), once known.
    meta : dict
        Known parameters (sidecar and overrides).
    """

    def __init__(self, records, meta):
        durations = [r.t[r.cycle_starts[-1]] - r.t[r.cycle_starts[0]] for r in records]
        ncyc = sum(r.n_cycles for r in records)
        self.f_dom = ncyc / max(sum(durations), 1e-12)
        v = np.concatenate([r.v for r in records])
        x = np.concatenate([r.xs for r in records])
        a = np.concatenate([r.a for r in records])
        self.v_rms = float(np.sqrt(np.mean(v ** 2))) or 1.0
        self.v_max = float(np.percentile(np.abs(v), 99.5)) or 1.0
        self.x_amp = float(0.5 * np.ptp(np.percentile(x, [1, 99]))) or 1.0
        self.a_rms = float(np.sqrt(np.mean(a ** 2))) or 1.0
        f = [r.force for r in records if r.force is not None]
        self.F_rms = float(np.sqrt(np.mean(np.concatenate(f) ** 2))) if f else 1.0
        self.dt = float(np.median(np.concatenate([np.diff(r.t) for r in records])))
        self.v_eps = V_EPS_FRACTION * self.v_rms
        self.base = {}
        self.meta = dict(meta)


class Param:
    """A nonlinear parameter: name, search bounds, log scale, initial value.

    Parameters with the same ``group`` are searched on a joint grid (they
    trade off against each other, e.g. the backlash gap and the coast time
    of the driven part).
    """

    def __init__(self, name, lo, hi, init=None, log=True, group=None):
        self.name, self.lo, self.hi, self.log = name, float(lo), float(hi), log
        self.group = group
        self.init = float(init) if init is not None else (
            math.sqrt(lo * hi) if log and lo > 0 else 0.5 * (lo + hi))


class Column:
    """A regressor: coefficient name, values, bounds of the coefficient, role."""

    __slots__ = ("name", "values", "lo", "hi", "role")

    def __init__(self, name, values, lo=-np.inf, hi=np.inf, role=""):
        self.name, self.values, self.lo, self.hi, self.role = name, values, lo, hi, role


class Model:
    """Baseline of ``variant`` plus ``effects``, separable in ``theta``/``beta``.

    Parameters
    ----------
    variant : str
        One of the variants of :mod:`shockfmu.identify.data`.
    effects : sequence of str
        Effects of the vocabulary, each applicable to the variant.
    ctx : Context
        Scales of the data.
    """

    def __init__(self, variant, effects, ctx):
        self.variant = variant
        self.effects = tuple(effects)
        self.ctx = ctx
        bad = [e for e in self.effects if e not in APPLICABLE[variant]]
        if bad:
            raise ValueError(f"effects {bad} do not apply to variant {variant!r}")

    # ---- nonlinear parameters --------------------------------------------
    def params(self):
        """Nonlinear parameters with their search ranges."""
        c = self.ctx
        T = 1.0 / c.f_dom
        out = []
        mmr = is_mmr(self.variant)
        e = self.effects
        clutch = mmr and ("clutch_engagement_lag" in e or "compliance" in e)
        if mmr and not clutch:
            out.append(Param("tau_s", 0.01 * T, 100.0 * T, c.base.get("tau_s", 0.3 * T)))
        if "stribeck_friction" in e:
            out.append(Param("v_s", 0.05 * c.v_rms, 1.5 * c.v_rms, 0.2 * c.v_rms))
        if "hysteresis" in e:
            out.append(Param("x_hyst", 1e-3 * c.x_amp, 1.0 * c.x_amp, 0.05 * c.x_amp))
        if "inductance" in e:
            out.append(Param("tau_L", 1e-3 * T, 0.3 * T, 0.02 * T))
        if "compliance" in e and not mmr:
            cb = c.base.get("C_eq", c.base.get("c", 1.0))
            out.append(Param("K_b", cb * 2 * math.pi * c.f_dom * 0.3,
                             cb * 2 * math.pi * c.f_dom * 300.0,
                             cb * 2 * math.pi * c.f_dom * 10.0))
        if "sensor_delay" in e:
            out.append(Param("t_delay", 0.0, 0.15 * T, 0.01 * T, log=False))
        if "backlash" in e:
            m = c.base.get("m_eq", 1.0)
            cc = c.base.get("C_eq", 1.0)
            tau1 = max(m / cc, 1e-4 * T) if cc > 0 and m > 0 else 0.1 * T
            out.append(Param("B", 3e-3 * c.x_amp, 0.3 * c.x_amp, 0.02 * c.x_amp, group="gap"))
            out.append(Param("tau_1", max(3e-3 * T, 2 * c.dt), 1.0 * T, tau1, group="gap"))
            fmax = 0.2 / c.dt
            out.append(Param("f_contact", min(10.0 * c.f_dom, fmax / 4), fmax,
                             min(40.0 * c.f_dom, fmax / 2)))
        if clutch:
            out.append(Param("tau_s", 0.01 * T, 100.0 * T, c.base.get("tau_s", 0.3 * T),
                             group="clutch"))
        if "clutch_engagement_lag" in e:
            out.append(Param("d_clutch", 1e-3 * c.x_amp, 0.5 * c.x_amp, 0.02 * c.x_amp,
                             group="clutch"))
            fmax = 0.2 / c.dt
            out.append(Param("f_clutch", min(3.0 * c.f_dom, fmax / 4), fmax,
                             min(20.0 * c.f_dom, fmax / 2), group="clutch"))
        if clutch and "clutch_engagement_lag" not in e:  # compliant clutch, no dead travel
            fmax = 0.2 / c.dt
            out.append(Param("f_clutch", min(3.0 * c.f_dom, fmax / 4), fmax,
                             min(20.0 * c.f_dom, fmax / 2), group="clutch"))
        return out

    def search_smoothing(self):
        """Low-pass time constant [s] of the search loss, or ``None``.

        Impacts (backlash, clutch engagement) make the raw loss a needle in
        their timing; seen through a low pass at three times the motion
        frequency it is smooth, and the final coefficients use the raw data.
        """
        if ({"backlash", "clutch_engagement_lag"} & set(self.effects)
                or (is_mmr(self.variant) and "compliance" in self.effects)):
            return 1.0 / (2 * math.pi * 3.0 * self.ctx.f_dom)
        return None

    # ---- regressors --------------------------------------------------------
    def columns(self, rec, th):
        """Force and voltage regressors of one record for nonlinear ``th``.

        Returns
        -------
        dict
            ``{"F": [Column, ...], "V": [Column, ...], "compliance": K_b or None,
            "t_delay": s}``
        """
        c = self.ctx
        e = self.effects
        v, a = rec.v, rec.a
        t = rec.t
        F, V = [], []
        pos = (0.0, np.inf)
        mmr = is_mmr(self.variant)
        vdamp = lowpass(t, v, th["tau_L"]) if "inductance" in e and not mmr else v
        if self.variant == "viscous":
            if "asymmetric_damping" in e:
                F += [Column("c_rebound", np.where(v > 0, vdamp, 0.0), *pos, "damp"),
                      Column("c_jounce", np.where(v < 0, vdamp, 0.0), *pos, "damp")]
            else:
                F.append(Column("c", vdamp, *pos, "damp"))
        elif self.variant == "rack_pinion":
            if "backlash" in e:
                v1, g = backlash_driven(t, rec.xs, v, th["B"], th["tau_1"],
                                        2 * math.pi * th["f_contact"], ZETA_CONTACT)
                F += [Column("m_rack", a, *pos, "mass"), Column("m_1", g, *pos, "")]
                V.append(Column("k_V", v1, role="gain"))
            else:
                F.append(Column("m_eq", a, *pos, "mass"))
                if "asymmetric_damping" in e:
                    F += [Column("c_rebound", np.where(v > 0, vdamp, 0.0), *pos, "damp"),
                          Column("c_jounce", np.where(v < 0, vdamp, 0.0), *pos, "damp")]
                else:
                    F.append(Column("C_eq", vdamp, *pos, "damp"))
                V.append(Column("k_V", vdamp, role="gain"))
        else:  # motion rectifier
            if "clutch_engagement_lag" in e or "compliance" in e:
                w, g = clutch_lag(t, v, th["tau_s"], th.get("d_clutch", 0.0),
                                  2 * math.pi * th["f_clutch"])
                F.append(Column("m_s", g, *pos, ""))
            elif "inductance" in e:
                _, w, eng = flywheel_inductive(t, v, a, th["tau_s"], th["tau_L"])
                F.append(Column("c_g", np.where(eng, th["tau_s"] * a + np.sign(v) * w, 0.0),
                                *pos, ""))
            else:
                w, eng = flywheel_ideal(t, v, th["tau_s"])
                F.append(Column("c_g", np.where(eng, th["tau_s"] * a + v, 0.0), *pos, ""))
            V.append(Column("k_V", w, role="gain"))
        vs = smooth_sign(v, c.v_eps)
        if "inertia" in e:
            F.append(Column("m_rack", a, *pos, "mass"))
        if "viscous_friction" in e:
            F.append(Column("k_v", v, *pos, "damp"))
        if "coulomb_friction" in e:
            F.append(Column("F_c", vs, *pos))
        if "stribeck_friction" in e:
            F += [Column("F_c", vs, *pos),
                  Column("dF_s", vs * np.exp(-(np.abs(v) / th["v_s"]) ** 2), *pos)]
        if "hysteresis" in e:
            F.append(Column("F_hyst", dahl_state(rec.xs, th["x_hyst"]), *pos))
        if "force_offset" in e:
            F.append(Column("F_offset", np.ones_like(t)))
        return {"F": F, "V": V,
                "compliance": th.get("K_b") if "compliance" in e and not mmr else None,
                "t_delay": th.get("t_delay", 0.0)}

    # ---- physical parameters --------------------------------------------------
    def physical(self, th, beta):
        """Named parameters (physics-core names where there is one).

        Parameters
        ----------
        th : dict
            Nonlinear parameters.
        beta : dict
            Linear coefficients.
        """
        p = {}
        p.update({k: float(v) for k, v in beta.items()})
        e = self.effects
        meta = self.ctx.meta
        R_tot = None
        if meta.get("R_internal") is not None and meta.get("R_external") is not None:
            R_tot = float(meta["R_internal"]) + float(meta["R_external"])
        if is_mmr(self.variant):
            tau = th["tau_s"]
            if "clutch_engagement_lag" in e or "compliance" in e:
                m_s = beta.get("m_s", 0.0)
                wc = 2 * math.pi * th["f_clutch"]
                p["c_g"] = m_s / tau
                p["d_clutch"] = th.get("d_clutch", 0.0)
                p["K_c"] = m_s * wc * wc
                p["C_c"] = 2 * ZETA_CLUTCH * wc * m_s
            else:
                p["m_s"] = beta.get("c_g", 0.0) * tau
            p["tau_s"] = tau
        if "stribeck_friction" in e:
            p["F_s"] = p.pop("dF_s", 0.0) + p.get("F_c", 0.0)
            p["v_s"] = th["v_s"]
        if "hysteresis" in e:
            p["x_hyst"] = th["x_hyst"]
        if "inductance" in e:
            p["tau_L"] = th["tau_L"]
            if R_tot is not None:
                p["L"] = th["tau_L"] * R_tot
        if "compliance" in e and not is_mmr(self.variant):
            p["K_b"] = th["K_b"]
        if "sensor_delay" in e:
            p["t_delay"] = th["t_delay"]
        if "backlash" in e:
            m1 = beta.get("m_1", 0.0)
            wc = 2 * math.pi * th["f_contact"]
            p["B"] = th["B"]
            p["c_1"] = m1 / th["tau_1"]
            p["K_b"] = m1 * wc * wc
            p["C_b"] = 2 * ZETA_CONTACT * wc * m1
            p["m_eq"] = m1 + beta.get("m_rack", 0.0)
        if "asymmetric_damping" in e:
            gen = generator_constant(meta)
            if gen is not None and meta.get("R_internal") is not None:
                k_v = float(meta.get("k_v", 0.0))
                for side in ("rebound", "jounce"):
                    cs = p.get(f"c_{side}", 0.0) - k_v
                    if cs > 0:
                        p[f"R_{side}"] = gen / cs - float(meta["R_internal"])
        return p


def generator_constant(meta):
    """``k_h^2 k_t k_e / (r^2 eta)`` [N s ohm / m] from known parameters, or ``None``.

    So that ``C = generator_constant / (R_internal + R_external) + k_v``
    (thesis ch. 2.2.5 eq. for ``C_eq``).
    """
    try:
        k_h, k_t, k_e = float(meta["k_h"]), float(meta["k_t"]), float(meta["k_e"])
        r = float(meta["r_pinion"])
        eta = float(meta.get("eta", 1.0))
    except (KeyError, TypeError, ValueError):
        return None
    return k_h * k_h * k_t * k_e / (r * r * eta)
