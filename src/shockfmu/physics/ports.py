"""The absorber port contract shared by every variant.

| port        | unit | meaning                                                        |
|-------------|------|----------------------------------------------------------------|
| ``x``       | m    | extension from the static position (sprung minus unsprung)     |
| ``v``       | m/s  | rate of extension; ``v > 0`` rebound, ``v < 0`` jounce         |
| ``R_load``  | ohm  | external electrical load, settable every communication step    |
| ``R_jounce``| ohm  | load in jounce (``v < 0``) of the asymmetric circuit (Fig. 3.11); 0 = use ``R_load`` |
| ``R_rebound``| ohm | load in rebound (``v > 0``); 0 = use ``R_load``                |
| ``F``       | N    | force the absorber resists with; ``F * v > 0`` is power in     |

Outputs that depend directly on inputs (feed-through) name them in
``depends_on`` so that the modelDescription declares the dependency.

The positions of the ports are generated from these declarations
(:func:`~shockfmu.physics.unit.port_index`): :data:`ABSORBER_IN` and
:data:`ABSORBER_OUT` here, ``U.IN`` / ``U.OUT`` on every unit class. Code
names a port by them (``core.inputs[ABSORBER_IN.v]``), never by a number.
"""

from shockfmu.physics.unit import Var, port_index

DIRECT = ("x", "v", "R_load", "R_jounce", "R_rebound")


def absorber_inputs(R_load_start):
    """Input declaration of every absorber (same names, units and ranges).

    Parameters
    ----------
    R_load_start : float
        Start value of the ``R_load`` input, the variant's default load [ohm].

    Returns
    -------
    tuple of Var
        ``x``, ``v``, ``R_load``, ``R_jounce``, ``R_rebound`` (the port contract's inputs).
    """
    return (
        Var("x", "m", "Extension of the absorber from its static position", 0.0),
        Var("v", "m/s", "Rate of extension of the absorber (positive in rebound)", 0.0),
        Var("R_load", "ohm", "External electrical load resistance (inf: open circuit)",
            R_load_start, min=0.0, strict_min=True, inf_ok=True),
        Var("R_jounce", "ohm",
            "Load in jounce (v < 0) of the asymmetric circuit; 0 selects R_load", 0.0, min=0.0,
            inf_ok=True),
        Var("R_rebound", "ohm",
            "Load in rebound (v > 0) of the asymmetric circuit; 0 selects R_load", 0.0, min=0.0,
            inf_ok=True),
    )


ABSORBER_OUTPUTS = (
    Var("F", "N", "Force the absorber resists with (F*v > 0 is power into the absorber)",
        depends_on=DIRECT),
    Var("P_load", "W", "Electrical power into the external load", min=0.0, depends_on=DIRECT),
    Var("V_gen", "V", "Generator terminal voltage (across the external load)", depends_on=DIRECT),
    Var("I_gen", "A", "Generator current (positive when the generator turns forward)",
        depends_on=DIRECT),
    Var("omega_gen", "rad/s", "Generator shaft speed", depends_on=DIRECT),
    Var("E_harvested", "J", "Cumulative electrical energy delivered to the external load",
        min=0.0),
    Var("E_mech", "J", "Cumulative mechanical energy into the absorber (integral of F*v)"),
    Var("E_loss", "J", "Cumulative energy dissipated inside the absorber "
        "(friction, gears, copper, contact)"),
)

#: Positions of the absorber inputs (generated from :func:`absorber_inputs`).
ABSORBER_IN = port_index(absorber_inputs(0.0), "AbsorberIn")
#: Positions of the absorber outputs (generated from :data:`ABSORBER_OUTPUTS`).
ABSORBER_OUT = port_index(ABSORBER_OUTPUTS, "AbsorberOut")


def external_resistance(v, R_load, R_jounce, R_rebound):
    """Load resistance seen in the current direction of motion (Fig. 3.11).

    Parameters
    ----------
    v : float
        Rate of extension [m/s].
    R_load, R_jounce, R_rebound : float
        Loads [ohm]; a direction load of 0 selects ``R_load``.

    Returns
    -------
    float
        Resistance [ohm] of the branch that conducts.
    """
    if v > 0.0 and R_rebound > 0.0:
        return R_rebound
    if v < 0.0 and R_jounce > 0.0:
        return R_jounce
    return R_load
