"""Electrical load and controller units: they set an absorber's ``R_load`` over FMI.

* :class:`ConstantLoad` -- a resistor (output ``R_load``).
* :class:`AsymmetricLoad` -- the jounce/rebound circuit of thesis ch. 3.3.2
  (Fig. 3.11): outputs ``R_jounce`` and ``R_rebound`` for the absorber's
  direction inputs.
* :class:`SkyhookController` -- semi-active skyhook: from the body velocity
  ``dz_s`` and the absorber's rate of extension ``v`` it asks for the force
  ``c_sky dz_s`` where a passive damper can give it (``dz_s v > 0``), and sets
  the load resistance that gives that damping,
  ``c(R) = k_g / (R_internal + R) + c_0`` (ch. 2 eq. 10 with
  ``k_g = k_h^2 k_t k_e / (r^2 eta)``), within ``[R_min, R_max]``. The
  defaults are derived from those of the default MMR absorber
  (:func:`mmr_skyhook_defaults`): ``k_g = n^2 k_t k_e / eta`` (``n = 4875
  rad/m``, 6.918e5 N s ohm/m) while its clutch is engaged, its
  ``R_internal = 6.6 ohm`` and its casing damping ``k_v`` as ``c_0``.
"""

from shockfmu.errors import ParameterError
from shockfmu.physics.mmr import MMRAbsorber
from shockfmu.physics.transmission import generator_damping_at_input, rack_pinion_ratio
from shockfmu.physics.unit import PortedUnit, Var, check_inputs, check_parameters


def mmr_skyhook_defaults(parameters=None):
    """Skyhook constants of an MMR absorber: ``k_g``, ``c_0`` and ``R_internal``.

    Parameters
    ----------
    parameters : dict or None
        Parameters of :class:`~shockfmu.physics.mmr.MMRAbsorber` (missing ones
        take its defaults).

    Returns
    -------
    dict
        ``k_g`` [N s ohm/m], the generator constant ``n^2 k_t k_e / eta`` with
        ``c = k_g / (R_internal + R)`` while the clutch is engaged; ``c_0``
        [N s/m], the casing damping ``k_v`` (what is left with the circuit
        open); ``R_internal`` [ohm].

    Examples
    --------
    >>> d = mmr_skyhook_defaults()
    >>> round(d["k_g"], -2), d["c_0"], d["R_internal"]
    (691800.0, 100.0, 6.6)
    """
    p = check_parameters(MMRAbsorber.PARAMETERS, dict(parameters or {}))
    n = rack_pinion_ratio(p["k_h"], p["k_b"], p["r_pinion"])
    return {"k_g": generator_damping_at_input(n, p["k_t"], p["k_e"], p["eta"], 1.0),
            "c_0": p["k_v"], "R_internal": p["R_internal"]}


_MMR = mmr_skyhook_defaults()


class _StatelessUnit(PortedUnit):
    """Units whose outputs are functions of inputs and parameters only."""

    INPUTS = ()
    OUTPUTS = ()
    PARAMETERS = ()

    def __init__(self, **params):
        self.p = check_parameters(self.PARAMETERS, params)
        self._validate()
        self.inputs = [v.start for v in self.INPUTS]
        self.outputs = [0.0] * len(self.OUTPUTS)
        self.evaluate()

    def _validate(self):
        pass

    def reset(self):
        """Nothing to reset."""
        self.evaluate()

    def check_inputs(self, t):
        """``None`` or a message naming the inadmissible input."""
        return check_inputs(self.INPUTS, self.inputs, t)

    def step(self, t, h):
        """Outputs follow the inputs; nothing to integrate."""
        self.evaluate()
        return None

    def get_state(self):
        """Inputs and outputs are the whole state."""
        return {"inputs": list(self.inputs), "outputs": list(self.outputs)}

    def set_state(self, state):
        """Restore inputs and outputs."""
        self.inputs[:] = state["inputs"]
        self.outputs[:] = state["outputs"]


class ConstantLoad(_StatelessUnit):
    """A resistor on the generator."""

    NAME = "load_constant"
    DESCRIPTION = "Constant resistive load of a regenerative absorber"
    PARAMETERS = (Var("R", "ohm", "Load resistance", 10.0, min=0.0, strict_min=True),)
    OUTPUTS = (Var("R_load", "ohm", "Load resistance seen by the absorber"),)

    def evaluate(self):
        """``R_load = R``."""
        self.outputs[_CONSTANT_R] = self.p["R"]


class AsymmetricLoad(_StatelessUnit):
    """Jounce/rebound circuit of Fig. 3.11: R_1 conducts in one direction, R_2 in the other.

    The parameters carry the thesis's names ``R_1``, ``R_2`` because FMI forbids a
    parameter and an output of the same name.
    """

    NAME = "load_asymmetric"
    DESCRIPTION = "Asymmetric jounce/rebound load circuit (thesis Fig. 3.11)"
    PARAMETERS = (
        Var("R_1", "ohm", "Load in jounce (compression), R_1 of Fig. 3.11", 10.0, min=0.0,
            strict_min=True),
        Var("R_2", "ohm", "Load in rebound (extension), R_2 of Fig. 3.11", 100.0, min=0.0,
            strict_min=True),
    )
    OUTPUTS = (
        Var("R_jounce", "ohm", "Load in jounce for the absorber's R_jounce input"),
        Var("R_rebound", "ohm", "Load in rebound for the absorber's R_rebound input"),
    )

    def evaluate(self):
        """The two branch resistances."""
        o = self.outputs
        o[_JOUNCE] = self.p["R_1"]
        o[_REBOUND] = self.p["R_2"]


class SkyhookController(_StatelessUnit):
    """Semi-active skyhook control through the load resistance."""

    NAME = "skyhook"
    DESCRIPTION = "Semi-active skyhook controller setting a regenerative absorber's R_load"
    PARAMETERS = (
        Var("c_sky", "N.s/m", "Skyhook damping coefficient", 3000.0, min=0.0),
        Var("k_g", "N.s.ohm/m", "Generator constant of the absorber: c = k_g/(R_internal+R) + c_0",
            _MMR["k_g"], min=0.0, strict_min=True),
        Var("c_0", "N.s/m", "Damping of the absorber with the circuit open", _MMR["c_0"],
            min=0.0),
        Var("R_internal", "ohm", "Internal resistance of the absorber's generator",
            _MMR["R_internal"], min=0.0),
        Var("R_min", "ohm", "Smallest load the circuit can set", 1.0, min=0.0, strict_min=True),
        Var("R_max", "ohm", "Largest load the circuit can set", 1000.0, min=0.0,
            strict_min=True),
    )
    INPUTS = (
        Var("dz_s", "m/s", "Absolute vertical velocity of the body above the absorber"),
        Var("v", "m/s", "Rate of extension of the absorber"),
    )
    OUTPUTS = (Var("R_load", "ohm", "Load resistance to apply", depends_on=("dz_s", "v")),)

    def _validate(self):
        p = self.p
        if p["R_min"] > p["R_max"]:
            raise ParameterError(f"R_min = {p['R_min']:g} ohm > R_max = {p['R_max']:g} ohm")

    def resistance_for(self, c):
        """Load resistance [ohm] that gives damping ``c`` [N s/m], clipped to the range.

        Parameters
        ----------
        c : float
            Wanted damping at the rod [N s/m].

        Returns
        -------
        float
            Load resistance between ``R_min`` and ``R_max`` [ohm]; ``R_max`` when ``c`` is at or
            below the open-circuit damping ``c_0``.
        """
        p = self.p
        if c <= p["c_0"]:
            return p["R_max"]
        R = p["k_g"] / (c - p["c_0"]) - p["R_internal"]
        return min(max(R, p["R_min"]), p["R_max"])

    def evaluate(self):
        """Skyhook law: ``c = c_sky dz_s / v`` when ``dz_s v > 0``, else the softest setting."""
        inp = self.inputs
        dz_s, v = inp[_SKY_DZ_S], inp[_SKY_V]
        if dz_s * v > 0.0:
            self.outputs[_SKY_R] = self.resistance_for(self.p["c_sky"] * dz_s / v)
        else:
            self.outputs[_SKY_R] = self.p["R_max"]


# Port positions of the hot path (generated from the declarations above).
_CONSTANT_R = int(ConstantLoad.OUT.R_load)
_JOUNCE, _REBOUND = int(AsymmetricLoad.OUT.R_jounce), int(AsymmetricLoad.OUT.R_rebound)
_SKY_DZ_S, _SKY_V = int(SkyhookController.IN.dz_s), int(SkyhookController.IN.v)
_SKY_R = int(SkyhookController.OUT.R_load)
