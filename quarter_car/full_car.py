"""Seven-degree-of-freedom full car: heave, pitch, roll and four wheels (standard library only).

Symbols
-------
m_s, I_pitch, I_roll : sprung mass [kg], pitch and roll inertia about the CG [kg m^2]
a, b : CG to front / rear axle [m]; track_f, track_r : track widths [m]
z_c, theta, phi : heave of the CG [m], pitch (nose up positive) [rad], roll
    (left side up positive) [rad], small angles, from static equilibrium
corners ``fl, fr, rl, rr`` at ``(d, e) = (a, +track_f/2), (a, -track_f/2),
    (-b, +track_r/2), (-b, -track_r/2)``; body point ``z_c + d theta + e phi``
x_i = body point - z_u_i : absorber extension of corner ``i`` [m]
k_s, c_s, m_u per axle; k_arb per axle on ``x_left - x_right`` [N/m]
k_t, c_t : tire stiffness and damping; the tire cannot pull (lift-off per wheel)

Equations
---------
``M ddq = -K q - C dq - sum_i S_i F_i + sum_i e_i T_i`` with the corner
deflection vectors ``S_i`` (``x_i = S_i . q``), ``K = sum k_s S S^T + k_arb
(S_l - S_r)(S_l - S_r)^T``, the absorber forces ``F_i`` (port contract: down
on the body, up on the wheel) and the dynamic tire forces
``T_i = max(-W_i, k_t (z_r_i - z_u_i) + c_t (dz_r_i - dz_u_i))``; ``W_i`` is
the static load of tire ``i`` (sprung share from the CG position plus the
unsprung weight). Integrated exactly between lift-off events, as
:mod:`quarter_car.quarter_car` (:mod:`quarter_car.switched`).

Road inputs
-----------
The unit takes **four road inputs** (height and rate per wheel) and does not
delay anything itself: a rear wheel sees the front wheel's track delayed by
``wheelbase / V`` when its road unit is the same profile (same seed) with
``x_offset = -(a + b)``. Because every road profile is a pure function of
time, this needs no buffer and is exact for any communication step.

Preset ``suv_suburban`` (2002 Chevrolet Suburban, thesis Table 3.2)
-------------------------------------------------------------------
Axle curb loads 2584 lb front, 2230 lb rear (1172.1 kg, 1011.5 kg);
wheelbase 130 in = 3.302 m (manufacturer's data of the 1500 model). Assumed:
unsprung 55 kg per front corner (independent torsion-bar front) and 75 kg
per rear corner (solid axle), so ``m_s = 1923.6 kg`` with the CG at
``a = 1.479 m``; ``I_pitch = m_s a b`` (dynamic index 1), ``I_roll = 1000 kg
m^2`` (radius of gyration 0.72 m); tracks 1.70 m; body frequencies 1.2 Hz
front, 1.4 Hz rear (``k_s = 30.19 kN/m``, ``33.33 kN/m`` at the wheel); tires
280 kN/m; no anti-roll bars, no internal dampers (the absorbers damp). The
rear corner equals the ``suv_suburban_rear`` quarter car.
"""

import math

from shockfmu.errors import ParameterError
from operator import itemgetter

from shockfmu.physics.constants import G_N, INCH, LB
from shockfmu.physics.unit import PortedUnit, Var, check_inputs, check_parameters, expect_order

from quarter_car.switched import ContactSystem, WorkLimitError

CORNERS = ("fl", "fr", "rl", "rr")


def static_tire_loads(m_s, a, b, m_u_f, m_u_r):
    """Static load of each tire [N], in :data:`CORNERS` order.

    Half the sprung weight's axle share (front ``b / (a + b)``, rear
    ``a / (a + b)``) plus the corner's unsprung weight.

    Parameters
    ----------
    m_s : float
        Sprung mass of the whole car [kg].
    a, b : float
        Distances of the centre of gravity from the front and the rear axle [m].
    m_u_f, m_u_r : float
        Unsprung mass of one front and one rear corner [kg].

    Returns
    -------
    list of float
        Static load of each tire [N].

    Examples
    --------
    >>> [round(w, 3) for w in static_tire_loads(1000.0, 1.0, 1.0, 50.0, 50.0)]
    [2941.995, 2941.995, 2941.995, 2941.995]
    """
    L = a + b
    sprung = (b / L, b / L, a / L, a / L)
    mu = (m_u_f, m_u_f, m_u_r, m_u_r)
    return [(0.5 * m_s * sprung[i] + mu[i]) * G_N for i in range(4)]


def _suburban():
    L = 130.0 * INCH
    m_u_f, m_u_r = 55.0, 75.0
    front = 2584.0 * LB - 2.0 * m_u_f  # sprung share of the front axle [kg]
    rear = 2230.0 * LB - 2.0 * m_u_r
    m_s = front + rear
    a = L * rear / m_s
    b = L - a
    return {
        "m_s": m_s,
        "I_pitch": m_s * a * b,
        "I_roll": 1000.0,
        "a": a,
        "b": b,
        "track_f": 1.70,
        "track_r": 1.70,
        "m_u_f": m_u_f,
        "m_u_r": m_u_r,
        "k_s_f": 0.5 * front * (2.0 * math.pi * 1.2) ** 2,
        "k_s_r": 0.5 * rear * (2.0 * math.pi * 1.4) ** 2,
        "c_s_f": 0.0,
        "c_s_r": 0.0,
        "k_arb_f": 0.0,
        "k_arb_r": 0.0,
        "k_t": 280.0e3,
        "c_t": 0.0,
    }


PRESETS = {"suv_suburban": _suburban()}
_D = PRESETS["suv_suburban"]


class FullCar(PortedUnit):
    """Full-car vehicle unit with four absorber ports; see :mod:`shockfmu.physics.unit`.

    Parameters
    ----------
    m_s, I_pitch, I_roll : float
        Sprung mass [kg] and inertias about the CG [kg m^2].
    a, b : float
        CG to front and rear axle [m].
    track_f, track_r : float
        Track widths [m].
    m_u_f, m_u_r : float
        Unsprung mass per corner, front and rear [kg].
    k_s_f, k_s_r, c_s_f, c_s_r : float
        Spring rates [N/m] and internal dampers [N s/m] per corner.
    k_arb_f, k_arb_r : float
        Anti-roll bar rates on the left-right deflection difference [N/m].
    k_t, c_t : float
        Tire stiffness [N/m] and damping [N s/m].
    h_max : float
        Longest internal substep [s].

    Examples
    --------
    >>> car = FullCar()
    >>> car.inputs[car.IN.F_fl] = 500.0
    >>> car.step(0.0, 1e-3) is None
    True
    >>> car.outputs[car.OUT.roll] < 0.0   # pushed down at the left front
    True
    """

    NAME = "full_car"
    DESCRIPTION = "Seven-degree-of-freedom full car (heave, pitch, roll, four wheels) with lift-off"
    PARAMETERS = (
        Var("m_s", "kg", "Sprung mass", _D["m_s"], min=0.0, strict_min=True),
        Var("I_pitch", "kg.m2", "Pitch inertia of the sprung mass about its CG", _D["I_pitch"],
            min=0.0, strict_min=True),
        Var("I_roll", "kg.m2", "Roll inertia of the sprung mass about its CG", _D["I_roll"],
            min=0.0, strict_min=True),
        Var("a", "m", "Distance from the CG to the front axle", _D["a"], min=0.0, strict_min=True),
        Var("b", "m", "Distance from the CG to the rear axle", _D["b"], min=0.0, strict_min=True),
        Var("track_f", "m", "Front track width", _D["track_f"], min=0.0, strict_min=True),
        Var("track_r", "m", "Rear track width", _D["track_r"], min=0.0, strict_min=True),
        Var("m_u_f", "kg", "Unsprung mass of a front corner", _D["m_u_f"],
            min=0.0, strict_min=True),
        Var("m_u_r", "kg", "Unsprung mass of a rear corner", _D["m_u_r"],
            min=0.0, strict_min=True),
        Var("k_s_f", "N/m", "Front spring rate at the wheel", _D["k_s_f"], min=0.0),
        Var("k_s_r", "N/m", "Rear spring rate at the wheel", _D["k_s_r"], min=0.0),
        Var("c_s_f", "N.s/m", "Front internal damper (0: the absorber units damp)", 0.0, min=0.0),
        Var("c_s_r", "N.s/m", "Rear internal damper (0: the absorber units damp)", 0.0, min=0.0),
        Var("k_arb_f", "N/m", "Front anti-roll bar rate on x_fl - x_fr", 0.0, min=0.0),
        Var("k_arb_r", "N/m", "Rear anti-roll bar rate on x_rl - x_rr", 0.0, min=0.0),
        Var("k_t", "N/m", "Tire vertical stiffness", _D["k_t"], min=0.0, strict_min=True),
        Var("c_t", "N.s/m", "Tire vertical damping", 0.0, min=0.0),
        Var("h_max", "s", "Longest internal substep (longer communication steps are split)",
            1.0e-3, min=0.0, strict_min=True),
    )
    INPUTS = tuple(
        Var(f"F_{c}", "N", f"Absorber force at {c}: down on the body, up on the wheel", 0.0)
        for c in CORNERS
    ) + tuple(
        var for c in CORNERS for var in (
            Var(f"z_r_{c}", "m", f"Road height under the {c} tire", 0.0),
            Var(f"dz_r_{c}", "m/s", f"Rate of the road height under the {c} tire", 0.0,
                derivative_of=f"z_r_{c}"),
        )
    )
    OUTPUTS = (
        tuple(Var(f"x_{c}", "m", f"Absorber extension from static at {c}") for c in CORNERS)
        + tuple(Var(f"v_{c}", "m/s", f"Rate of extension of the absorber at {c}")
                for c in CORNERS)
        + tuple(Var(f"F_tire_dyn_{c}", "N", f"Dynamic tire force at {c} (>= -static load)",
                    depends_on=(f"z_r_{c}", f"dz_r_{c}")) for c in CORNERS)
        + (
            Var("heave", "m", "Vertical displacement of the sprung CG from static"),
            Var("pitch", "rad", "Pitch angle of the body, nose up positive"),
            Var("roll", "rad", "Roll angle of the body, left side up positive"),
            Var("a_heave", "m/s2", "Vertical acceleration of the sprung CG",
                depends_on=tuple(f"F_{c}" for c in CORNERS)),
        )
    )

    def __init__(self, **params):
        self.p = p = check_parameters(self.PARAMETERS, params)
        d = (p["a"], p["a"], -p["b"], -p["b"])
        e = (0.5 * p["track_f"], -0.5 * p["track_f"], 0.5 * p["track_r"], -0.5 * p["track_r"])
        S = []
        for i in range(4):
            s = [1.0, d[i], e[i], 0.0, 0.0, 0.0, 0.0]
            s[3 + i] = -1.0
            S.append(tuple(s))
        self.S = S
        ks = (p["k_s_f"], p["k_s_f"], p["k_s_r"], p["k_s_r"])
        cs = (p["c_s_f"], p["c_s_f"], p["c_s_r"], p["c_s_r"])
        mu = (p["m_u_f"], p["m_u_f"], p["m_u_r"], p["m_u_r"])
        self.ks, self.cs = ks, cs
        self._d, self._e = d, e
        self._kt = (p["k_t"], p["c_t"])
        self._inv_ms = 1.0 / p["m_s"]
        springs = [(ks[i], S[i]) for i in range(4)]
        springs.append((p["k_arb_f"], tuple(x - y for x, y in zip(S[0], S[1]))))
        springs.append((p["k_arb_r"], tuple(x - y for x, y in zip(S[2], S[3]))))
        dampers = [(cs[i], S[i]) for i in range(4)]
        self.W = static_tire_loads(p["m_s"], p["a"], p["b"], p["m_u_f"], p["m_u_r"])
        tires = [(3 + i, p["k_t"], p["c_t"], self.W[i]) for i in range(4)]
        try:
            self.sys = ContactSystem(
                masses=(p["m_s"], p["I_pitch"], p["I_roll"]) + mu,
                springs=springs, dampers=dampers, absorbers=S, tires=tires, h_max=p["h_max"])
        except WorkLimitError as exc:
            raise ParameterError(str(exc)) from None
        self._h_prev = None
        self.input_index = {v.name: k for k, v in enumerate(self.INPUTS)}
        self.output_index = {v.name: k for k, v in enumerate(self.OUTPUTS)}
        self.inputs = [v.start for v in self.INPUTS]
        self.outputs = [0.0] * len(self.OUTPUTS)
        self.reset()

    # --- state ------------------------------------------------------------------
    def reset(self):
        """Return to rest at static equilibrium."""
        self.t = 0.0
        self.y = (0.0,) * 14 + _READ_Z_R(self.inputs)
        self.switches = 0
        self.evaluate()

    def get_state(self):
        """Every internal state, JSON-serialisable.

        Returns
        -------
        dict
            Time [s], the state vector (displacements [m], velocities [m/s], road heights [m]),
            switch count, inputs, outputs and the step the integrator cached.
        """
        # h_last decides whether the integrator caches a propagator (a repeated
        # step) or takes the uncached flow, which rounds differently: it is state.
        return {"t": self.t, "y": list(self.y), "switches": self.switches,
                "inputs": list(self.inputs), "outputs": list(self.outputs),
                "h_last": self.sys._h_last, "h_prev": self._h_prev}

    def set_state(self, state):
        """Restore a state returned by :meth:`get_state` exactly.

        Parameters
        ----------
        state : dict
            A value of :meth:`get_state`.
        """
        self.t = float(state["t"])
        self.y = tuple(float(s) for s in state["y"])
        self.switches = int(state["switches"])
        self.sys._h_last = state.get("h_last")
        self._h_prev = state.get("h_prev")
        self.inputs[:] = state["inputs"]
        self.outputs[:] = state["outputs"]

    # --- evaluation -------------------------------------------------------------
    def check_inputs(self, t):
        """``None`` when the inputs are finite numbers, else a message naming the input.

        Parameters
        ----------
        t : float
            Time of the check, for the message [s].

        Returns
        -------
        str or None
            ``None`` or the message.
        """
        return check_inputs(self.INPUTS, self.inputs, t)

    def evaluate(self):
        """Compute the outputs from the current state and the current inputs."""
        inp = self.inputs
        self._outputs(_READ_Z_R(inp), _READ_DZ_R(inp), _READ_F(inp))

    def _outputs(self, z_r, dz_r, F):
        y = self.y
        z_c, th, ph = y[0], y[1], y[2]
        dz_c, dth, dph = y[7], y[8], y[9]
        d, e = self._d, self._e
        k_t, c_t = self._kt
        W = self.W
        ks, cs = self.ks, self.cs
        out = self.outputs
        acc = 0.0
        for i in range(4):
            x = z_c + d[i] * th + e[i] * ph - y[3 + i]
            v = dz_c + d[i] * dth + e[i] * dph - y[10 + i]
            T = k_t * (z_r[i] - y[3 + i]) + c_t * (dz_r[i] - y[10 + i])
            out[_X[i]] = x
            out[_V[i]] = v
            out[_F_TIRE[i]] = T if T > -W[i] else -W[i]
            acc += -ks[i] * x - cs[i] * v - F[i]
        out[_HEAVE] = z_c
        out[_PITCH] = th
        out[_ROLL] = ph
        out[_A_HEAVE] = acc * self._inv_ms

    # --- stepping ---------------------------------------------------------------
    def step(self, t, h):
        """Advance from ``t`` to ``t + h`` with the inputs held; ``None`` or an error message.

        Parameters
        ----------
        t : float
            Time at the start of the step [s].
        h : float
            Step size [s].

        Returns
        -------
        str or None
            ``None`` on success, else a message naming the problem and the time
            (the state is then unchanged).
        """
        if h <= 0.0 or not math.isfinite(h):
            return f"step h = {h!r} s at t = {t:.6g} s: must be > 0"
        # (the order is checked at import: expect_order)
        (F1, F2, F3, F4, r1, dr1, r2, dr2, r3, dr3, r4, dr4) = self.inputs
        y = self.y
        k_t, c_t = self._kt
        W1, W2, W3, W4 = self.W
        u1, u2, u3, u4, du1, du2, du3, du4 = y[3], y[4], y[5], y[6], y[10], y[11], y[12], y[13]
        sys_ = self.sys
        switches = 0
        cache = h == self._h_prev
        self._h_prev = h
        try:
            if h <= self.p["h_max"]:
                # Mode from the would-be tire forces (bit set: in contact).
                mode = ((W1 + k_t * (r1 - u1) + c_t * (dr1 - du1) >= 0.0)
                        | (W2 + k_t * (r2 - u2) + c_t * (dr2 - du2) >= 0.0) << 1
                        | (W3 + k_t * (r3 - u3) + c_t * (dr3 - du3) >= 0.0) << 2
                        | (W4 + k_t * (r4 - u4) + c_t * (dr4 - du4) >= 0.0) << 3)
                y1 = sys_.trial(mode, y[:14] + (r1, r2, r3, r4),
                                (F1, F2, F3, F4, dr1, dr2, dr3, dr4, 1.0), h, cache)
                mode1 = ((W1 + k_t * (y1[14] - y1[3]) + c_t * (dr1 - y1[10]) >= 0.0)
                         | (W2 + k_t * (y1[15] - y1[4]) + c_t * (dr2 - y1[11]) >= 0.0) << 1
                         | (W3 + k_t * (y1[16] - y1[5]) + c_t * (dr3 - y1[12]) >= 0.0) << 2
                         | (W4 + k_t * (y1[17] - y1[6]) + c_t * (dr4 - y1[13]) >= 0.0) << 3)
                if mode1 != mode:  # a tire left or met the road: locate it inside the step
                    y1, switches = sys_.advance(y[:14] + (r1, r2, r3, r4),
                                                (F1, F2, F3, F4, dr1, dr2, dr3, dr4, 1.0), h)
            else:
                y1, switches = sys_.advance(y[:14] + (r1, r2, r3, r4),
                                            (F1, F2, F3, F4, dr1, dr2, dr3, dr4, 1.0), h)
        except WorkLimitError as exc:
            return f"at t = {t:.6g} s: {exc}"
        check = sum(y1)
        if check - check != 0.0:  # inf or nan
            return f"non-finite vehicle state at t = {t + h:.6g} s (step h = {h:g} s)"
        self.y = tuple(y1)
        if switches:
            self.switches += switches
        self.t = t + h
        self._outputs(self.y[14:], (dr1, dr2, dr3, dr4), (F1, F2, F3, F4))
        return None


# Port positions (generated from the declarations; per corner in CORNERS order).
_IN, _OUT = FullCar.IN, FullCar.OUT
_READ_F = itemgetter(*(int(_IN[f"F_{c}"]) for c in CORNERS))
_READ_Z_R = itemgetter(*(int(_IN[f"z_r_{c}"]) for c in CORNERS))
_READ_DZ_R = itemgetter(*(int(_IN[f"dz_r_{c}"]) for c in CORNERS))
expect_order(_IN, "F_fl", "F_fr", "F_rl", "F_rr", "z_r_fl", "dz_r_fl", "z_r_fr", "dz_r_fr",
             "z_r_rl", "dz_r_rl", "z_r_rr", "dz_r_rr")  # FullCar.step unpacks them so
_X = tuple(int(_OUT[f"x_{c}"]) for c in CORNERS)
_V = tuple(int(_OUT[f"v_{c}"]) for c in CORNERS)
_F_TIRE = tuple(int(_OUT[f"F_tire_dyn_{c}"]) for c in CORNERS)
_HEAVE, _PITCH, _ROLL, _A_HEAVE = (int(_OUT.heave), int(_OUT.pitch), int(_OUT.roll),
                                   int(_OUT.a_heave))


def preset(name, **overrides):
    """Parameters of a named full-car preset, with overrides.

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`.
    **overrides : float
        Parameter values replacing the preset's [SI, as declared].

    Returns
    -------
    dict of str to float
        The parameters [SI, as declared].

    Raises
    ------
    ParameterError
        When ``name`` is not a preset.
    """
    if name not in PRESETS:
        raise ParameterError(f"preset = {name!r}: must be one of {sorted(PRESETS)}")
    out = dict(PRESETS[name])
    out.update(overrides)
    return out
