"""Common machinery of every absorber core: housing-side effects, energy ledger, outputs.

An absorber's force is the sum of

* the **transmission force** of the variant (generator through gears, motion
  rectifier, ...), computed by the subclass, and
* the **housing terms**, shared by all variants (thesis ch. 2.2.2 and the
  identification vocabulary): inertia of the parts that move rigidly with
  the input (``m_rack``), Stribeck/Coulomb/viscous friction of casing and
  guides, Dahl hysteresis, a force offset; and a sensor delay on the force
  and voltage outputs.

Inputs are held constant over a communication step (zero-order hold, the FMI
co-simulation default). A rigidly driven inertia ``m`` therefore sees its
velocity jump at each communication point; its force is reported with the
backward-difference acceleration ``a = (v_k - v_{k-1}) / h_{k-1}`` and the
work of the jump is ``m (v_k^2 - v_{k-1}^2) / 2``, so kinetic energy is
accounted for exactly and the jump dissipates nothing.

Energy ledger (every term a state, so get/set state restores it)::

    E_mech = E_harvested + E_loss + (E_stored(t) - E_stored(0))

``E_loss`` collects copper loss in ``R_internal``, gear loss, friction,
hysteresis and contact damping; ``E_stored`` is kinetic, magnetic and elastic
energy. For a generator with ``k_t != k_e`` (Table 2.1 has ``k_t < k_e``) the
electrical power ``k_e omega i`` differs from the shaft power ``k_t omega i``;
the difference is booked in ``E_loss`` as the electromechanical conversion
term (negative when ``k_t < k_e``), so the balance closes and the ledger shows
the thesis's constants as they are.
"""

import math

from shockfmu.errors import ParameterError
from shockfmu.physics.dahl import dahl_step
from shockfmu.physics.friction import stribeck
from shockfmu.physics.ports import ABSORBER_OUTPUTS, external_resistance
from shockfmu.physics.unit import Var, check_inputs, check_parameters

# Output indices (order of ABSORBER_OUTPUTS).
F_, P_LOAD, V_GEN, I_GEN, OMEGA, E_HARV, E_MECH, E_LOSS = range(8)


def housing_parameters(m_rack=0.0, k_v=0.0, F_c=0.0, F_s=0.0, v_s=0.01, x_max=0.1):
    """Parameter declarations shared by every variant, with variant defaults."""
    return (
        Var("m_rack", "kg", "Mass moving rigidly with the input (rack, casing)", m_rack, min=0.0),
        Var("k_v", "N.s/m", "Viscous friction coefficient of casing and guides", k_v, min=0.0),
        Var("F_c", "N", "Coulomb sliding friction of casing and guides", F_c, min=0.0),
        Var("F_s", "N", "Static (Stribeck peak) friction; active when F_s > F_c", F_s, min=0.0),
        Var("v_s", "m/s", "Stribeck sliding-speed coefficient", v_s, min=0.0, strict_min=True),
        Var("q_s", "1", "Stribeck exponent", 2.0, min=0.0, strict_min=True),
        Var("F_hyst", "N", "Dahl hysteresis force amplitude (0 = none)", 0.0, min=0.0),
        Var("x_hyst", "m", "Dahl hysteresis characteristic displacement", 1.0e-3,
            min=0.0, strict_min=True),
        Var("F_offset", "N", "Constant force offset (preload or sensor offset)", 0.0),
        Var("t_delay", "s", "Delay of the force and voltage outputs (sensor delay)", 0.0,
            min=0.0, max=1.0),
        Var("x_max", "m", "Half stroke: |x| beyond it is outside the absorber's travel", x_max,
            min=0.0, strict_min=True),
    )


class AbsorberBase:
    """Base of all absorber cores; see :mod:`shockfmu.physics.unit` for the protocol.

    Subclasses define ``NAME``, ``DESCRIPTION``, ``PARAMETERS``, ``INPUTS`` and
    implement

    ``_init_transmission()``
        set up derived constants from ``self.p`` (raise ParameterError/DesignError).
    ``_trans_state()``
        dict of the transmission's initial states.
    ``_trans_force(v, R)``
        instantaneous transmission force [N] and electrical outputs
        ``(F, i, omega, e_terminal)`` at the current state for input ``v``
        and external resistance ``R`` (feed-through of ``v`` included).
    ``_trans_step(h, v, R)``
        advance the transmission states over ``h``; return
        ``(W_in, E_load, E_loss, msg)``: work done on the transmission,
        energy into the external load, energy dissipated, error message or
        ``None``.
    ``_trans_stored()``
        stored energy [J] of the transmission (kinetic, magnetic, elastic).
    """

    NAME = "absorber"
    DESCRIPTION = ""
    PARAMETERS = ()
    INPUTS = ()
    OUTPUTS = ABSORBER_OUTPUTS

    def __init__(self, **params):
        self.p = check_parameters(self.PARAMETERS, params)
        p = self.p
        if p["F_hyst"] > 0.0 and p["x_hyst"] <= 0.0:
            raise ParameterError(f"x_hyst = {p['x_hyst']:g} m: must be > 0 with hysteresis")
        self._init_transmission()
        # Housing parameters of the per-step path, looked up once (fixed once built): the
        # Stribeck arguments after v, and (m_rack, F_hyst, F_offset, output delay on).
        self._friction = (p["F_c"], p["F_s"], p["v_s"], p["q_s"], p["k_v"])
        self._housing = (p["m_rack"], p["F_hyst"], p["F_offset"], p["t_delay"] > 0.0)
        self.inputs = [v.start for v in self.INPUTS]
        self.outputs = [0.0] * len(self.OUTPUTS)
        self.reset()

    # --- state ----------------------------------------------------------------
    def reset(self):
        """Return to the initial state (absorber at rest)."""
        self.s = {
            "t": 0.0,
            "v_prev": 0.0,  # input velocity of the previous step [m/s]
            "h_prev": 0.0,  # length of the previous step [s]
            "a_last": 0.0,  # velocity jump of the last step over the interval before it [m/s^2]
            "z": 0.0,  # Dahl hysteresis state [-]
            "travel": 0.0,  # integral of v [m] (for the offset's potential energy)
            "E_mech": 0.0,
            "E_harv": 0.0,
            "E_loss": 0.0,
            "E_stored0": 0.0,
            "hist": [],  # [t, F, V] samples for the output delay
        }
        self.s.update(self._trans_state())
        self.s["E_stored0"] = self.stored_energy()
        self.evaluate()

    def get_state(self):
        """Every internal state, JSON-serialisable."""
        s = dict(self.s)
        s["hist"] = [list(r) for r in self.s["hist"]]
        return {"s": s, "inputs": list(self.inputs), "outputs": list(self.outputs)}

    def set_state(self, state):
        """Restore a state returned by :meth:`get_state` exactly."""
        s = dict(state["s"])
        s["hist"] = [list(r) for r in s["hist"]]
        self.s = s
        self.inputs[:] = state["inputs"]
        self.outputs[:] = state["outputs"]

    def stored_energy(self):
        """Kinetic + magnetic + elastic energy [J] stored now, incl. the rack and offset terms."""
        s = self.s
        return (0.5 * self.p["m_rack"] * s["v_prev"] ** 2
                + self.p["F_offset"] * s["travel"] + self._trans_stored())

    def energy_ledger(self):
        """Energy terms [J] since the start: ``mech = harvested + loss + stored_change``."""
        s = self.s
        return {
            "mech": s["E_mech"],
            "harvested": s["E_harv"],
            "loss": s["E_loss"],
            "stored_change": self.stored_energy() - s["E_stored0"],
        }

    # --- inputs ---------------------------------------------------------------
    def check_inputs(self, t):
        """``None`` when the inputs are admissible at ``t``, else a message naming the input."""
        msg = check_inputs(self.INPUTS, self.inputs, t)
        if msg:
            return msg
        x = self.inputs[0]
        if abs(x) > self.p["x_max"]:
            return (f"x = {x:g} m at t = {t:.6g} s: outside the travel of the absorber "
                    f"(|x| <= x_max = {self.p['x_max']:g} m)")
        return None

    # --- evaluation -----------------------------------------------------------
    def _housing_force(self, v, a, f_fric=None):
        """Housing force [N] at velocity ``v`` and acceleration ``a``.

        ``f_fric`` is the Stribeck friction at ``v`` when the caller has it already.
        """
        m_rack, F_hyst, F_offset, _ = self._housing
        if f_fric is None:
            f_fric = stribeck(v, *self._friction)
        return m_rack * a + f_fric + F_hyst * self.s["z"] + F_offset

    def _accel(self, v):
        """Acceleration of the rigidly driven parts [m/s^2] seen with input velocity ``v``.

        A new input (``v`` differs from the one of the last step) gives the
        backward difference ``(v - v_prev) / h_prev``; evaluated after a step
        with its own input it is that step's velocity jump over the previous
        interval (``a_last``), so a host reading ``F`` right after
        ``fmi2DoStep`` sees the inertia force the step applied.
        """
        s = self.s
        if v == s["v_prev"]:
            return s["a_last"]
        h = s["h_prev"]
        return (v - s["v_prev"]) / h if h > 0.0 else 0.0

    def evaluate(self):
        """Compute the outputs from the current state and inputs (feed-through)."""
        inp = self.inputs
        v = inp[1]
        R = external_resistance(v, inp[2], inp[3], inp[4])
        self._write_outputs(v, R, stribeck(v, *self._friction))

    def _write_outputs(self, v, R, f_fric):
        """:meth:`evaluate` for input velocity ``v``, load ``R`` and friction ``f_fric``.

        :meth:`step` has the three at hand, so it calls this directly.
        """
        F_tr, i, omega, e_term = self._trans_force(v, R)
        F = F_tr + self._housing_force(v, self._accel(v), f_fric)
        s = self.s
        if self._housing[3]:
            F, e_term = self._delayed(s["t"], F, e_term)
        # In place (the FMU layer holds the list); the order of ABSORBER_OUTPUTS.
        self.outputs[F_:E_LOSS + 1] = (F, i * i * R, e_term, i, omega,
                                       s["E_harv"], s["E_mech"], s["E_loss"])

    def _delayed(self, t, F, V):
        """Force and voltage as seen ``t_delay`` ago (linear interpolation in the history)."""
        td = t - self.p["t_delay"]
        hist = self.s["hist"]
        if not hist or td >= t:
            return F, V
        if td <= hist[0][0]:
            return hist[0][1], hist[0][2]
        prev = [t, F, V]
        for k in range(len(hist) - 1, -1, -1):
            r = hist[k]
            if r[0] <= td:
                nxt = hist[k + 1] if k + 1 < len(hist) else prev
                dt = nxt[0] - r[0]
                w = (td - r[0]) / dt if dt > 0.0 else 1.0
                return r[1] + w * (nxt[1] - r[1]), r[2] + w * (nxt[2] - r[2])
        return hist[0][1], hist[0][2]

    # --- stepping -------------------------------------------------------------
    def step(self, t, h):
        """Advance from ``t`` to ``t + h`` with the inputs held; ``None`` or an error message."""
        s = self.s
        m_rack, F_hyst, F_offset, delayed = self._housing
        inp = self.inputs
        v = inp[1]
        R = external_resistance(v, inp[2], inp[3], inp[4])
        saved = None
        try:
            # Cheap snapshot (flat dict of floats; the delay history is only appended to).
            saved = (dict(s), len(s["hist"]), list(self.outputs))
            # Work of the velocity jump on the rigidly moving mass (exact, lossless).
            dW_jump = 0.5 * m_rack * (v * v - s["v_prev"] ** 2)
            W_tr, E_load, E_loss_tr, msg = self._trans_step(h, v, R)
            if msg:
                self._restore(saved)
                return f"{msg} at t = {t:.6g} s"
            # Housing terms with v constant over the step.
            f_fric = stribeck(v, *self._friction)
            W_fric = f_fric * v * h
            W_hyst = 0.0
            if F_hyst > 0.0:
                z1, zint = dahl_step(s["z"], v, h, self.p["x_hyst"])
                W_hyst = F_hyst * v * zint
                s["z"] = z1
            W_off = F_offset * v * h
            s["travel"] += v * h
            s["E_mech"] += dW_jump + W_tr + W_fric + W_hyst + W_off
            s["E_harv"] += E_load
            s["E_loss"] += E_loss_tr + W_fric + W_hyst
            s["a_last"] = (v - s["v_prev"]) / s["h_prev"] if s["h_prev"] > 0.0 else 0.0
            s["v_prev"] = v
            s["h_prev"] = h
            s["t"] = t + h
            if delayed:
                self._record(s["t"])
            self._write_outputs(v, R, f_fric)  # what evaluate() gives, friction reused
            # The sum is finite when every output is (cheap); only when it is not, look
            # closer (finite outputs can still overflow the sum).
            check = sum(self.outputs)
            if check - check != 0.0 and not all(math.isfinite(o) for o in self.outputs):
                self._restore(saved)
                return f"non-finite result at t = {t + h:.6g} s (step h = {h:g} s)"
        except (ArithmeticError, ValueError) as exc:
            if saved is not None:
                self._restore(saved)
            return f"numerical failure at t = {t:.6g} s: {exc}"
        return None

    def _restore(self, saved):
        s, n_hist, outputs = saved
        hist = s["hist"]
        del hist[n_hist:]
        self.s = s
        self.outputs[:] = outputs

    def _record(self, t):
        """Append the undelayed force and voltage at ``t`` to the delay history."""
        x, v, R_load, R_j, R_r = self.inputs[:5]
        R = external_resistance(v, R_load, R_j, R_r)
        F_tr, i, omega, e_term = self._trans_force(v, R)
        F = F_tr + self._housing_force(v, 0.0)
        hist = self.s["hist"]
        hist.append([t, F, e_term])
        keep = t - 2.0 * self.p["t_delay"]
        while len(hist) > 2 and hist[1][0] < keep:
            hist.pop(0)

    # --- subclass hooks (documented in the class docstring) --------------------
    def _init_transmission(self):
        pass

    def _trans_state(self):
        return {}

    def _trans_force(self, v, R):
        return 0.0, 0.0, 0.0, 0.0

    def _trans_step(self, h, v, R):
        return 0.0, 0.0, 0.0, None

    def _trans_stored(self):
        return 0.0
