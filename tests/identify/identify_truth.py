"""Truth models for the identify tests: an implementation independent of
``shockfmu.identify.models``.

Every absorber is integrated with :func:`scipy.integrate.solve_ivp` at
fine tolerance from its differential equations (thesis ch. 2.2 for the
rack-pinion absorber, ch. 4.3 for the motion rectifier); clutches and
backlash use smooth stiff formulations (softplus dead zones, a stiff
one-way viscous coupling for the ideal clutch). The prescribed motion is a
two-tone displacement with analytic velocity and acceleration. Seeded
Gaussian noise is added to displacement, force and voltage.
"""

import math
import os

import numpy as np
from scipy.integrate import solve_ivp

# Thesis Table 2.1 (rack-pinion absorber of ch. 2); m_1 from m_eq ~ 253 kg
# (K_eq = -624.12 N/m at 0.25 Hz: m_eq = 624.12 / (2 pi 0.25)^2 = 252.9 kg).
TABLE_2_1 = dict(m_rack=3.0, k_e=0.07, k_t=0.055, L=1.5e-3, R_internal=0.8, k_h=9.0,
                 r_pinion=0.0075, R_external=1.0, eta=0.85)
M_EQ_THESIS = 624.12 / (2 * math.pi * 0.25) ** 2
M1_THESIS = M_EQ_THESIS - TABLE_2_1["m_rack"]


def gen_constant(p):
    """k_h^2 k_t k_e / (r^2 eta) [N s ohm / m] (thesis ch. 2.2.5)."""
    return p["k_h"] ** 2 * p["k_t"] * p["k_e"] / (p["r_pinion"] ** 2 * p["eta"])


class Motion:
    """Two-tone motion from rest: ``x = r(t) (A1 sin(w1 t) + A2 sin(w2 t + phi))``.

    ``r`` is a quintic smoothstep from 0 to 1 over ``t_ramp`` seconds, so the
    absorber starts at rest (every state consistent). Derivatives are exact.
    """

    def __init__(self, f1, A1, f2=None, A2=0.0, phi=1.0, t_ramp=None):
        self.w1, self.A1 = 2 * math.pi * f1, A1
        self.w2, self.A2 = 2 * math.pi * (f2 or 2.7 * f1), A2
        self.phi = phi
        self.t_ramp = 0.5 / f1 if t_ramp is None else t_ramp

    def _r(self, t):
        tau = np.clip(np.asarray(t, float) / self.t_ramp, 0.0, 1.0)
        T = self.t_ramp
        r = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
        r1 = 30 * tau ** 2 * (1 - tau) ** 2 / T
        r2 = 60 * tau * (1 - tau) * (1 - 2 * tau) / T ** 2
        return r, r1, r2

    def _s(self, t):
        w1, w2, A1, A2, ph = self.w1, self.w2, self.A1, self.A2, self.phi
        s0 = A1 * np.sin(w1 * t) + A2 * np.sin(w2 * t + ph)
        s1 = A1 * w1 * np.cos(w1 * t) + A2 * w2 * np.cos(w2 * t + ph)
        s2 = -(A1 * w1 ** 2 * np.sin(w1 * t) + A2 * w2 ** 2 * np.sin(w2 * t + ph))
        return s0, s1, s2

    def x(self, t):
        r, _, _ = self._r(t)
        return r * self._s(t)[0]

    def xv(self, s):
        """Displacement and velocity at one time ``s`` as plain floats (ODE speed)."""
        if s < self.t_ramp:
            return float(self.x(s)), float(self.v(s))
        w1, w2, A1, A2, ph = self.w1, self.w2, self.A1, self.A2, self.phi
        return (A1 * math.sin(w1 * s) + A2 * math.sin(w2 * s + ph),
                A1 * w1 * math.cos(w1 * s) + A2 * w2 * math.cos(w2 * s + ph))

    def v(self, t):
        r, r1, _ = self._r(t)
        s0, s1, _ = self._s(t)
        return r1 * s0 + r * s1

    def a(self, t):
        r, r1, r2 = self._r(t)
        s0, s1, s2 = self._s(t)
        return r2 * s0 + 2 * r1 * s1 + r * s2


class Tones(Motion):
    """Sum of tones from rest: ``x = r(t) sum_j A_j sin(w_j t + phi_j)``.

    A multisine (a few tones) or band-limited random motion (many tones of
    seeded random phase, equal amplitude, between ``f_lo`` and ``f_hi``).
    """

    def __init__(self, freqs, amps, phases, t_ramp):
        self.f = np.asarray(freqs, float)
        self.w = 2 * math.pi * self.f
        self.A = np.asarray(amps, float)
        self.ph = np.asarray(phases, float)
        self.t_ramp = t_ramp
        self.A1, self.w1 = float(self.A[0]), float(self.w[0])

    @classmethod
    def multisine(cls, f1, amplitude, n=3, ratio=2.3, seed=0):
        rng = np.random.default_rng(seed)
        f = f1 * ratio ** np.arange(n)
        A = amplitude * (f1 / f) ** 1.5 / np.sum((f1 / f) ** 1.5)
        return cls(f, A, rng.uniform(0, 2 * math.pi, n), 0.5 / f1)

    @classmethod
    def random(cls, f_lo, f_hi, amplitude, n=25, seed=0):
        rng = np.random.default_rng(seed)
        f = np.linspace(f_lo, f_hi, n)
        A = np.full(n, amplitude * math.sqrt(2.0 / n) / 3.0)  # RMS amplitude / 3
        return cls(f, A, rng.uniform(0, 2 * math.pi, n), 1.0 / f_lo)

    def _s(self, t):
        t = np.asarray(t, float)
        arg = np.multiply.outer(t, self.w) + self.ph
        s0 = np.sin(arg) @ self.A
        s1 = np.cos(arg) @ (self.A * self.w)
        s2 = -(np.sin(arg) @ (self.A * self.w ** 2))
        return s0, s1, s2

    def xv(self, s):
        if s < self.t_ramp:
            return float(self.x(s)), float(self.v(s))
        arg = self.w * s + self.ph
        return float(np.sin(arg) @ self.A), float(np.cos(arg) @ (self.A * self.w))


def _sign(v):
    return np.sign(v)


def housing(t, mo, p, z=None):
    """Force of the housing terms (friction, offset, rack inertia, Dahl) [N]."""
    v = mo.v(t)
    F = p.get("m_rack_extra", 0.0) * mo.a(t) + p.get("k_v", 0.0) * v
    F_c, F_s = p.get("F_c", 0.0), p.get("F_s", 0.0)
    if F_c or F_s:
        f = F_c
        if F_s > F_c:
            f = F_c + (F_s - F_c) * np.exp(-(np.abs(v) / p["v_s"]) ** 2)
        F = F + f * _sign(v)
    if z is not None:
        F = F + p["F_hyst"] * z
    return F + p.get("F_offset", 0.0)


def _dahl_rhs(t, z, mo, x_hyst):
    v = mo.v(t)
    return (v / x_hyst) * (1.0 - z * np.sign(v))


def _integrate(rhs, y0, T, t_eval, max_step, method="LSODA", rtol=1e-8, atol=1e-10):
    sol = solve_ivp(rhs, (0.0, T), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                    max_step=max_step)
    assert sol.success, sol.message
    return sol.y


def softplus(u, eps):
    return eps * np.logaddexp(0.0, u / eps)


def rack_pinion(t, mo, p):
    """Force [N] and voltage [V] of the thesis ch. 2 rack-pinion absorber.

    ``p`` holds Table 2.1 constants, ``m_1`` (driven mass), ``k_v``,
    and any of: ``L`` (inductance, else 0), ``R_rebound``/``R_jounce``,
    ``B``/``K_b``/``C_b`` (backlash), ``K_series`` (compliance), housing
    terms, ``F_hyst``/``x_hyst``, ``t_delay``.
    """
    G = gen_constant(p)
    Ri = p["R_internal"]
    m1 = p["m_1"]
    m2 = p["m_rack"]
    T = t[-1]
    td = p.pop("t_delay", 0.0) if "t_delay" in p else 0.0
    if td:  # the sensors see the absorber as it was td ago
        F, V = rack_pinion(t, mo, p)
        return np.interp(t - td, t, F), np.interp(t - td, t, V)
    te = t
    z = None
    if p.get("F_hyst"):
        z = _integrate(lambda s, y: _dahl_rhs(s, y, mo, p["x_hyst"]), [0.0], T,
                       te, max_step=2e-3)[0]
        z = np.where(te >= 0, z, 0.0)
    if "B" in p:  # backlash: driven part x1, v1 behind a gap 2B (thesis ch. 2.2.3)
        Re = p["R_external"]
        c1 = G / (Ri + Re) + p.get("k_v_driven", 0.0)
        B, K, Cb = p["B"], p["K_b"], p["C_b"]
        xv = mo.xv

        def rhs(s, y):
            x1, v1 = y
            xs, vs = xv(s)
            rel = xs - x1
            if rel > B:
                Fi = K * (rel - B) + Cb * (vs - v1)
            elif rel < -B:
                Fi = K * (rel + B) + Cb * (vs - v1)
            else:
                Fi = 0.0
            return [v1, (Fi - c1 * v1) / m1]
        y = _integrate(rhs, [0.0, 0.0], T, te, max_step=p.get("max_step", 2.5e-4), method="RK45",
                       rtol=1e-7)
        x1, v1 = y
        s = te
        rel = mo.x(s) - x1
        relv = mo.v(s) - v1
        d = np.where(rel > B, rel - B, np.where(rel < -B, rel + B, 0.0))
        Fi = K * d + Cb * relv * (np.abs(rel) > B)
        F = m2 * mo.a(s) + Fi + housing(s, mo, {k: p[k] for k in p if k != "m_rack"}, z)
        V = Re * p["k_e"] * p["k_h"] / p["r_pinion"] * v1 / (Ri + Re)
        return F, V
    if "K_series" in p:  # compliance: a spring between the rig and the absorber
        K = p["K_series"]
        C = G / (Ri + p["R_external"]) + p.get("k_v", 0.0)
        M = m1 + m2

        def rhs(s, y):
            yy, yd = y
            return [yd, (K * (mo.x(s) - yy) - C * yd) / M]
        y = _integrate(rhs, [0.0, 0.0], T, te, max_step=1e-3)
        s = te
        F = K * (mo.x(s) - y[0]) + p.get("F_offset", 0.0)
        V = p["R_external"] * p["k_e"] * p["k_h"] / p["r_pinion"] * y[1] / (Ri + p["R_external"])
        return F, V
    s = te
    v = mo.v(s)
    Re = np.where(v > 0, p.get("R_rebound", p["R_external"]),
                  p.get("R_jounce", p["R_external"])) if "R_rebound" in p else p["R_external"]
    emf_per_v = p["k_e"] * p["k_h"] / p["r_pinion"]  # back-EMF per rack speed [V s/m]
    if p.get("L", 0.0) > 0.0:  # generator current with inductance
        L = p["L"]
        Rt = Ri + p["R_external"]
        i = _integrate(lambda q, y: [(emf_per_v * mo.v(q) - Rt * y[0]) / L],
                       [emf_per_v * mo.v(0.0) / Rt], T, s, max_step=1e-3)[0]
    else:
        i = emf_per_v * v / (Ri + Re)
    F_gen = p["k_h"] * p["k_t"] / (p["r_pinion"] * p["eta"]) * i
    F = (m1 + m2) * mo.a(s) + F_gen + housing(s, mo, {k: p[k] for k in p if k != "m_rack"}, z)
    V = Re * i
    return F, V


def mmr(t, mo, p):
    """Force [N] and voltage [V] of the ch. 4 motion rectifier (flywheel m_s, c_g).

    Ideal clutches: a stiff one-way viscous coupling ``k_cl max(|v| - w, 0)``
    drives the flywheel. With ``K_c`` (and optionally ``d_clutch``, else 0: a
    compliant clutch without dead travel): an engagement travel ``e`` (reset
    while the flywheel overruns) loads a clutch spring ``K_c (e - d_clutch)^+``
    beyond the dead travel. With ``L`` (coil inductance [H], on
    ``R_internal + R_external``): the generator current ``i`` (in rack-speed
    units, ``c_g i`` is its force) lags the flywheel speed,
    ``(L / R_tot) di/dt = w - i``, and the voltage follows ``i``.
    """
    m_s, c_g = p["m_s"], p["c_g"]
    T = t[-1]
    td = p.pop("t_delay", 0.0) if "t_delay" in p else 0.0
    if td:
        F, V = mmr(t, mo, p)
        return np.interp(t - td, t, F), np.interp(t - td, t, V)
    s = t
    z = None
    if p.get("F_hyst"):
        z = _integrate(lambda q, y: _dahl_rhs(q, y, mo, p["x_hyst"]), [0.0], T, s,
                       max_step=2e-3)[0]
    if "K_c" in p:
        d, Kc = p.get("d_clutch", 0.0), p["K_c"]
        Cc = 2 * 0.05 * math.sqrt(Kc * m_s)

        xv = mo.xv

        def rhs(q, y):
            w, e = y
            u = abs(xv(q)[1])
            de = u - w
            if e <= 0.0 and de < 0.0:
                de = 0.0  # the clutch overruns freely; no negative engagement travel
            Ft = 0.0
            if e > d:
                Ft = max(Kc * (e - d) + Cc * de, 0.0)
            return [(Ft - c_g * w) / m_s, de]
        y = _integrate(rhs, [0.0, 0.0], T, s, max_step=2e-4, method="RK45", rtol=1e-7)
        w, e = y
        u = np.abs(mo.v(s))
        de = np.where((e <= 0) & (u < w), 0.0, u - w)
        Ft = np.maximum(Kc * np.maximum(e - d, 0.0) + np.where(e > d, Cc * de, 0.0), 0.0)
        i = w
    elif p.get("L", 0.0) > 0.0:
        tau_L = p["L"] / (p["R_internal"] + p["R_external"])
        k_cl = 200.0 * m_s / 0.01

        def rhs(q, y):
            w, i = y
            Ft = k_cl * max(abs(mo.v(q)) - w, 0.0)
            return [(Ft - c_g * i) / m_s, (w - i) / tau_L]
        w, i = _integrate(rhs, [0.0, 0.0], T, s, max_step=5e-4, method="LSODA")
        Ft = k_cl * np.maximum(np.abs(mo.v(s)) - w, 0.0)
    else:
        k_cl = 200.0 * m_s / 0.01  # stiff coupling: slip time constant 50 us

        def rhs(q, y):
            Ft = k_cl * max(abs(mo.v(q)) - y[0], 0.0)
            return [(Ft - c_g * y[0]) / m_s]
        w = _integrate(rhs, [0.0], T, s, max_step=5e-4, method="LSODA")[0]
        Ft = k_cl * np.maximum(np.abs(mo.v(s)) - w, 0.0)
        i = w
    F = np.sign(mo.v(s)) * Ft + housing(s, mo, {k: p[k] for k in p if k != "m_rack"}, z)
    V = p["k_V"] * i
    return F, V


def write_case(folder, name, t, mo, F, V, seed, noise_x=2e-6, noise_F=0.005, noise_V=0.005,
               meta=None, velocity=False):
    """Write ``name.csv`` (+ sidecar) with seeded sensor noise; return the CSV path."""
    import json

    rng = np.random.default_rng(seed)
    x = mo.x(t) + rng.normal(0.0, noise_x, len(t))
    cols = {"time": t, "displacement": x}
    if velocity:
        cols["velocity"] = mo.v(t) + rng.normal(0.0, noise_x * 50, len(t))
    if F is not None:
        cols["force"] = F + rng.normal(0.0, noise_F * np.sqrt(np.mean(F ** 2)), len(t))
    if V is not None:
        cols["voltage"] = V + rng.normal(0.0, noise_V * np.sqrt(np.mean(V ** 2)), len(t))
    path = os.path.join(folder, name + ".csv")
    keys = list(cols)
    arr = np.column_stack([cols[k] for k in keys])
    np.savetxt(path, arr, delimiter=",", header=",".join(keys), comments="", fmt="%.10g")
    if meta:
        with open(os.path.join(folder, name + ".json"), "w") as fh:
            json.dump(meta, fh)
    return path
