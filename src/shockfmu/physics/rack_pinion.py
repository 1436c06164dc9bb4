"""Conventional rack-pinion regenerative absorber (thesis ch. 2 and ch. 3).

Symbols (Table 2.1 and ch. 2.2)
-------------------------------
m_rack : mass of outer casing and rack, m_2 = m_r + m_c [kg]
k_e, k_t, L, R_internal : generator constants
k_h : planetary gearhead ratio; k_b : bevel ratio (1:1 in ch. 2)
r_pinion : pinion radius [m]; eta : transmission efficiency
J_m : rotor + gearhead inertia; J_G : pinion, bevel gears, coupler, shafts [kg m^2]
m_1 = (J_G + J_m k_h^2) / (r^2 eta) : driven (reflected) mass [kg]
f_10 : Coulomb friction of bevel gears and geared motor, at the rack [N]
B : half backlash gap at the rack [m] (gap 2B, Fig. 2.9)
K_b, C_b : contact stiffness [N/m] and damping [N s/m] (Hunt-Crossley spring-damper)

Model
-----
Generator speed ``omega = n v_1`` with ``n = k_h k_b / r``; back-EMF
``e = k_e omega``; ``L di/dt = e - (R_internal + R_ext) i``; force of the
generator at the rack ``n k_t i / eta``.

* ``K_b = 0`` (rigid transmission, no backlash): the driven part moves with
  the rack, ``F = (m_1 + m_2) a + n k_t i / eta + f_10 sign(v) + f_2(v)``,
  which for ``L = 0`` is the linear model of ch. 2.2.5:
  ``C_eq = k_h^2 k_t k_e / (r^2 eta R) + k_v`` and ``K_eq = -m_eq omega^2``.
  The current is integrated exactly (scalar exponential) over each step.
* ``K_b > 0``: driving part (rack, ``m_2``) and driven part (``m_1``) are
  separate masses coupled by the contact spring-damper acting beyond the
  gap ``|x_2 - x_1| > B`` (ch. 2.2.3, 2.2.4); with ``B = 0`` it is a pure
  transmission compliance. Integrated with the implicit midpoint rule on
  internal substeps ``<= h_max`` with the contact events located in the
  step.

Default parameters are Table 2.1. Values the thesis does not give:

* ``J_G + J_m k_h^2 = 0.011945 kg m^2`` so that ``m_eq = m_1 + m_2 = 252.8 kg``
  reproduces the model's virtual stiffness ``K_eq = -624.12 N/m`` at 0.25 Hz
  (ch. 2.3.3): ``J_G = 2.0e-4``, ``J_m = 1.45e-4 kg m^2``.
* Friction (f_10 = 15 N, F_c = 60 N, F_s = 90 N, v_s = 5 mm/s, k_v = 600 N s/m)
  chosen so that the equivalent damping of the 0.25 Hz, +-50 mm, 1 ohm bench
  test matches the measured ``C_eq = 5448 N s/m`` of ch. 2.3.3 (the generator
  alone gives 3623 N s/m); the tests check this.
* Backlash ``B = 0.5 mm``, ``K_b = 2e6 N/m``, ``C_b = 4.5e3 N s/m`` (damping
  ratio about 0.1 on the driven mass): the thesis shows the force jumps
  (Fig. 2.13) but gives no gap or tooth stiffness.
"""

import math

from shockfmu.errors import ParameterError
from shockfmu.physics.absorber import AbsorberBase, housing_parameters
from shockfmu.physics.generator import generator_energy_split
from shockfmu.physics.ports import absorber_inputs
from shockfmu.physics.pwlinear import (MAX_EVENTS, PropagatorCache, apply, midpoint_propagator,
                                       midpoint_propagator2)
from shockfmu.physics.transmission import (driven_mass_ch2, generator_damping_at_input,
                                           rack_pinion_ratio)
from shockfmu.physics.unit import Var


def generator_parameters(k_e, k_t, L, R_internal, J_m):
    """Declarations of the generator parameters with the variant's defaults.

    Parameters
    ----------
    k_e : float
        Default back-EMF constant [V s/rad].
    k_t : float
        Default torque constant [N m/A].
    L : float
        Default coil inductance [H].
    R_internal : float
        Default coil resistance [ohm].
    J_m : float
        Default inertia of rotor and gearhead [kg m^2].

    Returns
    -------
    tuple of Var
        The declarations ``k_e``, ``k_t``, ``L``, ``R_internal``, ``J_m``.
    """
    return (
        Var("k_e", "V.s/rad", "Back-EMF constant of the generator", k_e, min=0.0, strict_min=True),
        Var("k_t", "N.m/A", "Torque constant of the generator", k_t, min=0.0, strict_min=True),
        Var("L", "H", "Coil inductance (0 = neglected)", L, min=0.0),
        Var("R_internal", "ohm", "Coil resistance", R_internal, min=0.0, strict_min=True),
        Var("J_m", "kg.m2", "Inertia of rotor and gearhead", J_m, min=0.0),
    )


def current_step(i0, e, R_tot, L, h):
    """Exact current over ``h`` for constant EMF ``e`` (scalar RL circuit).

    Parameters
    ----------
    i0 : float
        Current at the start [A].
    e : float
        EMF held over the step [V].
    R_tot : float
        Total circuit resistance [ohm] (``inf``: open circuit).
    L : float
        Coil inductance [H] (0: the current follows ``e / R_tot`` at once).
    h : float
        Step [s].

    Returns
    -------
    i1, int_i, int_i2 : float
        End current [A], integral of ``i`` [A s] and of ``i^2`` [A^2 s].
    """
    if R_tot == math.inf:
        return 0.0, 0.0, 0.0  # open circuit: no current (L's energy goes at the opening)
    i_ss = e / R_tot
    if L <= 0.0:
        return i_ss, i_ss * h, i_ss * i_ss * h
    tau = L / R_tot
    ex = math.exp(-h / tau)
    d = i0 - i_ss
    one = tau * (1.0 - ex)
    int_i = i_ss * h + d * one
    int_i2 = i_ss * i_ss * h + 2.0 * i_ss * d * one + d * d * 0.5 * tau * (1.0 - ex * ex)
    return i_ss + d * ex, int_i, int_i2


class RackPinionAbsorber(AbsorberBase):
    """Rack-pinion absorber with bevel gears, gearhead and DC generator (ch. 2, 3)."""

    NAME = "rack_pinion"
    DESCRIPTION = ("Rack-pinion regenerative shock absorber (thesis ch. 2): generator, "
                   "gears, friction, backlash")
    PARAMETERS = generator_parameters(0.07, 0.055, 1.5e-3, 0.8, 1.45e-4) + (
        Var("r_pinion", "m", "Pinion radius", 0.0075, min=0.0, strict_min=True),
        Var("k_h", "1", "Planetary gearhead ratio", 9.0, min=0.0, strict_min=True),
        Var("k_b", "1", "Bevel gear ratio", 1.0, min=0.0, strict_min=True),
        Var("eta", "1", "Transmission efficiency", 0.85, min=0.0, max=1.0, strict_min=True),
        Var("J_G", "kg.m2", "Inertia of pinion, bevel gears, coupler and shafts", 2.0e-4, min=0.0),
        Var("f_10", "N", "Coulomb friction of bevel gears and geared motor (at the rack)", 15.0,
            min=0.0),
        Var("B", "m", "Half backlash gap at the rack (gap 2B); needs K_b > 0", 0.5e-3, min=0.0),
        Var("K_b", "N/m", "Contact stiffness of the gear teeth (0 = rigid transmission)", 2.0e6,
            min=0.0),
        Var("C_b", "N.s/m", "Contact damping of the gear teeth", 4.5e3, min=0.0),
        Var("h_max", "s", "Largest internal substep of the compliant model", 1.0e-4,
            min=0.0, strict_min=True, max=1.0e-2),
    ) + housing_parameters(m_rack=3.0, k_v=600.0, F_c=60.0, F_s=90.0, v_s=0.005, x_max=0.1)
    INPUTS = absorber_inputs(R_load_start=1.0)

    @staticmethod
    def drivetrain(p):
        """Generator ratio, driven mass and efficiency of a complete parameter dict.

        Parameters
        ----------
        p : dict
            Every parameter of :attr:`PARAMETERS` (see :func:`~shockfmu.physics.registry.drivetrain`).

        Returns
        -------
        n : float
            Generator speed per rack speed [rad/m].
        m : float
            Reflected mass of the driven part ``m_1`` [kg] (ch. 2).
        eta : float
            Transmission efficiency [-].
        """
        n = rack_pinion_ratio(p["k_h"], p["k_b"], p["r_pinion"])
        m = driven_mass_ch2(p["J_G"], p["J_m"], p["k_h"], p["r_pinion"], p["eta"], p["k_b"])
        return n, m, p["eta"]

    # ------------------------------------------------------------------
    def _init_transmission(self):
        p = self.p
        if p["B"] > 0.0 and p["K_b"] <= 0.0:
            raise ParameterError(
                f"B = {p['B']:g} m: a backlash gap needs a contact stiffness K_b > 0 "
                f"(K_b = {p['K_b']:g} N/m)")
        self.n, self.m1, _ = self.drivetrain(p)
        self.rigid = p["K_b"] <= 0.0
        if not self.rigid and self.m1 <= 0.0:
            raise ParameterError("J_G + J_m = 0: the compliant model needs a driven inertia")
        self._cache = PropagatorCache()
        # Parameters of the contact substeps (_step_compliant), looked up once (fixed once
        # built), and n k_e, the leading factor of the algebraic current n k_e v_1 / R_tot.
        self._contact = (p["B"], p["K_b"], p["C_b"], p["f_10"], p["L"], p["R_internal"],
                         p["k_t"], p["k_e"], p["eta"], p["h_max"], self.n * p["k_e"])
        # The rigid path's constants, the products formed as its expressions form them
        # (left to right, so the same numbers): n k_e, n k_t and n k_t / eta.
        n = self.n
        self._rigid_c = (p["R_internal"], p["L"], p["f_10"], n * p["k_e"], n * p["k_t"],
                         n * p["k_t"] / p["eta"], p["eta"], p["k_t"], p["k_e"])

    def _trans_state(self):
        return {"i": 0.0, "d": 0.0, "v1": 0.0}

    def _trans_rigid_mass(self):
        return self.m1 if self.rigid else 0.0  # the reflected inertia, without backlash

    def _input_inertia(self):
        m, what, fix = super()._input_inertia()
        if self.rigid:
            fix = "the gear train is rigid (K_b = 0): give it a contact stiffness K_b > 0"
        return m, what, fix

    def _trans_stored(self):
        s = self.s
        p = self.p
        E = 0.5 * p["L"] * s["i"] ** 2
        if self.rigid:
            return E + 0.5 * self.m1 * s["v_prev"] ** 2
        delta = self._delta(s["d"])
        return E + 0.5 * self.m1 * s["v1"] ** 2 + 0.5 * p["K_b"] * delta * delta

    def _delta(self, d):
        B = self.p["B"]
        if d > B:
            return d - B
        if d < -B:
            return d + B
        return 0.0

    def _current(self, v1, R_tot):
        """Generator current: the state, or algebraic when L = 0 (none in an open circuit)."""
        if R_tot == math.inf:
            return 0.0
        if self.p["L"] > 0.0:
            return self.s["i"]
        return self.n * self.p["k_e"] * v1 / R_tot

    def _voltage(self, i, R, speed):
        """Load voltage [V]: ``R i``, or the EMF at generator speed ``speed`` [m/s] when open."""
        return R * i if R < math.inf else self.n * self.p["k_e"] * speed

    def _trans_force(self, v, R):
        p = self.p
        s = self.s
        R_tot = p["R_internal"] + R
        if self.rigid:
            _, _, f_10, _, nkt, _, eta, _, _ = self._rigid_c
            i = self._current(v, R_tot)
            sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            F = self.m1 * self._accel(v) + nkt * i / eta + f_10 * sv
            return F, i, self.n * v, self._voltage(i, R, v)
        v1 = s["v1"]
        i = self._current(v1, R_tot)
        delta = self._delta(s["d"])
        F = p["K_b"] * delta + p["C_b"] * (v - v1) if delta != 0.0 else 0.0
        return F, i, self.n * v1, self._voltage(i, R, v1)

    # ------------------------------------------------------------------
    def _trans_step(self, h, v, R):
        if self.rigid:
            return self._step_rigid(h, v, R)
        return self._step_compliant(h, v, R)

    def _step_rigid(self, h, v, R):
        s = self.s
        R_int, L, f_10, nke, _, nkt_eta, eta, k_t, k_e = self._rigid_c
        R_tot = R_int + R
        e = nke * v
        i1, int_i, int_i2 = current_step(s["i"], e, R_tot, L, h)
        E_open = 0.5 * L * s["i"] ** 2 if R_tot == math.inf else 0.0
        sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        # The reflected inertia moves with the input: its jump's impulse acts at v.
        dv = v - s["v_prev"]
        J_jump = self.m1 * dv
        J_gen = nkt_eta * int_i
        J_f10 = f_10 * sv * h
        E_load, E_loss = generator_energy_split(R, R_int, k_t, k_e, eta, int_i2,
                                                self.n * v * int_i)
        if L > 0.0:
            s["i"] = i1
        return (J_jump + J_gen + J_f10, E_load,
                E_loss + J_f10 * v + 0.5 * self.m1 * dv * dv + E_open, None)

    def _mode(self, d):
        B = self.p["B"]
        return 1 if d > B else (-1 if d < -B else 0)

    def _matrices(self, mode, hs, R_tot):
        p = self.p
        m1 = self.m1
        K = p["K_b"] if mode else 0.0
        C = p["C_b"] if mode else 0.0
        n = self.n
        if p["L"] > 0.0 and R_tot < math.inf:
            A = [[0.0, -1.0, 0.0],
                 [K / m1, -C / m1, -n * p["k_t"] / (p["eta"] * m1)],
                 [0.0, n * p["k_e"] / p["L"], -R_tot / p["L"]]]
            return midpoint_propagator(A, hs)
        # Two states (the current algebraic): the closed form, bit for bit the list version's.
        c_g = generator_damping_at_input(n, p["k_t"], p["k_e"], p["eta"], R_tot)
        P00, P01, P10, P11, G00, G01, G10, G11 = midpoint_propagator2(
            0.0, -1.0, K / m1, -(C + c_g) / m1, hs)
        return [[P00, P01], [P10, P11]], [[G00, G01], [G10, G11]]

    def _matrices2(self, mode, hs, R_tot):
        """:meth:`_matrices` with the current algebraic, as the flat tuple
        ``(P00, P01, P10, P11, G00, G01, G10, G11)`` (the same numbers)."""
        m1 = self.m1
        K = self.p["K_b"] if mode else 0.0
        C = self.p["C_b"] if mode else 0.0
        c_g = generator_damping_at_input(self.n, self.p["k_t"], self.p["k_e"], self.p["eta"],
                                         R_tot)
        return midpoint_propagator2(0.0, -1.0, K / m1, -(C + c_g) / m1, hs)

    def _step_compliant(self, h, v, R):
        """The contact's substeps: :meth:`_step_contact2` when the current is algebraic
        (``L = 0`` or an open circuit: the states ``(d, v_1)``), else :meth:`_step_contact`."""
        if self._contact[4] > 0.0 and self._contact[5] + R < math.inf:
            return self._step_contact(h, v, R)
        return self._step_contact2(h, v, R)

    def _step_contact2(self, h, v, R):
        """:meth:`_step_contact` for the two states ``(d, v_1)``, on local floats.

        The same loop, operation for operation, so the same numbers bit for bit
        (``tests/physics/test_rack_pinion_contact.py`` compares the two), without its
        lists and the calls of ``apply``, ``_mode`` and ``generator_energy_split``:
        the per-sample path of every backlash and compliance fit of identify. Measured
        (instructions of a whole core step, counted by valgrind's callgrind, 0.25 Hz and
        50 mm at 1 ms steps into 1 ohm): 23 % fewer than with the list version at ten
        substeps per step, 7 % at one (identify's screening);
        ``benchmarks/bench_absorber_step.py`` times it as ``rack_pinion (backlash, L = 0)``.
        """
        s = self.s
        B, K_b, C_b, f_10, L, R_int, k_t, k_e, eta, h_max, nke = self._contact
        m1 = self.m1
        n = self.n
        R_tot = R_int + R
        R_b = R_tot - R_int  # the load as the booking sees it
        J = E_load = E_loss = 0.0  # impulse, energy into the load, losses
        if L > 0.0:  # (two states with a coil: an open circuit) the current stops at once
            E_loss += 0.5 * L * s["i"] ** 2
            s["i"] = 0.0
        # generator_energy_split's factors of the shaft term, formed as it forms them
        gear = (1.0 / eta - 1.0) * k_t
        conv = k_t - k_e
        nsub = max(1, int(math.ceil(h / h_max - 1e-9)))
        hs = h / nsub
        d, v1 = s["d"], s["v1"]
        cache, matrices = self._cache, self._matrices2
        regular = [None, None, None]  # propagators of a whole substep, by mode (0, 1, -1)
        mode = 1 if d > B else (-1 if d < -B else 0)
        for _ in range(nsub):
            rem = hs
            guard = 0
            while rem > 0.0:
                guard += 1
                sv1 = 1.0 if v1 > 0.0 else (-1.0 if v1 < 0.0 else 0.0)
                edge_m = B * mode
                K = K_b if mode else 0.0
                C = C_b if mode else 0.0
                bb = (-K * edge_m + C * v - f_10 * sv1) / m1
                if rem == hs:
                    PG = regular[mode]
                    if PG is None:
                        PG = regular[mode] = cache.get((mode, hs, R_tot, 2), matrices, mode, hs,
                                                       R_tot)
                else:  # the rest of a substep after an event: built, not cached
                    PG = matrices(mode, rem, R_tot)
                P00, P01, P10, P11, G00, G01, G10, G11 = PG
                d1 = 0.0 + (P00 * d + G00 * v) + (P01 * v1 + G01 * bb)
                w1 = 0.0 + (P10 * d + G10 * v) + (P11 * v1 + G11 * bb)
                mode1 = 1 if d1 > B else (-1 if d1 < -B else 0)
                event = mode1 != mode and guard <= MAX_EVENTS  # (beyond: the rest unlocated)
                part = rem
                if event:
                    # Locate the crossing of the gap edge (linear in the substep).
                    edge = (B if (mode == 1 or mode1 == 1) else -B)
                    e0, e1 = d, d1
                    theta = (edge - e0) / (e1 - e0) if e1 != e0 else 1.0
                    theta = min(max(theta, 0.0), 1.0)
                    part = rem * theta
                    if part > 1e-15:
                        P00, P01, P10, P11, G00, G01, G10, G11 = matrices(mode, part, R_tot)
                        d1 = 0.0 + (P00 * d + G00 * v) + (P01 * v1 + G01 * bb)
                        w1 = 0.0 + (P10 * d + G10 * v) + (P11 * v1 + G11 * bb)
                if not event or part > 1e-15:
                    # Book the segment at its midpoint values (see _step_contact).
                    dm = 0.5 * (d + d1)
                    v1m = 0.5 * (v1 + w1)
                    im = nke * v1m / R_tot
                    extra = 0.0
                    if mode == 0 and sv1 != 0.0 and w1 * sv1 < 0.0:
                        extra = 0.5 * m1 * w1 ** 2
                        w1 = 0.0
                    F_i = (K * (dm - edge_m) + C * (v - v1m)) if mode else 0.0
                    J += part * F_i
                    int_i2 = part * im * im
                    shaft = part * n * im * v1m
                    E_load += R_b * int_i2 if int_i2 else 0.0
                    e_loss = R_int * int_i2 + gear * shaft + conv * shaft
                    E_loss += (e_loss + part * C * (v - v1m) ** 2 + part * f_10 * sv1 * v1m
                               + extra)
                    d, v1 = d1, w1
                if event:
                    # Step onto the edge exactly so the next mode is taken from the motion.
                    d = edge + (1e-15 if e1 > e0 else -1e-15) * max(1.0, abs(edge))
                    rem -= part
                    mode = 1 if d > B else (-1 if d < -B else 0)
                else:
                    rem = 0.0
                    mode = mode1  # (the booking leaves d as propagated)
        s["d"], s["v1"] = d, v1
        return J, E_load, E_loss, None

    def _step_contact(self, h, v, R):
        """Substeps of the contact (gap ``B``, stiffness ``K_b``, damping ``C_b``) with ``v`` held.

        Each substep propagates ``z = (d, v_1[, i])`` with the midpoint rule of
        its mode's linear dynamics (in the gap, or on either edge;
        :func:`~shockfmu.physics.pwlinear.midpoint_propagator`), the input ``b``
        of that mode held; a change of mode inside a substep is located on the
        gap edge by linear interpolation and the substep split there. Energies
        are booked per segment at the midpoint values: the impulse of the
        contact force, the generator's split
        (:func:`~shockfmu.physics.generator.generator_energy_split`), the
        contact damping's and the friction ``f_10``'s losses. One loop on local
        floats: this is the per-sample path of every compliant fit.
        """
        s = self.s
        B, K_b, C_b, f_10, L, R_int, k_t, k_e, eta, h_max, nke = self._contact
        m1 = self.m1
        n = self.n
        R_tot = R_int + R
        R_b = R_tot - R_int  # the load as the booking sees it
        use_L = L > 0.0 and R_tot < math.inf
        J = E_load = E_loss = 0.0  # impulse, energy into the load, losses
        if L > 0.0 and not use_L:  # open circuit: the current stops at once
            E_loss += 0.5 * L * s["i"] ** 2
            s["i"] = 0.0
        nsub = max(1, int(math.ceil(h / h_max - 1e-9)))
        hs = h / nsub
        z = [s["d"], s["v1"], s["i"]] if use_L else [s["d"], s["v1"]]
        cache, matrices, mode_of = self._cache, self._matrices, self._mode
        regular = [None, None, None]  # propagators of a whole substep, by mode (0, 1, -1)
        mode = mode_of(z[0])
        for _ in range(nsub):
            rem = hs
            guard = 0
            while rem > 0.0:
                guard += 1
                # The input of the mode, held over the segment.
                v1 = z[1]
                sv1 = 1.0 if v1 > 0.0 else (-1.0 if v1 < 0.0 else 0.0)
                edge_m = B * mode
                K = K_b if mode else 0.0
                C = C_b if mode else 0.0
                bb = (-K * edge_m + C * v - f_10 * sv1) / m1
                b = [v, bb, 0.0] if use_L else [v, bb]
                if rem == hs:
                    PG = regular[mode]
                    if PG is None:
                        PG = regular[mode] = cache.get((mode, hs, R_tot), matrices, mode, hs,
                                                       R_tot)
                else:  # the rest of a substep after an event: built, not cached
                    PG = matrices(mode, rem, R_tot)
                z1 = apply(PG[0], PG[1], z, b)
                mode1 = mode_of(z1[0])
                event = mode1 != mode and guard <= MAX_EVENTS  # (beyond: the rest unlocated)
                part = rem
                if event:
                    # Locate the crossing of the gap edge (linear in the substep).
                    edge = (B if (mode == 1 or mode1 == 1) else -B)
                    d0, d1 = z[0], z1[0]
                    theta = (edge - d0) / (d1 - d0) if d1 != d0 else 1.0
                    theta = min(max(theta, 0.0), 1.0)
                    part = rem * theta
                    if part > 1e-15:
                        P, G = matrices(mode, part, R_tot)
                        z1 = apply(P, G, z, b)
                if not event or part > 1e-15:
                    # Book the segment from z to z1 at its midpoint values.
                    dm = 0.5 * (z[0] + z1[0])
                    v1m = 0.5 * (z[1] + z1[1])
                    im = 0.5 * (z[2] + z1[2]) if use_L else nke * v1m / R_tot
                    # Friction cannot reverse the driven part: stop it and book its energy
                    # as loss. (After the midpoint values: the midpoint rule's energy balance
                    # holds for the propagated end state, and the stop then takes its
                    # kinetic energy.)
                    extra = 0.0
                    if mode == 0 and sv1 != 0.0 and z1[1] * sv1 < 0.0:
                        extra = 0.5 * m1 * z1[1] ** 2
                        z1[1] = 0.0
                    F_i = (K * (dm - edge_m) + C * (v - v1m)) if mode else 0.0
                    J += part * F_i
                    e_load, e_loss = generator_energy_split(
                        R_b, R_int, k_t, k_e, eta, part * im * im, part * n * im * v1m)
                    E_load += e_load
                    E_loss += (e_loss + part * C * (v - v1m) ** 2 + part * f_10 * sv1 * v1m
                               + extra)
                    z = z1
                if event:
                    # Step onto the edge exactly so the next mode is taken from the motion.
                    z[0] = edge + (1e-15 if d1 > d0 else -1e-15) * max(1.0, abs(edge))
                    rem -= part
                    mode = mode_of(z[0])
                else:
                    rem = 0.0
                    mode = mode1  # (the booking leaves z[0] as propagated)
        s["d"], s["v1"] = z[0], z[1]
        if use_L:
            s["i"] = z[2]
        return J, E_load, E_loss, None
