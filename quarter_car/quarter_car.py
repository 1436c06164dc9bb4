"""Two-degree-of-freedom quarter car with tire lift-off (standard library only).

Symbols
-------
m_s, m_u : sprung and unsprung mass [kg]
k_s, c_s : suspension spring [N/m] and optional internal damper [N s/m]
k_t, c_t : tire stiffness [N/m] and damping [N s/m]
z_s, z_u : sprung and unsprung displacement from static equilibrium, up positive [m]
z_r, dz_r : road height [m] and its rate [m/s]
F : absorber force [N] (port contract: down on the body, up on the wheel)
W = (m_s + m_u) g : static tire load [N]

Equations
---------
::

    m_s ddz_s = -k_s x - c_s v - F
    m_u ddz_u =  k_s x + c_s v + F + T
    T = max(-W, k_t (z_r - z_u) + c_t (dz_r - dz_u))      (the tire cannot pull)

with ``x = z_s - z_u`` (absorber extension from static) and ``v = dx/dt``.

Integration
-----------
``F`` and ``dz_r`` are held over a communication step (zero-order hold);
the road height is extrapolated linearly from the value at the start of the
step, ``z_r + dz_r tau``, which is exact for the piecewise-linear profiles of
:mod:`quarter_car.road`. The modelDescription says so: ``dz_r`` carries FMI's
``derivative`` attribute naming ``z_r`` (a master that reads it holds ``z_r``
at its value at the start of the step and ``dz_r`` at its mean over it). In
contact and in the air the system is linear, so each step is the exact matrix exponential of the augmented system; lift-off
and touch-down are located inside the step (:mod:`quarter_car.switched`).

Outputs after :meth:`QuarterCar.step` refer to ``t + h`` with ``F`` held and
the road extrapolated; :meth:`QuarterCar.evaluate` recomputes them from the
state and the current inputs (``a_s`` depends on ``F``, ``F_tire_dyn`` on
``z_r`` and ``dz_r``).

Presets
-------
``golden_car``
    IRI reference quarter car (Sayers, Gillespie, Queiroz 1986, World Bank
    Technical Paper 45): per unit sprung mass ``k_s/m_s = 63.3 s^-2``,
    ``c_s/m_s = 6.0 s^-1``, ``k_t/m_s = 653 s^-2``, ``m_u/m_s = 0.15``, scaled
    here to ``m_s = 250 kg`` (a quarter of a 1000 kg sprung mass). The
    internal damper is off (``c_s = 0``) so that the absorber FMU supplies
    the damping; ``golden_car_passive`` keeps ``c_s = 1500 N s/m``.
``suv_suburban_rear``
    Rear corner of the thesis's test vehicle, a 2002 Chevrolet Suburban
    (Table 3.2). The curb weights of Table 3.2 (front 2584 lb, rear 2230 lb)
    add up to the 4814 lb curb weight of the vehicle, so they are axle
    loads: a rear corner carries 2230 lb / 2 = 1115 lb = 505.8 kg. The
    thesis gives no masses or rates; assumed here: unsprung mass 75 kg
    (half the semi-floating solid rear axle with wheel, tire, brake and
    half the links, springs and shocks), so ``m_s = 430.8 kg``; spring rate
    for a 1.4 Hz rear body frequency, ``k_s = m_s (2 pi 1.4)^2 = 33.33 kN/m``
    (190 lb/in at the wheel); tire ``k_t = 280 kN/m`` (light-truck tire
    265/70R16 near its rated pressure), wheel hop ``10.3 Hz``; no tire damping.
"""

import math

from shockfmu.errors import ParameterError
from shockfmu.physics.constants import G_N, LB
from shockfmu.physics.unit import PortedUnit, Var, check_inputs, check_parameters, expect_order

from quarter_car.switched import ContactSystem, WorkLimitError

_GOLDEN_MS = 250.0  # [kg]
PRESETS = {
    "golden_car": {
        "m_s": _GOLDEN_MS,
        "m_u": 0.15 * _GOLDEN_MS,  # 37.5 kg
        "k_s": 63.3 * _GOLDEN_MS,  # 15825 N/m
        "c_s": 0.0,  # the golden car's own 6.0 s^-1 * m_s = 1500 N s/m is supplied by the absorber
        "k_t": 653.0 * _GOLDEN_MS,  # 163250 N/m
        "c_t": 0.0,
    },
    "golden_car_passive": {
        "m_s": _GOLDEN_MS,
        "m_u": 0.15 * _GOLDEN_MS,
        "k_s": 63.3 * _GOLDEN_MS,
        "c_s": 6.0 * _GOLDEN_MS,  # 1500 N s/m
        "k_t": 653.0 * _GOLDEN_MS,
        "c_t": 0.0,
    },
    "suv_suburban_rear": {
        "m_s": 1115.0 * LB - 75.0,  # 430.76 kg: rear corner curb load minus unsprung
        "m_u": 75.0,
        "k_s": (1115.0 * LB - 75.0) * (2.0 * math.pi * 1.4) ** 2,  # 33.33 kN/m, 1.4 Hz
        "c_s": 0.0,
        "k_t": 280.0e3,
        "c_t": 0.0,
    },
}


class QuarterCar(PortedUnit):
    """Quarter-car vehicle unit; see :mod:`shockfmu.physics.unit` for the protocol.

    Parameters
    ----------
    m_s, m_u : float
        Sprung and unsprung mass [kg].
    k_s : float
        Suspension spring rate at the wheel [N/m].
    c_s : float
        Internal passive damper [N s/m] (0: the absorber unit damps).
    k_t, c_t : float
        Tire stiffness [N/m] and damping [N s/m].
    z_s0, z_u0 : float
        Initial displacements from static equilibrium [m] (at rest).
    h_max : float
        Longest internal substep [s]; longer communication steps are split.

    Examples
    --------
    >>> car = QuarterCar(**PRESETS["golden_car"])
    >>> car.inputs[IN.F] = 100.0            # push the body down
    >>> car.step(0.0, 1e-3) is None
    True
    >>> car.outputs[OUT.x] < 0.0            # the absorber is compressed
    True
    """

    NAME = "quarter_car"
    DESCRIPTION = "Two-degree-of-freedom quarter car with tire lift-off (absorber force as input)"
    PARAMETERS = (
        Var("m_s", "kg", "Sprung mass of the corner", PRESETS["golden_car"]["m_s"],
            min=0.0, strict_min=True),
        Var("m_u", "kg", "Unsprung mass (wheel, tire, brake, share of the links)",
            PRESETS["golden_car"]["m_u"], min=0.0, strict_min=True),
        Var("k_s", "N/m", "Suspension spring rate at the wheel", PRESETS["golden_car"]["k_s"],
            min=0.0),
        Var("c_s", "N.s/m", "Internal passive damper (0: the absorber unit supplies damping)",
            0.0, min=0.0),
        Var("k_t", "N/m", "Tire vertical stiffness", PRESETS["golden_car"]["k_t"],
            min=0.0, strict_min=True),
        Var("c_t", "N.s/m", "Tire vertical damping", 0.0, min=0.0),
        Var("z_s0", "m", "Initial sprung displacement from static equilibrium", 0.0),
        Var("z_u0", "m", "Initial unsprung displacement from static equilibrium", 0.0),
        Var("h_max", "s", "Longest internal substep (longer communication steps are split)",
            1.0e-3, min=0.0, strict_min=True),
    )
    INPUTS = (
        Var("z_r", "m", "Road height under the tire", 0.0),
        Var("dz_r", "m/s", "Rate of the road height under the tire", 0.0,
            derivative_of="z_r"),
        Var("F", "N", "Absorber force: down on the body, up on the wheel when positive", 0.0),
    )
    OUTPUTS = (
        Var("x", "m", "Absorber extension from the static position (z_s - z_u)"),
        Var("v", "m/s", "Rate of extension of the absorber"),
        Var("a_s", "m/s2", "Vertical acceleration of the sprung mass", depends_on=("F",)),
        Var("F_tire_dyn", "N", "Dynamic tire force (total minus static; >= -static load)",
            depends_on=("z_r", "dz_r")),
        Var("travel", "m", "Suspension travel from static (equal to x)"),
        Var("z_s", "m", "Sprung displacement from static equilibrium"),
        Var("z_u", "m", "Unsprung displacement from static equilibrium"),
        Var("dz_s", "m/s", "Vertical velocity of the sprung mass (for skyhook control)"),
    )

    def __init__(self, **params):
        self.p = p = check_parameters(self.PARAMETERS, params)
        self.W = (p["m_s"] + p["m_u"]) * G_N
        self._k = (p["k_t"], p["c_t"], self.W, p["h_max"])
        self._o = (p["k_t"], p["c_t"], self.W, p["k_s"], p["c_s"], p["m_s"])
        try:
            self.sys = ContactSystem(
                masses=(p["m_s"], p["m_u"]),
                springs=((p["k_s"], (1.0, -1.0)),),
                dampers=((p["c_s"], (1.0, -1.0)),),
                absorbers=((1.0, -1.0),),
                tires=((1, p["k_t"], p["c_t"], self.W),),
                h_max=p["h_max"],
            )
        except WorkLimitError as exc:
            raise ParameterError(str(exc)) from None
        self.inputs = [v.start for v in self.INPUTS]
        self.outputs = [0.0] * len(self.OUTPUTS)
        self._h = None  # step of the compiled propagators
        self._h_prev = None  # previous step
        self.reset()

    # --- state ------------------------------------------------------------------
    def reset(self):
        """Return to the initial state: at rest, displaced by ``z_s0``, ``z_u0``."""
        p = self.p
        self.t = 0.0
        # y = [z_s, z_u, dz_s, dz_u, r] (positions, rates, road; see quarter_car.switched)
        self.y = (p["z_s0"], p["z_u0"], 0.0, 0.0, self.inputs[_Z_R])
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
                "h_last": self.sys._h_last}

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
        z_r, dz_r, F = self.inputs  # (the order is checked at import: expect_order)
        z_s, z_u, dz_s, dz_u, _ = self.y
        self._outputs(z_s, z_u, dz_s, dz_u, z_r, dz_r, F)

    def _outputs(self, z_s, z_u, dz_s, dz_u, z_r, dz_r, F):
        k_t, c_t, W, k_s, c_s, m_s = self._o
        x = z_s - z_u
        v = dz_s - dz_u
        T = k_t * (z_r - z_u) + c_t * (dz_r - dz_u)
        # One slice in the declared order (checked at import: expect_order).
        self.outputs[:_N_OUT] = (x, v, (-k_s * x - c_s * v - F) / m_s, T if T > -W else -W, x,
                                 z_s, z_u, dz_s)

    # --- stepping ---------------------------------------------------------------
    def _cache(self, h):
        """Propagators of contact and flight at step ``h`` (compiled functions)."""
        h = float(h)
        self._h = h
        self._fc = self.sys.phi(1, h)[1]
        self._ff = self.sys.phi(0, h)[1]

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
        z_r, dz_r, F = self.inputs  # (the order is checked at import: expect_order)
        z_s, z_u, dz_s, dz_u, _ = self.y
        k_t, c_t, W, h_max = self._k
        if h != self._h:
            if not h > 0.0 or not math.isfinite(h):
                return f"step h = {h!r} s at t = {t:.6g} s: must be > 0"
            if h <= h_max and h == self._h_prev:  # the step repeats: compile its propagator
                self._cache(h)
            self._h_prev = h
        try:
            switches = 0
            if h == self._h:
                if W + k_t * (z_r - z_u) + c_t * (dz_r - dz_u) >= 0.0:
                    y1 = self._fc(z_s, z_u, dz_s, dz_u, z_r, F, dz_r, 1.0)
                    if W + k_t * (y1[4] - y1[1]) + c_t * (dz_r - y1[3]) < 0.0:
                        y1, switches = self.sys.advance((z_s, z_u, dz_s, dz_u, z_r),
                                                        (F, dz_r, 1.0), h)
                else:
                    y1 = self._ff(z_s, z_u, dz_s, dz_u, z_r, F, dz_r, 1.0)
                    if W + k_t * (y1[4] - y1[1]) + c_t * (dz_r - y1[3]) > 0.0:
                        y1, switches = self.sys.advance((z_s, z_u, dz_s, dz_u, z_r),
                                                        (F, dz_r, 1.0), h)
            else:
                y1, switches = self.sys.advance((z_s, z_u, dz_s, dz_u, z_r), (F, dz_r, 1.0), h)
        except WorkLimitError as exc:
            return f"at t = {t:.6g} s: {exc}"
        z_s, z_u, dz_s, dz_u, r = y1
        check = z_s + z_u + dz_s + dz_u
        if check - check != 0.0:  # inf or nan
            return f"non-finite vehicle state at t = {t + h:.6g} s (step h = {h:g} s)"
        self.y = y1
        if switches:
            self.switches += switches
        self.t = t + h
        self._outputs(z_s, z_u, dz_s, dz_u, r, dz_r, F)
        return None


#: Positions of the quarter car's inputs and outputs (generated from its declarations).
IN, OUT = QuarterCar.IN, QuarterCar.OUT
_Z_R = int(IN.z_r)
# The hot path unpacks the inputs and writes the outputs in one slice, in this order.
expect_order(IN, "z_r", "dz_r", "F")
_N_OUT = expect_order(OUT, "x", "v", "a_s", "F_tire_dyn", "travel", "z_s", "z_u", "dz_s")


def preset(name, **overrides):
    """Parameters of a named preset, with overrides.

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

    Examples
    --------
    >>> preset("golden_car", c_s=1500.0)["c_s"]
    1500.0
    """
    if name not in PRESETS:
        raise ParameterError(f"preset = {name!r}: must be one of {sorted(PRESETS)}")
    out = dict(PRESETS[name])
    out.update(overrides)
    return out
