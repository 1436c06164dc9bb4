"""Absorbers with a mechanical motion rectifier (MMR): rack-pinion (ch. 4) and ball screw (ch. 5).

Symbols
-------
n : generator speed per unit input speed [rad/m] (rack: ``k_h k_b / r``; screw: ``2 pi k_h / lead``)
m_s : equivalent mass of the unidirectionally rotating parts at the input (ch. 4 eq. 8) [kg]
v_s : speed of those parts expressed at the input [m/s], always >= 0
u = |v| : input speed seen by the engaged roller clutch
c_g = n^2 k_t k_e / (eta R) : generator damping at the input for L = 0 [N s/m]
f_10 : Coulomb friction of the rotating side (the clutch "diode drop") [N]
K_c, C_c : engagement stiffness and damping of the roller clutch [N/m], [N s/m]
d_clutch : dead travel a clutch takes up before it grips [m]

Model (ch. 4.3, Fig. 4.7)
-------------------------
Two one-way clutches route either direction of the input to the same
direction of the generator, so ``omega = n v_s >= 0`` always (motion
rectification; the tests check that it never reverses). The rotating inertia
acts like the smoothing capacitor of a full-wave rectifier.

* Ideal clutch (``K_c = 0``, ``d_clutch = 0``): engaged when ``u >= v_s``,
  then ``v_s = u`` and the input force is ``sign(v) (m_s du/dt + c_g u + f_10)``;
  otherwise the clutch overruns, the force is 0 and ``m_s dv_s/dt = -c_g v_s - f_10``.
  With ``L = 0`` every segment is solved in closed form, the re-engagement
  instant included.
* Compliant clutch (``K_c > 0``): the clutch transmits ``K_c phi + C_c (u - v_s)``
  while its wind-up ``phi > 0``; after overrunning it must take up the dead
  travel ``d_clutch`` (``phi`` from ``-d_clutch`` to 0) before it grips again.
  This is the engagement lag the thesis sees when measured voltage after a
  valley rises slower than the ideal-clutch simulation (ch. 4.4.3). With an
  inductance or a compliant clutch the model is integrated with the implicit
  midpoint rule on substeps ``<= h_max`` with events located.

Defaults of the ch. 4 prototype: the generator is the 150 W motor of Table 3.1
(``R_internal = 6.6 ohm``; ``k_e = (48 V - 1.38 A * 6.6 ohm) / 2700 rpm =
0.1376 V s/rad``, ``k_t = k_e``). The thesis gives no gear ratios or
inertias: ``r = 8 mm``, ``k_b = 1.5``, ``k_h = 26`` (``n = 4875 rad/m``) make
the peak generator EMF at 3 Hz, +-5 mm about the 63 V implied by the 104 W
peak on 23.4 ohm of Fig. 4.15; the rotor inertia 1.42e-5 kg m^2 is a
catalogue value of a 150 W brushed DC motor; ``eta = 0.65`` from the measured
mechanical efficiency of about 60 % (Fig. 4.16, 4.17). The inductance is
neglected (``L = 0``) as in ch. 4.3.2 item 5.
"""

import math

from shockfmu.errors import ParameterError
from shockfmu.physics.absorber import AbsorberBase, housing_parameters
from shockfmu.physics.ballscrew import backdrive_efficiency, check_dead_zone
from shockfmu.physics.constants import INCH
from shockfmu.physics.generator import K_E_150W, generator_energy_split
from shockfmu.physics.ports import ABSORBER_OUTPUTS, absorber_inputs
from shockfmu.physics.pwlinear import (MAX_EVENTS, PropagatorCache, apply, midpoint_propagator,
                                       midpoint_propagator2)
from shockfmu.physics.rack_pinion import generator_parameters
from shockfmu.physics.transmission import (ball_screw_ratio, flywheel_mass_ball_screw,
                                           flywheel_mass_ch4, generator_damping_at_input,
                                           rack_pinion_ratio)
from shockfmu.physics.unit import Var, port_index

CLUTCH_PARAMETERS = (
    Var("f_10", "N", "Coulomb friction of the rotating side, at the input (clutch drop)", 5.0,
        min=0.0),
    Var("K_c", "N/m", "Engagement stiffness of the roller clutch (0 = rigid clutch)", 0.0, min=0.0),
    Var("C_c", "N.s/m", "Engagement damping of the roller clutch", 0.0, min=0.0),
    Var("d_clutch", "m", "Dead travel before a clutch grips (needs K_c > 0)", 0.0, min=0.0),
    Var("h_max", "s", "Largest internal substep of the compliant/inductive model", 1.0e-4,
        min=0.0, strict_min=True, max=1.0e-2),
)


def _phi1(x):
    """``(1 - exp(-x)) / x``, accurate for small ``x`` (1 at 0)."""
    return -math.expm1(-x) / x if x != 0.0 else 1.0


def _phi2(x):
    """``(1 - phi1(x)) / x = (x - 1 + exp(-x)) / x^2``, accurate for small ``x``."""
    if x < 0.1:
        term, total = 0.5, 0.0
        for k in range(12):  # sum (-x)^k / (k + 2)!, error below 1e-16 for x < 0.1
            total += term
            term *= -x / (k + 3)
        return total
    return (1.0 - _phi1(x)) / x


# The series of _chi: (k, (-1)^k (2^(k+2) - 2), (k + 3)!), every factor an exact float.
_CHI_TERMS = tuple((k, (-1.0) ** k * (2.0 ** (k + 2) - 2.0), float(math.factorial(k + 3)))
                   for k in range(14))


def _chi(x):
    """``(1 - 2 phi1(x) + phi1(2 x)) / x^2``, accurate for small ``x``."""
    if x < 0.1:
        total = 0.0
        for k, c, fact in _CHI_TERMS:  # sum (-1)^k (2^(k+2) - 2) x^k / (k + 3)!
            total += c * x ** k / fact
        return total
    return (1.0 - 2.0 * _phi1(x) + _phi1(2.0 * x)) / (x * x)


def overrun(v0, T, c, m, f):
    """Free deceleration ``m dv/dt = -c v - f`` from ``v0`` over ``T``.

    With ``a = c / m`` and ``s = a v0 + f / m`` the solution is
    ``v(t) = v0 - s G(t)``, ``G(t) = (1 - exp(-a t)) / a``; written with the
    functions ``phi1``, ``phi2``, ``chi`` of ``x = a T`` it stays accurate as
    the generator damping ``c`` vanishes (open circuit, ``c ~ 1/R``), where
    the textbook form ``(v0 + f/c) exp(-a t) - f/c`` cancels catastrophically.

    Parameters
    ----------
    v0 : float
        Speed at the start [m/s].
    T : float
        Duration [s].
    c : float
        Damping seen at the rod [N s/m].
    m : float
        Mass seen at the rod [kg].
    f : float
        Constant friction force [N].

    Returns
    -------
    v1, int_v, int_v2 : float
        Speed at ``T`` [m/s], integrals of ``v`` [m] and ``v^2`` [m^2/s].
    """
    a = c / m
    x = a * T
    if x > 1.0:
        # Strong damping: f / c is small, and the exponential form has no cancellation
        # (the phi form would cancel in int_v2 by a factor of x).
        vf = f / c
        w = v0 + vf
        e = math.exp(-x)
        return (w * e - vf, w * (1.0 - e) / a - vf * T,
                w * w * (1.0 - e * e) / (2.0 * a) - 2.0 * w * vf * (1.0 - e) / a + vf * vf * T)
    s = a * v0 + f / m
    v1 = v0 - s * T * _phi1(x)
    p2 = _phi2(x)
    int_v = v0 * T - s * T * T * p2
    int_v2 = v0 * v0 * T - 2.0 * v0 * s * T * T * p2 + s * s * T ** 3 * _chi(x)
    return v1, int_v, int_v2


def overrun_time(v0, u, c, m, f):
    """Time [s] for the free deceleration of :func:`overrun` to bring ``v0`` down to ``u``.

    ``inf`` when it never gets there (``u = 0`` without friction).

    Parameters
    ----------
    v0 : float
        Speed at the start [m/s].
    u : float
        Speed to reach [m/s].
    c : float
        Damping seen at the rod [N s/m].
    m : float
        Mass seen at the rod [kg].
    f : float
        Constant friction force [N].

    Returns
    -------
    float
        Time to reach ``u`` [s]; 0 when ``v0 <= u``, ``inf`` when never.
    """
    if v0 <= u:
        return 0.0
    a = c / m
    b = f / m
    den = a * u + b
    if den <= 0.0:
        return math.inf
    y = a * (v0 - u) / den
    return math.log1p(y) / a if a > 0.0 else (v0 - u) / b


#: Ratings of the 150 W motor of Table 3.1 (48 V, 2700 rpm, 1.38 A continuous).
RATING_PARAMETERS = (
    Var("omega_rated", "rad/s", "Rated generator speed (0 = not checked); Table 3.1: 2700 rpm",
        2700.0 * 2.0 * math.pi / 60.0, min=0.0),
    Var("V_rated", "V", "Rated voltage, checked against the EMF k_e omega (0 = not checked)",
        48.0, min=0.0),
    Var("I_rated", "A", "Rated (continuous) current (0 = not checked)", 1.38, min=0.0),
)

RATING_OUTPUTS = ABSORBER_OUTPUTS + (
    Var("n_over_rating", "1", "Number of excursions beyond the rated speed, voltage or current "
        "so far (each one also logged as a warning)", min=0.0),
)
#: Positions of the rectifiers' outputs (generated from :data:`RATING_OUTPUTS`).
RATING_OUT = port_index(RATING_OUTPUTS, "RatingOut")
# Plain ints for the per-step rating check (an enum member look-up costs ~0.1 us).
_OMEGA, _I_GEN = int(RATING_OUT.omega_gen), int(RATING_OUT.I_gen)
_N_OVER_RATING = int(RATING_OUT.n_over_rating)


class _RectifierBase(AbsorberBase):
    """Motion-rectifier dynamics shared by the rack-pinion and ball-screw MMR.

    Generator ratings: after every step the speed, the EMF ``k_e omega`` and
    the current are compared with ``omega_rated``, ``V_rated`` and
    ``I_rated``. Each excursion (from within all ratings to beyond one) adds
    one to the output ``n_over_rating`` and one message to
    :attr:`warnings`, which the FMU layer logs as a warning and clears.
    """

    OUTPUTS = RATING_OUTPUTS

    def step(self, t, h):
        msg = super().step(t, h)
        if msg is None:
            self._check_ratings(t + h)
        return msg

    def _check_ratings(self, t):
        o = self.outputs
        omega = o[_OMEGA]
        k_e, w_lim, v_lim, i_lim = self._ratings
        beyond = omega > w_lim or k_e * omega > v_lim or abs(o[_I_GEN]) > i_lim
        s = self.s
        if beyond and not s.get("over_rating", False):  # an excursion starts: name it
            self._name_excursion(t)
        s["over_rating"] = beyond
        o[_N_OVER_RATING] = float(s.get("n_over_rating", 0))

    def _name_excursion(self, t):
        """Count the excursion that starts at ``t`` and queue its message (:attr:`warnings`)."""
        s, o = self.s, self.outputs
        omega, i = o[_OMEGA], abs(o[_I_GEN])
        k_e, w_rated, v_rated, i_rated = self._ratings
        emf = k_e * omega
        over = []
        if omega > w_rated:
            over.append(f"speed {omega:.4g} rad/s ({omega * 30.0 / math.pi:.0f} rpm) > "
                        f"omega_rated = {w_rated:.4g} rad/s")
        if emf > v_rated:
            over.append(f"EMF {emf:.4g} V > V_rated = {v_rated:g} V")
        if i > i_rated:
            over.append(f"current {i:.4g} A > I_rated = {i_rated:g} A")
        s["n_over_rating"] = s.get("n_over_rating", 0) + 1
        self.warnings.append(f"{self.NAME}: generator beyond its rating at t = {t:.6g} s: "
                             + "; ".join(over) + f" (excursion {s['n_over_rating']})")

    @staticmethod
    def drivetrain(p):
        """Generator ratio, flywheel mass and efficiency of a complete parameter dict.

        Parameters
        ----------
        p : dict
            Every parameter of the variant's :attr:`PARAMETERS` (see
            :func:`~shockfmu.physics.registry.drivetrain`).

        Returns
        -------
        n : float
            Generator speed per input speed [rad/m].
        m_s : float
            Equivalent mass of the unidirectionally rotating parts [kg].
        eta : float
            Transmission efficiency [-].
        """
        raise NotImplementedError

    def _init_transmission(self):
        p = self.p
        self.warnings = []  # rating messages not yet logged (see _check_ratings)
        # The ratings as limits of the per-step check: k_e, then the speed, EMF and current
        # beyond which the generator is over its rating (inf: that rating is not set, <= 0).
        self._ratings = (p["k_e"],) + tuple(
            r if r > 0.0 else math.inf for r in (p["omega_rated"], p["V_rated"], p["I_rated"]))
        if p["d_clutch"] > 0.0 and p["K_c"] <= 0.0:
            raise ParameterError(
                f"d_clutch = {p['d_clutch']:g} m: a clutch dead travel needs an engagement "
                f"stiffness K_c > 0 (K_c = {p['K_c']:g} N/m)")
        self.n, self.m_s, self.eta = self.drivetrain(p)
        # A rigid clutch locks the rotating side to the input: locked, it follows the
        # sample itself, not the ramp's mean (a compliant clutch integrates the input).
        self._trans_ramps = p["K_c"] > 0.0
        if self.m_s <= 0.0:
            raise ParameterError("the rotating parts have no inertia: m_s must be > 0")
        self.fast = p["L"] <= 0.0 and p["K_c"] <= 0.0
        # Compliant clutch without inductance (the vehicle configuration): the current is
        # algebraic, so only (phi, v_s) are integrated, on local floats (_step_compliant).
        self.compliant_l0 = p["L"] <= 0.0 and p["K_c"] > 0.0
        self._cache = PropagatorCache()
        # (h, R_tot) -> (substeps, substep, propagators of modes 0, 1, 2) of _step_compliant
        self._coef = PropagatorCache()
        # Constants of the hot path. A product is folded only where it is the leading
        # factor of the expression it replaces (Python evaluates a * b * c as (a * b) * c),
        # so the results do not change.
        self._nke = self.n * p["k_e"]  # i = nke v_s / R_tot
        self._compliant_constants = (
            p["R_internal"], p["K_c"], p["C_c"], p["d_clutch"], p["f_10"], self.m_s, self.n,
            self._nke,
            (1.0 / self.eta - 1.0) * p["k_t"],  # gear loss per unit of P_shaft_i
            p["k_t"] - p["k_e"],  # conversion term per unit of P_shaft_i
            0.5 * p["K_c"],
        )

    def _input_inertia(self):
        if self.p["K_c"] > 0.0:
            return super()._input_inertia()
        # A rigid clutch takes the rotating side along whenever it engages.
        return (self._m_rigid + self.m_s,
                "the rotating side, which the rigid clutch takes along, and the rack",
                "the clutch is rigid (K_c = 0): give it a stiffness K_c > 0, as the shipped "
                "vehicle systems do")

    def _trans_state(self):
        # a_fly: acceleration of the rotating side when a rigid clutch holds it to the
        # input at the end of the step, for the force there: with L = 0 the input's own,
        # as for every rigidly driven part, (|v| - |v_in|) / h (_step_ideal).
        return {"v_s": 0.0, "i": 0.0, "phi": -self.p["d_clutch"], "dir": 0.0, "a_fly": 0.0}

    def c_g(self, R_tot):
        """Generator damping at the input [N s/m] for total resistance ``R_tot``."""
        p = self.p
        return generator_damping_at_input(self.n, p["k_t"], p["k_e"], self.eta, R_tot)

    def _trans_stored(self):
        s = self.s
        p = self.p
        E = 0.5 * self.m_s * s["v_s"] ** 2 + 0.5 * p["L"] * s["i"] ** 2
        if s["phi"] > 0.0:
            E += 0.5 * p["K_c"] * s["phi"] ** 2
        return E

    def _inductive(self, R_tot):
        """Whether the current is a state: an inductance in a closed circuit."""
        return self.p["L"] > 0.0 and R_tot < math.inf

    def _electrical(self, v_s, R, R_tot):
        """Generator current [A] and load voltage [V] at rotating-side speed ``v_s``.

        The current is the state when ``L > 0``, else algebraic. At an open
        circuit (``R = inf``) no current flows and the load sees the EMF.
        """
        if R_tot == math.inf:
            return 0.0, self._nke * v_s
        if self.p["L"] > 0.0:
            i = self.s["i"]
            return i, R * i
        i = self._nke * v_s / R_tot
        return i, R * i

    def _trans_force(self, v, R):
        p = self.p
        s = self.s
        R_tot = p["R_internal"] + R
        u = abs(v)
        sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        v_s = s["v_s"]
        if p["K_c"] > 0.0:
            phi = s["phi"]
            if sv != s["dir"] and sv != 0.0:
                phi = -p["d_clutch"]  # the other clutch takes over, fully released
            F = (p["K_c"] * phi + p["C_c"] * (u - v_s)) if phi > 0.0 else 0.0
            sgn = sv if sv != 0.0 else s["dir"]  # at rest the wound-up clutch still pushes
            i, V = self._electrical(v_s, R, R_tot)
            return sgn * max(F, 0.0), i, self.n * v_s, V
        if u >= v_s and u > 0.0:
            # Engaged (or engaging: the rotating side is brought up to u), with the
            # inertia force of the rotating side: after a step with this input, the
            # input's acceleration (the rotating side moves with it); with a new input,
            # the backward difference. The clutch only pushes.
            if v == s["v_in"]:
                a = s["a_fly"]
            else:
                h = s["h_prev"]
                a = (u - v_s) / h if h > 0.0 else 0.0
            i, V = self._electrical(u, R, R_tot)
            F = self.m_s * a + self.n * p["k_t"] * i / self.eta + p["f_10"]
            return sv * max(F, 0.0), i, self.n * u, V
        i, V = self._electrical(v_s, R, R_tot)
        return 0.0, i, self.n * v_s, V

    def _gen_split(self, R, int_i2, P_shaft_i):
        """Load energy and losses of the generator (``P_shaft_i``: integral of ``n i v_s``)."""
        p = self.p
        return generator_energy_split(R, p["R_internal"], p["k_t"], p["k_e"], self.eta, int_i2,
                                      P_shaft_i)

    # ------------------------------------------------------------------
    def _trans_step(self, h, v, R):
        if self.fast:
            return self._step_ideal(h, v, R)
        if self.compliant_l0:
            return self._step_compliant(h, v, R)
        return self._step_general(h, v, R)

    def _step_ideal(self, h, v, R):
        """Rigid clutches, ``L = 0``: every segment of the step in closed form."""
        p = self.p
        s = self.s
        R_tot = p["R_internal"] + R
        c = self.c_g(R_tot)
        m = self.m_s
        f = p["f_10"]
        u = abs(v)
        v0 = s["v_s"]
        J = 0.0  # impulse of the engaged clutch's force over the step [N s]
        E_jump = 0.0
        int_v2 = 0.0
        int_v = 0.0
        t_lock = 0.0  # time spent locked to the input in this step
        # The acceleration of the rotating side when locked at the end (else unused): the
        # input's jump over this step (AbsorberBase, the force port), as a host starting
        # from rest sees the spin-up. Not the take-up's mean (u - v0) / h:
        # a clutch that takes up within a step holds the rotating side to an input that
        # accelerates at (u - u_prev) / h (the force at the end of the step, thesis
        # ch. 4.3: m_s du/dt + c_g u).
        # (v_in: the last step's input, the last sample's when sampled.)
        s["a_fly"] = (u - abs(s["v_in"])) / h if u > 0.0 else 0.0
        if u >= v0 and u > 0.0:
            # The clutch takes the rotating side up to u at the communication point: its
            # impulse m (u - v0) acts at u; m (u - v0)^2 / 2 of that work is the jump's loss.
            J += m * (u - v0)
            E_jump = 0.5 * m * (u - v0) ** 2
            t_lock = h
            v_end = u
        else:
            # Overrun; re-engage when v_s falls to u (closed form).
            tau = overrun_time(v0, u, c, m, f)
            T = min(tau, h)
            T_stop = overrun_time(v0, 0.0, c, m, f)  # friction stops it (inf when f = 0)
            if T_stop < T:
                _, int_v, int_v2 = overrun(v0, T_stop, c, m, f)
                v_end = 0.0
            else:
                v_end, int_v, int_v2 = overrun(v0, T, c, m, f)
                v_end = max(v_end, 0.0)
            if tau < h:
                t_lock = h - tau
                v_end = u
        if t_lock > 0.0:
            J += (c * u + f) * t_lock
            int_v += u * t_lock
            int_v2 += u * u * t_lock
        g = self._nke / R_tot  # i = g v_s
        E_load, E_loss = self._gen_split(R, g * g * int_v2, self.n * g * int_v2)
        s["v_s"] = v_end
        sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        return sv * J, E_load, E_loss + f * int_v + E_jump, None

    # ------------------------------------------------------------------
    def _step_general(self, h, v, R):
        """Implicit-midpoint substeps over the clutch modes (compliant clutch or L > 0)."""
        p = self.p
        s = self.s
        R_tot = p["R_internal"] + R
        u = abs(v)
        sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        acc = [0.0, 0.0, 0.0]
        compliant = p["K_c"] > 0.0
        phi = s["phi"]
        if compliant and sv != s["dir"] and sv != 0.0:
            if phi > 0.0:
                acc[2] += 0.5 * p["K_c"] * phi * phi  # released wind-up of the old clutch
            phi = -p["d_clutch"]
        v_s = s["v_s"]
        i = s["i"]
        if R_tot == math.inf and i != 0.0:  # open circuit: the current stops at once
            acc[2] += 0.5 * p["L"] * i * i
            i = 0.0
        # (The take-up's mean here, not the input's acceleration as in _step_ideal: the
        # force after the step then stays first-order consistent with the booked work
        # with an inductance, tests/physics/test_energy_port.py.)
        # For samples the input's own acceleration, the ramp's slope of |v| (see
        # AbsorberBase.sampled): the rotating side locked to the input moves with it.
        u0 = abs(s["v_in"]) if self.sampled else v_s
        s["a_fly"] = (u - u0) / h if u > 0.0 else 0.0
        if not compliant and u >= v_s and u > 0.0:
            self._take_up(u, v_s, acc)
            v_s = u
        nsub = max(1, int(math.ceil(h / p["h_max"] - 1e-9)))
        hs = h / nsub
        for _ in range(nsub):
            phi, v_s, i = self._substep_general(phi, v_s, i, u, hs, R_tot, acc, compliant)
        s["phi"], s["v_s"], s["i"] = phi, v_s, i
        sgn = sv if sv != 0.0 else s["dir"]  # the direction the clutch force acts in
        if sv != 0.0:
            s["dir"] = sv
        return sgn * acc[0], acc[1], acc[2], None

    def _take_up(self, u, v_s, acc):
        """A rigid clutch takes the rotating side from ``v_s`` to ``u`` at once.

        Its impulse ``m_s (u - v_s)`` acts at the input speed ``u``; the part
        ``m_s (u - v_s)^2 / 2`` of its work that is not kinetic energy is lost.
        """
        dv = u - v_s
        acc[0] += self.m_s * dv
        acc[2] += 0.5 * self.m_s * dv * dv

    def _coefficients(self, mode, hs, R_tot):
        """Midpoint propagator of ``(phi, v_s)`` in ``mode`` over ``hs`` (``L = 0``, ``K_c > 0``).

        The ``(phi, v_s)`` block of :meth:`_matrices`, bit for bit; the current's row
        and column are zero there, so the 3-state propagator carried the current
        unchanged.

        Returns
        -------
        tuple of float
            ``(P00, P01, P10, P11, G00, G01, G10, G11)`` of ``z1 = P z0 + G b``.
        """
        m = self.m_s
        if mode == 1:
            a10 = self.p["K_c"] / m
            C = self.p["C_c"]
        else:
            a10 = 0.0 / m
            C = 0.0
        clamp = 0.0 if mode == 2 else 1.0
        return midpoint_propagator2(0.0, -clamp, a10, -(C + self.c_g(R_tot)) / m, hs)

    def _step_compliant(self, h, v, R):
        """:meth:`_step_general` for a compliant clutch with ``L = 0``, on local floats.

        The same equations as the general path with its 3-state lists
        (``_substep_general``, ``_mode``, ``_propagate``, ``_book``), kept because
        it is 1.3 to 3.1 times faster (measured on the ``mmr (clutch lag)`` case of
        ``benchmarks/bench_absorber_step.py`` and the vehicle clutch);
        ``tests/physics/test_mmr_fast_path.py`` compares the two paths by
        tolerance on states, forces and the energy ledger. It drops the current (algebraic here:
        the state ``i`` stays as it is, as the general path left it) and the
        function calls, dict look-ups and lists of the general path, which
        dominated the cost of a step. Propagators of the regular substep are
        cached per ``(h, R_tot)``; those of event segments are built on the spot,
        which :func:`~shockfmu.physics.pwlinear.midpoint_propagator2` makes cheap.
        """
        s = self.s
        R_int, K, C_c, d, f_10, m, n, nke, c_gear, dk, half_K = self._compliant_constants
        nd = -d
        R_tot = R_int + R
        R_b = R_tot - R_int  # the load as the general path books it (may differ from R)
        u = abs(v)
        sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        J_in = 0.0  # impulse of the clutch force (acting at u)
        E_load = 0.0
        E_loss = 0.0
        phi = s["phi"]
        if sv != s["dir"] and sv != 0.0:
            if phi > 0.0:
                E_loss += half_K * phi * phi  # released wind-up of the old clutch
            phi = nd
        v_s = s["v_s"]
        key = (h, R_tot)
        cached = self._coef.find(key)
        if cached is None:
            nsub = max(1, int(math.ceil(h / self.p["h_max"] - 1e-9)))
            hs = h / nsub
            cached = (nsub, hs, tuple(self._coefficients(mode, hs, R_tot) for mode in (0, 1, 2)))
            self._coef.put(key, cached)
        nsub, hs, coef = cached
        for _ in range(nsub):
            rem = hs
            guard = 0
            while rem > 1e-15:
                guard += 1
                # Mode: 1 engaged (wound up), 2 free with the clutch fully released and
                # overrunning (phi clamped), 0 free (taking up the dead travel).
                if phi > 0.0:
                    mode = 1
                elif phi <= nd and u < v_s:
                    mode = 2
                else:
                    mode = 0
                # Inputs of dz/dt = A z + b, as in _propagate.
                C = C_c if mode == 1 else 0.0
                f = f_10 if v_s > 0.0 else 0.0
                b0 = (0.0 if mode == 2 else 1.0) * u
                b1 = (C * u - f) / m
                P00, P01, P10, P11, G00, G01, G10, G11 = (
                    coef[mode] if rem == hs else self._coefficients(mode, rem, R_tot))
                phi1 = (P00 * phi + G00 * b0) + (P01 * v_s + G01 * b1)
                vs1 = (P10 * phi + G10 * b0) + (P11 * v_s + G11 * b1)
                if vs1 < 0.0:
                    vs1 = 0.0
                if phi1 > 0.0:
                    mode1 = 1
                elif phi1 <= nd and u < vs1:
                    mode1 = 2
                else:
                    mode1 = 0
                if mode1 == mode or guard > MAX_EVENTS:
                    part = rem
                else:
                    # Locate the event by linear interpolation of its switching function.
                    if mode == 1 or mode1 == 1:
                        g0, g1 = phi, phi1
                    else:
                        g0, g1 = phi + d, phi1 + d
                    theta = g0 / (g0 - g1) if g0 != g1 else 1.0
                    if theta < 0.0:
                        theta = 0.0
                    elif theta > 1.0:
                        theta = 1.0
                    part = rem * theta
                if part > 0.0:
                    if part != rem:  # an event inside: propagate to it only
                        P00, P01, P10, P11, G00, G01, G10, G11 = self._coefficients(
                            mode, part, R_tot)
                        phi1 = (P00 * phi + G00 * b0) + (P01 * v_s + G01 * b1)
                        vs1 = (P10 * phi + G10 * b0) + (P11 * v_s + G11 * b1)
                        if vs1 < 0.0:
                            vs1 = 0.0
                    # Energy of the segment at the midpoint (as _book).
                    phim = 0.5 * (phi + phi1)
                    vsm = 0.5 * (v_s + vs1)
                    im = nke * vsm / R_tot
                    int_i2 = part * im * im
                    P_shaft_i = part * n * im * vsm
                    if int_i2:  # (none in an open circuit, where R_b = inf)
                        E_load += R_b * int_i2
                    E_loss += R_int * int_i2 + c_gear * P_shaft_i + dk * P_shaft_i
                    E_loss += part * f * vsm
                    if mode == 1:
                        J_in += part * (K * phim + C_c * (u - vsm))
                        E_loss += part * C_c * (u - vsm) ** 2
                    phi = phi1
                    v_s = vs1
                if mode1 != mode and part < rem:
                    # Snap onto the event surface.
                    if mode == 1 or mode1 == 1:
                        phi = 0.0 if mode == 1 else 1e-15
                    else:
                        phi = nd
                rem -= part
            if v_s < 0.0:
                v_s = 0.0
        s["phi"] = phi
        s["v_s"] = v_s
        sgn = sv if sv != 0.0 else s["dir"]
        if sv != 0.0:
            s["dir"] = sv
        return sgn * J_in, E_load, E_loss, None

    def _mode(self, phi, v_s, u, compliant):
        """0 free, 1 engaged (compliant: phi > 0; rigid: locked at u), 2 free and clamped."""
        if compliant:
            if phi > 0.0:
                return 1
            if phi <= -self.p["d_clutch"] and u < v_s:
                return 2
            return 0
        return 1 if (u >= v_s and u > 0.0) else 0

    def _substep_general(self, phi, v_s, i, u, hs, R_tot, acc, compliant):
        p = self.p
        rem = hs
        guard = 0
        while rem > 1e-15:
            guard += 1
            mode = self._mode(phi, v_s, u, compliant)
            z0 = [phi, v_s, i]
            z1 = self._propagate(mode, z0, rem, R_tot, u, compliant)
            mode1 = self._mode(z1[0], z1[1], u, compliant)
            if mode1 == mode or guard > MAX_EVENTS:
                part = rem
            else:
                # Locate the event by linear interpolation of its switching function.
                if compliant and (mode == 1 or mode1 == 1):
                    g0, g1 = z0[0], z1[0]
                elif compliant:
                    g0, g1 = z0[0] + p["d_clutch"], z1[0] + p["d_clutch"]
                else:
                    g0, g1 = z0[1] - u, z1[1] - u
                theta = g0 / (g0 - g1) if g0 != g1 else 1.0
                part = rem * min(max(theta, 0.0), 1.0)
            if part > 0.0:
                if part != rem:  # an event inside: propagate to it only
                    z1 = self._propagate(mode, z0, part, R_tot, u, compliant)
                self._book(mode, z0, z1, part, R_tot, u, acc, compliant)
                phi, v_s, i = z1
            if mode1 != mode and part < rem:
                # Snap onto the event surface.
                if compliant and (mode == 1 or mode1 == 1):
                    phi = 0.0 if mode == 1 else 1e-15
                elif compliant:
                    phi = -p["d_clutch"]
                else:
                    self._take_up(u, v_s, acc)  # the input brings it to u
                    v_s = u
            rem -= part
        return phi, max(v_s, 0.0), i

    def _matrices(self, mode, hs, R_tot, compliant):
        p = self.p
        m = self.m_s
        n = self.n
        use_L = self._inductive(R_tot)
        K = p["K_c"] if mode == 1 else 0.0
        C = p["C_c"] if mode == 1 else 0.0
        clamp = 0.0 if mode == 2 else 1.0
        if not compliant and mode == 1:
            # Locked rigid clutch: v_s held at u, only the current evolves.
            A = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                 [0.0, 0.0, -R_tot / p["L"] if use_L else 0.0]]
        elif use_L:
            A = [[0.0, -clamp, 0.0],
                 [K / m, -C / m, -n * p["k_t"] / (self.eta * m)],
                 [0.0, n * p["k_e"] / p["L"], -R_tot / p["L"]]]
        else:
            A = [[0.0, -clamp, 0.0],
                 [K / m, -(C + self.c_g(R_tot)) / m, 0.0],
                 [0.0, 0.0, 0.0]]
        return midpoint_propagator(A, hs)

    def _propagate(self, mode, z0, hs, R_tot, u, compliant):
        p = self.p
        key = (mode, hs, R_tot)
        P, G = self._cache.get(key, self._matrices, mode, hs, R_tot, compliant)
        C = p["C_c"] if mode == 1 else 0.0
        f = p["f_10"] if z0[1] > 0.0 else 0.0
        if not compliant and mode == 1:
            b = [0.0, 0.0, self.n * p["k_e"] * u / p["L"] if self._inductive(R_tot) else 0.0]
        else:
            clamp = 0.0 if mode == 2 else 1.0
            b = [clamp * u, (C * u - f) / self.m_s,
                 0.0]
        z1 = apply(P, G, z0, b)
        if z1[1] < 0.0:
            z1[1] = 0.0
        return z1

    def _book(self, mode, z0, z1, hs, R_tot, u, acc, compliant):
        p = self.p
        R = R_tot - p["R_internal"]
        phim = 0.5 * (z0[0] + z1[0])
        vsm = 0.5 * (z0[1] + z1[1])
        if p["L"] > 0.0:
            im = 0.5 * (z0[2] + z1[2])  # zero in an open circuit
        else:
            im = self.n * p["k_e"] * vsm / R_tot
        E_load, E_loss = self._gen_split(R, hs * im * im, hs * self.n * im * vsm)
        acc[1] += E_load
        acc[2] += E_loss
        f = p["f_10"] if z0[1] > 0.0 else 0.0
        if not compliant and mode == 1:
            # Locked: the input supplies generator torque and friction at speed u.
            acc[0] += hs * (self.n * p["k_t"] * im / self.eta + f)
            acc[2] += hs * f * u
            return
        acc[2] += hs * f * vsm
        if mode == 1:
            F_c = p["K_c"] * phim + p["C_c"] * (u - vsm)
            acc[0] += hs * F_c
            acc[2] += hs * p["C_c"] * (u - vsm) ** 2


class MMRAbsorber(_RectifierBase):
    """Rack-pinion absorber with mechanical motion rectifier (ch. 4)."""

    NAME = "mmr"
    DESCRIPTION = ("Rack-pinion regenerative shock absorber with mechanical motion rectifier "
                   "(thesis ch. 4)")
    PARAMETERS = generator_parameters(K_E_150W, K_E_150W, 0.0, 6.6, 1.42e-5) + (
        Var("r_pinion", "m", "Pinion radius", 0.008, min=0.0, strict_min=True),
        Var("k_h", "1", "Planetary gearhead ratio", 26.0, min=0.0, strict_min=True),
        Var("k_b", "1", "Bevel gear ratio (large to small bevel gear)", 1.5, min=0.0,
            strict_min=True),
        Var("eta", "1", "Transmission efficiency eta_r eta_cl eta_b eta_p", 0.65, min=0.0,
            max=1.0, strict_min=True),
        Var("J_g", "kg.m2", "Inertia of the planetary gearhead (input side)", 1.0e-6, min=0.0),
        Var("J_b", "kg.m2", "Inertia of the two large bevel gears", 2.0e-6, min=0.0),
    ) + CLUTCH_PARAMETERS + RATING_PARAMETERS + housing_parameters(m_rack=1.0, k_v=100.0, F_c=20.0, F_s=0.0,
                                               v_s=0.005, x_max=0.075)
    INPUTS = absorber_inputs(R_load_start=23.4)

    @staticmethod
    def drivetrain(p):
        """Ratio ``k_h k_b / r``, flywheel mass (ch. 4 eq. 8) and ``eta`` of parameters ``p``.

        Parameters
        ----------
        p : dict
            Every parameter of :attr:`PARAMETERS`.

        Returns
        -------
        n : float
            Generator speed per rack speed [rad/m].
        m_s : float
            Equivalent mass of the unidirectionally rotating parts [kg].
        eta : float
            Transmission efficiency [-].
        """
        n = rack_pinion_ratio(p["k_h"], p["k_b"], p["r_pinion"])
        m_s = flywheel_mass_ch4(p["J_m"], p["J_g"], p["J_b"], p["k_h"], p["k_b"], p["r_pinion"])
        return n, m_s, p["eta"]


class BallScrewMMRAbsorber(_RectifierBase):
    """Ball-screw absorber with mechanical motion rectifier (ch. 5).

    Two nuts on screw sections of opposite hand, each in a roller clutch,
    drive the screw (and the generator) in one direction (ch. 5.1). The
    transmission ratio is ``n = 2 pi k_h / lead``; the nut-to-screw efficiency
    follows from the lead angle and the screw and thrust-bearing friction,
    ``eta = eta_gear tan(theta - rho_t - rho_b) / tan(theta)``. A design inside
    the dead zone ``tan(theta) <= (mu_t + mu_b)/(1 - mu_t mu_b)`` (ch. 5.2.2) is
    refused with a :class:`~shockfmu.errors.DesignError`.

    Defaults: the ch. 5.2.1 screw (1 in diameter, 0.2 in lead, pitch diameter
    0.87 in, 4 in stroke so ``x_max = 2 in``); rolling friction ``mu_t = 0.01``
    and thrust bearing ``mu_b = 0.005`` (the thesis's 0.2 is a sliding
    coefficient used for the thrust load; with it the design would lock);
    the Table 3.1 generator directly on the screw with a 5:1 gearhead.
    """

    NAME = "ball_screw_mmr"
    DESCRIPTION = ("Ball-screw regenerative shock absorber with mechanical motion rectifier "
                   "(thesis ch. 5)")
    PARAMETERS = generator_parameters(K_E_150W, K_E_150W, 0.0, 6.6, 1.42e-5) + (
        Var("lead", "m", "Lead of the screw (advance per revolution)", 0.2 * INCH, min=0.0,
            strict_min=True),
        Var("d_p", "m", "Pitch diameter of the screw", 0.87 * INCH, min=0.0, strict_min=True),
        Var("mu_t", "1", "Friction coefficient of the screw (nut/shaft)", 0.01, min=0.0),
        Var("mu_b", "1", "Friction coefficient of the thrust bearing", 0.005, min=0.0),
        Var("k_h", "1", "Gearhead ratio between screw and generator (1 = direct)", 5.0, min=0.0,
            strict_min=True),
        Var("eta_gear", "1", "Efficiency of the gearhead and clutches", 0.9, min=0.0, max=1.0,
            strict_min=True),
        Var("J_screw", "kg.m2", "Inertia of screw shaft and coupling", 2.0e-5, min=0.0),
    ) + CLUTCH_PARAMETERS + RATING_PARAMETERS + housing_parameters(m_rack=1.0, k_v=100.0, F_c=20.0, F_s=0.0,
                                               v_s=0.005, x_max=2.0 * INCH)
    INPUTS = absorber_inputs(R_load_start=23.4)

    @staticmethod
    def drivetrain(p):
        """Ratio ``2 pi k_h / lead``, flywheel mass and efficiency of parameters ``p`` (ch. 5).

        Parameters
        ----------
        p : dict
            Every parameter of :attr:`PARAMETERS`.

        Returns
        -------
        n : float
            Generator speed per nut speed [rad/m].
        m_s : float
            Equivalent mass of the rotating parts at the nut [kg].
        eta : float
            Back-driving efficiency times ``eta_gear`` [-].

        Raises
        ------
        DesignError
            When the lead angle lies in the dead zone (ch. 5.2.2).
        """
        check_dead_zone(p["lead"], p["d_p"], p["mu_t"], p["mu_b"])
        n = ball_screw_ratio(p["lead"], p["k_h"])
        m_s = flywheel_mass_ball_screw(p["J_m"], p["J_screw"], p["k_h"], p["lead"])
        eta = p["eta_gear"] * backdrive_efficiency(p["lead"], p["d_p"], p["mu_t"], p["mu_b"])
        return n, m_s, eta
