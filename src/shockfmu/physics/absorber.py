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
co-simulation default; for samples of a measured motion the ramp's mean, see
:attr:`AbsorberBase.sampled`), so every force of a step acts at the held velocity
``v``: the step's mechanical work is ``v J`` with ``J`` its impulse. A rigidly
driven inertia ``m`` sees its velocity jump at each communication point; the
jump's impulse ``m (v_k - v_{k-1})`` acts at ``v_k``, and the part
``m (v_k - v_{k-1})^2 / 2`` of its work that is not kinetic energy is booked as
loss (it vanishes with the step). The same holds for a flywheel that a rigid
clutch takes along.

The force port, read

* **after new inputs are set** (:meth:`evaluate`, what a host that hands ``F``
  on within the step reads): the mean force ``J / h`` of the coming step,
  predicted for a step as long as the last one by the same step function, so
  ``F v h`` is exactly the work that step books when the host held over the
  last step the value it sampled before it (below for a host that did not);
* **after** ``step(t, h)`` (the value at ``t + h``): the force at ``t + h``,
  inertia terms from the step's own velocity jump over the step itself
  (``a = (v_k - v_{k-1}) / h_k``), the best value for a host that holds it
  over the next step. ``sum F v_held h`` then differs from ``E_mech`` only by
  the rectangle rule's error, which vanishes with the step.

Each report divides a velocity jump by the interval it spans for the host that
reads it. A host that sets a new input and re-reads the force has sampled the
driving unit one step after the last input, so the jump spans the last step.
A host that steps the driving unit first and hands its velocity at the step's
end on to the absorber (Gauss-Seidel, the order of shockfmu's master, the only
host here whose steps change) hands over the velocity's change over the step
just taken. Either report is then the rigid mass's force ``m a`` at that
instant, held over the next step like every other force. With equal steps the
host receives exactly the impulse ``m dv`` of every jump; on a changing step
it receives ``m dv h_{k+1} / h_k``, a coupling error of the step's order that
vanishes as the steps do. A force that also paid back what a changed hold left
undelivered would jump by about ``m a`` at every retry of a rejected step,
however short the retry, which an error estimate that watches the force (the
energy residual of :mod:`shockfmu.cosim.ledger`) can only take for an error.

A host that extrapolates (shockfmu's master with ``extrapolation`` 1 or 2)
holds the step mean of its polynomial, ``v_mean``, and then re-reads the force
at the velocity's sample at the step's end, ``v(t_k+1)``, as the point value
it extrapolates the next force from. The jump from ``v_mean`` spans only half
the step, so measured from the held input a re-read would carry half the force
``m a``, and the vehicle would feel half the rigid mass at any step (the
viscous car with a 3 kg rack at extrapolation 2: travel 2.6 % and E_mech
4.8 % off the held run at 10, 5 and 2.5 us alike,
``tests/cosim/test_extrapolation_inertia.py``). A re-read's inertia term is
therefore measured from the input the host re-read the force at before the
last step (``v_ref``: the first input evaluated after the step before, else
the last step's own input): ``m (v - v_ref) / h``. A host that holds what it
sampled has ``v_ref`` equal to the held input, and its reports are unchanged
to the bit.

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
from shockfmu.physics.ports import (ABSORBER_IN, ABSORBER_OUT, ABSORBER_OUTPUTS,
                                    external_resistance)
from shockfmu.physics.unit import PortedUnit, Var, check_inputs, check_parameters, expect_order

# Port positions of the hot path as plain ints (generated from the port contract).
_X, _V = int(ABSORBER_IN.x), int(ABSORBER_IN.v)
_R_LOAD, _R_JOUNCE, _R_REBOUND = (int(ABSORBER_IN.R_load), int(ABSORBER_IN.R_jounce),
                                  int(ABSORBER_IN.R_rebound))
# _write_outputs writes the outputs of the contract in one slice, in this order.
_N_OUT = expect_order(ABSORBER_OUT, "F", "P_load", "V_gen", "I_gen", "omega_gen", "E_harvested",
                      "E_mech", "E_loss")


def housing_parameters(m_rack=0.0, k_v=0.0, F_c=0.0, F_s=0.0, v_s=0.01, x_max=0.1):
    """Parameter declarations shared by every variant, with variant defaults.

    Parameters
    ----------
    m_rack : float
        Default mass moving rigidly with the input [kg].
    k_v : float
        Default viscous friction of casing and guides [N s/m].
    F_c : float
        Default Coulomb friction [N].
    F_s : float
        Default static (Stribeck peak) friction [N].
    v_s : float
        Default Stribeck velocity [m/s].
    x_max : float
        Default half travel of the absorber [m].

    Returns
    -------
    tuple of Var
        The declarations, in order.
    """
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
        Var("sampled", "1", "1: inputs are samples of a measured trajectory (each step's input "
            "is the value at its end, the velocity ramps to it from the last); 0: held by a "
            "host (default)", 0.0, min=0.0, max=1.0),
    )


INERTIA_HINT_MASS = 10.0
"""Rigid inertia at the input [kg] from which a travel excursion names it as a likely cause:
a quarter of the lightest wheel of the shipped vehicles (37.5 kg), whose coupling diverges
from about 0.9 of it (:meth:`AbsorberBase._inertia_hint`)."""


class AbsorberBase(PortedUnit):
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
        and external resistance ``R`` (feed-through of ``v`` included); the
        force is reported only before the first step, when no step length
        is known (inertia terms zero then).
    ``_trans_step(h, v, R)``
        advance the transmission states over ``h`` (``self.s`` is a copy the
        step may change in place); return ``(J, E_load, E_loss, msg)``: the
        impulse of the transmission force over the step [N s] (its work is
        ``v J``), energy into the external load, energy dissipated, error
        message or ``None``.
    ``_trans_stored()``
        stored energy [J] of the transmission (kinetic, magnetic, elastic).
    ``_trans_ramps`` (optional, default ``True``)
        with :attr:`sampled`, whether ``_trans_step`` is given the ramp's mean
        or the sample's own velocity.
    ``_trans_rigid_mass()`` (optional, default 0)
        mass [kg] of the transmission that moves rigidly with the (signed)
        input, whose jump's impulse ``_trans_step`` books as ``m dv``: what a
        re-read's inertia force is measured from (:meth:`evaluate`).
    """

    NAME = "absorber"
    DESCRIPTION = ""
    PARAMETERS = ()
    INPUTS = ()
    OUTPUTS = ABSORBER_OUTPUTS

    sampled = False
    """Inputs are samples of a measured trajectory, not a host's held values (``False``: a host).

    Set from the parameter ``sampled`` (1), or by
    :func:`~shockfmu.physics.trajectory.drive`, which identification uses.

    A host holds its inputs over a step and the force it reads over the next,
    so after a step the inertia force is the step's velocity jump over the step
    (see the module docstring).

    Samples of a measured motion are values at instants, and the motion between
    two samples is smooth. With ``sampled`` each step's input is the sample at
    its end, and the velocity ramps to it from the last sample (a first-order
    hold): every state is advanced with the ramp's mean ``(v_{k-1} + v_k) / 2``
    held (exact for the travel, second order for a coil's current or a
    contact's compression, where holding ``v_k`` leads by half a sample), and
    the energy ledger is the one of that held velocity. The outputs after the
    step are those at the sample, with its own velocity: feed-through terms at
    ``v_k``, a rigid inertia's force from the ramp's slope ``(v_k - v_{k-1}) /
    h``."""

    def __init__(self, **params):
        self.p = check_parameters(self.PARAMETERS, params)
        p = self.p
        if p["sampled"] not in (0.0, 1.0):
            raise ParameterError(f"sampled = {p['sampled']!r}: must be 0 (inputs held by a "
                                 "host) or 1 (samples of a measured trajectory)")
        self.sampled = p["sampled"] == 1.0
        if p["F_hyst"] > 0.0 and p["x_hyst"] <= 0.0:
            raise ParameterError(f"x_hyst = {p['x_hyst']:g} m: must be > 0 with hysteresis")
        self._init_transmission()
        # Housing parameters of the per-step path, looked up once (fixed once built): the
        # Stribeck arguments after v, and (m_rack, F_hyst, F_offset, output delay on).
        self._friction = (p["F_c"], p["F_s"], p["v_s"], p["q_s"], p["k_v"])
        # No housing friction at all (every fit's transmission run): the per-step path then
        # skips the Stribeck call, whose value is a zero of the sign of v.
        self._frictionless = p["F_c"] == 0.0 and p["F_s"] == 0.0 and p["k_v"] == 0.0
        self._housing = (p["m_rack"], p["F_hyst"], p["F_offset"], p["t_delay"] > 0.0)
        # Mass moving rigidly with the input [kg], the rack's and the transmission's: what
        # a re-read force's inertia term is measured with (evaluate).
        self._m_rigid = p["m_rack"] + self._trans_rigid_mass()
        self.inputs = [v.start for v in self.INPUTS]
        self.outputs = [0.0] * len(self.OUTPUTS)
        self.reset()

    # --- state ----------------------------------------------------------------
    def reset(self):
        """Return to the initial state (absorber at rest)."""
        self.s = {
            "t": 0.0,
            "v_prev": 0.0,  # velocity held over the previous step [m/s]
            "v_in": 0.0,  # input velocity of the previous step [m/s] (v_prev for a host)
            "h_prev": 0.0,  # length of the previous step [s]
            "a_last": 0.0,  # velocity jump of the last step over that step [m/s^2]
            # The input a host sampled before the last step: the first one it re-read the
            # force at after the step before, else the last step's own input [m/s]; and
            # the first input re-read since the last step (v_seen, when seen).
            "v_ref": 0.0,
            "v_seen": 0.0,
            "seen": False,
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
        self._trial = None  # (state, h, inputs, result) of the step evaluate() took
        self.evaluate()

    def get_state(self):
        """Every internal state, JSON-serialisable.

        Returns
        -------
        dict
            ``{"s": internal states, "inputs": [...], "outputs": [...]}`` (SI units).
        """
        s = dict(self.s)
        s["hist"] = [list(r) for r in self.s["hist"]]
        return {"s": s, "inputs": list(self.inputs), "outputs": list(self.outputs)}

    def set_state(self, state):
        """Restore a state returned by :meth:`get_state` exactly.

        Parameters
        ----------
        state : dict
            A value of :meth:`get_state`.
        """
        s = dict(state["s"])
        s["hist"] = [list(r) for r in s["hist"]]
        self.s = s
        self._trial = None
        self.inputs[:] = state["inputs"]
        self.outputs[:] = state["outputs"]

    def stored_energy(self):
        """Kinetic + magnetic + elastic energy [J] stored now, incl. the rack and offset terms.

        Returns
        -------
        float
            Stored energy [J].
        """
        s = self.s
        return (0.5 * self.p["m_rack"] * s["v_prev"] ** 2
                + self.p["F_offset"] * s["travel"] + self._trans_stored())

    def energy_ledger(self):
        """Energy terms [J] since the start: ``mech = harvested + loss + stored_change``.

        Returns
        -------
        dict of str to float
            ``mech``, ``harvested``, ``loss``, ``stored_change`` [J].
        """
        s = self.s
        return {
            "mech": s["E_mech"],
            "harvested": s["E_harv"],
            "loss": s["E_loss"],
            "stored_change": self.stored_energy() - s["E_stored0"],
        }

    # --- inputs ---------------------------------------------------------------
    def check_inputs(self, t):
        """``None`` when the inputs are admissible at ``t``, else a message naming the input.

        Parameters
        ----------
        t : float
            Time the inputs are checked for (named in the message) [s].

        Returns
        -------
        str or None
            ``None``, or a message naming the input, its value and ``t``.
        """
        inp = self.inputs
        msg = check_inputs(self.INPUTS, inp, t)
        if msg:
            return msg
        x = inp[_X]
        if abs(x) > self.p["x_max"]:
            return (f"x = {x:g} m at t = {t:.6g} s: outside the travel of the absorber "
                    f"(|x| <= x_max = {self.p['x_max']:g} m)" + self._inertia_hint())
        return None

    def _inertia_hint(self):
        """What a travel excursion may owe to a large rigid inertia at the input ("" if none).

        A co-simulation hands the vehicle the force of a rigidly driven mass one step
        late (module docstring). Once that mass nears the wheel's, the wheel and the
        mass push each other further at every step and the travel leaves its bounds
        within milliseconds, at any step (measured: the quarter car's 37.5 kg wheel
        with the viscous absorber, ``m_rack`` 32 kg runs, 34 kg diverges at 0.1 ms
        and at 10 us; ``tests/physics/test_inertia_hint.py``). Named from
        :data:`INERTIA_HINT_MASS` on.
        """
        m, what, fix = self._input_inertia()
        if m < INERTIA_HINT_MASS:
            return ""
        return (f"; the absorber drives {m:.4g} kg rigidly with its input ({what}), and a "
                "co-simulation passes that mass's inertia force on one step late: against a "
                f"wheel not much heavier the coupling diverges at any step size; {fix}")

    def _input_inertia(self):
        """``(m, what, fix)`` for :meth:`_inertia_hint`: the mass driven rigidly at the
        input [kg], what it is made of, and the parameter that sets it."""
        what = "the rack and the reflected inertia" if self._trans_rigid_mass() else "the rack"
        return self._m_rigid, what, f"m_rack = {self.p['m_rack']:g} kg"

    # --- evaluation -----------------------------------------------------------
    def _accel(self, v):
        """Acceleration of the rigidly driven parts [m/s^2] seen with input velocity ``v``.

        Evaluated after a step with its own input it is that step's velocity
        jump over the step (``a_last``), so a host reading ``F`` right after
        ``fmi2DoStep`` sees the inertia force the step applied; with a new
        input, the backward difference ``(v - v_ref) / h_prev`` from the input
        sampled before the last step (see :meth:`evaluate`).
        """
        s = self.s
        if v == s["v_in"]:
            return s["a_last"]
        h = s["h_prev"]
        return (v - s["v_ref"]) / h if h > 0.0 else 0.0

    def evaluate(self):
        """Compute the outputs from the current state and inputs (feed-through).

        ``F`` is the mean force over the coming step with these inputs held,
        predicted for a step as long as the last one by advancing a copy of
        the state with the same step function; a :meth:`step` of that length
        with the same inputs then takes the prediction as it is, so the force
        a host applies over the step is the force whose work the core books.
        Before the first step no step length is known and ``F`` is the
        instantaneous force (inertia terms zero).

        Examples
        --------
        >>> from shockfmu.physics.viscous import ViscousAbsorber
        >>> a = ViscousAbsorber(m_rack=2.0)
        >>> a.inputs[a.IN.v] = 0.1
        >>> a.evaluate(); a.step(0.0, 0.01)
        >>> a.inputs[a.IN.v] = 0.2  # the next step's input: F is that step's mean force
        >>> a.evaluate(); F = a.outputs[a.OUT.F]
        >>> round(F, 9)  # c v + m (v - v_prev) / h = 5000 * 0.2 + 2 * 0.1 / 0.01
        1020.0
        >>> E0 = a.s["E_mech"]; a.step(0.01, 0.01)
        >>> round(a.s["E_mech"] - E0, 9) == round(F * 0.2 * 0.01, 9)
        True
        """
        inp = self.inputs
        v = inp[_V]
        R = external_resistance(v, inp[_R_LOAD], inp[_R_JOUNCE], inp[_R_REBOUND])
        f_fric = stribeck(v, *self._friction)
        s = self.s
        h = s["h_prev"]
        self._trial = None
        F = None
        if h > 0.0:
            if not s["seen"] and not self.sampled:
                s["seen"], s["v_seen"] = True, v  # the sample the next step is measured from
            res = self._advance(s["t"], h, v, R, f_fric)
            if not isinstance(res, str):
                self._trial = (s, h, tuple(inp), res)
                F = res[1]
                if s["v_ref"] != s["v_prev"]:
                    # The host held another value than the one it sampled (a step mean):
                    # the rigid masses' jump is measured from its sample (class docstring).
                    F += self._m_rigid * (s["v_prev"] - s["v_ref"]) / h
        elif self.sampled:
            s["v_in"] = v  # before the first step: the ramp starts from the start's sample
        self._write_outputs(v, R, f_fric, F)

    def _write_outputs(self, v, R, f_fric, F_mean=None, record=False):
        """Outputs for input velocity ``v``, load ``R`` and friction ``f_fric``.

        ``F_mean`` is the force to report (the predicted mean of the coming
        step); ``None`` gives the instantaneous force. The electrical outputs
        are the instantaneous values of the current state. ``record`` (after a
        step, with an output delay) first appends the undelayed force and
        voltage at the state's time to the delay history, so the transmission
        force is computed once for both.
        """
        F_tr, i, omega, e_term = self._trans_force(v, R)
        s = self.s
        if F_mean is None:
            # the housing terms: inertia of the rack, friction, hysteresis, offset
            m_rack, F_hyst, F_offset, _ = self._housing
            F = F_tr + (m_rack * self._accel(v) + f_fric + F_hyst * s["z"] + F_offset)
        else:
            F = F_mean
        P_load = i * e_term if i else 0.0  # R i^2, also at an open circuit (i = 0, R = inf)
        if self._housing[3]:
            if record:
                self._record(s["t"], F, e_term)
            F, e_term = self._delayed(s["t"], F, e_term)
        # In place (the FMU layer holds the list), in the order checked by expect_order.
        self.outputs[:_N_OUT] = (F, P_load, e_term, i, omega, s["E_harv"], s["E_mech"],
                                 s["E_loss"])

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
    def _advance(self, t, h, v, R, f_fric):
        """The step from ``t`` over ``h`` with ``v``, ``R`` held, on a copy of the state.

        Every force acts at the held velocity ``v``, so the work of the step is
        ``v J`` with ``J`` the impulse (integral of the force) of the step, and
        ``F = J / h`` is the force whose product with ``v`` is the booked work.
        A rigidly driven mass ``m`` whose velocity jumps by ``dv`` at the
        communication point takes the impulse ``m dv`` at ``v``: work
        ``m dv v``, of which ``m dv^2 / 2`` is the loss of the zero-order
        hold's jump (it vanishes with the step) and the rest its kinetic energy.

        Returns
        -------
        tuple or str
            ``(state, F_mean)`` with the new state dict and the mean force [N]
            of the step, or an error message (the current state untouched).
        """
        old = self.s
        s = dict(old)
        m_rack, F_hyst, F_offset, delayed = self._housing
        if delayed:
            s["hist"] = list(old["hist"])
        self.s = s
        try:
            v_in = v_tr = v  # the input; held over the step unless sampled (see ``sampled``)
            sampled = self.sampled
            if sampled:
                v = 0.5 * (s["v_in"] + v_in)  # the mean of the ramp from the last sample
                f_fric = (stribeck(v, *self._friction) if not self._frictionless
                          else (-0.0 if v < 0.0 else 0.0))
                if self._trans_ramps:
                    v_tr = v
            dv = v - s["v_prev"]
            J_jump = m_rack * dv
            J_tr, E_load, E_loss_tr, msg = self._trans_step(h, v_tr, R)
            if msg:
                return f"{msg} at t = {t:.6g} s"
            # Housing terms with v constant over the step.
            J_fric = f_fric * h
            J_hyst = 0.0
            if F_hyst > 0.0:
                z1, zint = dahl_step(s["z"], v, h, self.p["x_hyst"])
                J_hyst = F_hyst * zint
                s["z"] = z1
            J = J_tr + J_jump + J_fric + J_hyst + F_offset * h
            F_mean = J / h
            s["travel"] += v * h
            s["E_mech"] += F_mean * v * h
            if v_tr != v:  # (sampled) the transmission's forces acted at the sample's v
                s["E_mech"] += J_tr * (v_tr - v)
            s["E_harv"] += E_load
            s["E_loss"] += (E_loss_tr + (J_fric + J_hyst) * v + 0.5 * m_rack * dv * dv)
            # The rigid inertia's acceleration for the force after the step: the jump
            # over the step (for samples the ramp's slope), see the module docstring.
            s["a_last"] = (v_in - s["v_in"] if sampled else dv) / h
            # What the next re-read's inertia term is measured from (evaluate; samples
            # are never marked seen).
            s["v_ref"] = old["v_seen"] if old["seen"] else v_in
            s["seen"] = False
            s["v_prev"] = v
            s["v_in"] = v_in
            s["h_prev"] = h
            s["t"] = t + h
        except (ArithmeticError, ValueError) as exc:
            return f"numerical failure at t = {t:.6g} s: {exc}"
        finally:
            self.s = old
        return s, F_mean

    def step(self, t, h):
        """Advance from ``t`` to ``t + h`` with the inputs held; ``None`` or an error message.

        Afterwards the outputs are the values at ``t + h`` (see the module
        docstring for the force port).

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
        inp = self.inputs
        v = inp[_V]
        # external_resistance and stribeck, written out (the per-step path)
        if v > 0.0 and inp[_R_REBOUND] > 0.0:
            R = inp[_R_REBOUND]
        elif v < 0.0 and inp[_R_JOUNCE] > 0.0:
            R = inp[_R_JOUNCE]
        else:
            R = inp[_R_LOAD]
        f_fric = (stribeck(v, *self._friction) if not self._frictionless
                  else (-0.0 if v < 0.0 else 0.0))
        trial = self._trial
        self._trial = None
        old = self.s
        if trial is not None and trial[0] is old and trial[1] == h and trial[2] == tuple(inp):
            res = trial[3]  # evaluate() took this very step already
            res[0]["t"] = t + h  # the host's time (its grid may round differently)
        else:
            res = self._advance(t, h, v, R, f_fric)
            if isinstance(res, str):
                return res
        new = res[0]  # the outputs after the step are the values at t + h
        out = self.outputs
        saved_outputs = list(out)
        self.s = new
        try:
            self._write_outputs(v, R, f_fric, record=True)
        except (ArithmeticError, ValueError) as exc:
            self.s = old
            out[:] = saved_outputs
            return f"numerical failure at t = {t:.6g} s: {exc}"
        # The sum is finite when every output is (cheap); only when it is not, look
        # closer (finite outputs can still overflow the sum).
        check = sum(out)
        if check - check != 0.0 and not all(math.isfinite(o) for o in out):
            self.s = old
            out[:] = saved_outputs
            return f"non-finite result at t = {t + h:.6g} s (step h = {h:g} s)"
        return None

    def _record(self, t, F, e_term):
        """Append the undelayed force ``F`` and voltage ``e_term`` at ``t`` to the delay history."""
        hist = self.s["hist"]
        hist.append([t, F, e_term])
        keep = t - 2.0 * self.p["t_delay"]
        while len(hist) > 2 and hist[1][0] < keep:
            hist.pop(0)

    # --- subclass hooks (documented in the class docstring) --------------------
    def _trans_rigid_mass(self):
        return 0.0

    _trans_ramps = True
    """With :attr:`sampled`, whether ``_trans_step`` takes the ramp's mean (``True``) or the
    sample's own velocity (a state the transmission locks to the input follows the sample)."""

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
