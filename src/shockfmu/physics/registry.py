"""Absorber cores by name (the names of the FMUs and of ``identify``'s variants)."""

from shockfmu.errors import ParameterError
from shockfmu.physics.generator import K_E_150W
from shockfmu.physics.mmr import BallScrewMMRAbsorber, MMRAbsorber
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.physics.unit import check_parameters
from shockfmu.physics.viscous import ViscousAbsorber

ABSORBERS = {
    "rack_pinion": RackPinionAbsorber,
    "mmr": MMRAbsorber,
    "ball_screw_mmr": BallScrewMMRAbsorber,
    "viscous": ViscousAbsorber,
}

# Ch. 3 retrofit design: the 150 W motor of Table 3.1, a roller-guided rack with preload
# (less friction and backlash). Gear ratio and pinion are not given in the thesis: assumed.
PRESETS = {
    "table_2_1": {},
    "retrofit_ch3": {
        "k_e": K_E_150W,
        "k_t": K_E_150W,
        "R_internal": 6.6, "L": 1.0e-3, "J_m": 1.42e-5,
        "k_h": 4.3, "r_pinion": 0.008, "eta": 0.9,
        "F_c": 20.0, "F_s": 25.0, "k_v": 200.0, "f_10": 5.0,
        "B": 0.1e-3, "K_b": 5.0e6, "C_b": 3.0e3,
    },
}


# Absorber parameters for vehicle co-simulation. The rotating parts of the rectifier
# variants reflect to hundreds of kilograms at the input (mmr: m_s = 338 kg, ball screw:
# 574 kg). With an ideal (rigid) clutch that inertia acts between body and wheel as an
# acceleration-dependent force, which an explicit co-simulation step can only pass on one
# step late (added-mass instability with a 40-75 kg wheel). The ch. 4 circuit model has
# the drivetrain stiffness k_s in series (the inductor L = n^2 k_e k_t / k_s, ch. 4.3.2)
# but gives no value: K_c = 5e6 N/m at the input (320 N m/rad at an 8 mm pinion) with
# 2e3 N s/m makes the coupling a spring, stable at 1 ms, and with a 1 ms internal substep
# (the engagement mode's 19 Hz is resolved by the implicit midpoint rule).
VEHICLE_PARAMETERS = {
    "mmr": {"K_c": 5.0e6, "C_c": 2.0e3, "h_max": 1.0e-3},
    "ball_screw_mmr": {"K_c": 5.0e6, "C_c": 2.0e3, "h_max": 1.0e-3},
}


def absorber_class(name):
    """Core class of absorber ``name``.

    Parameters
    ----------
    name : str
        Variant name (``rack_pinion``, ``mmr``, ``ball_screw_mmr``, ``viscous``).

    Returns
    -------
    type
        The core class.

    Raises
    ------
    ParameterError
        For an unknown name, listing the known ones.
    """
    try:
        return ABSORBERS[name]
    except KeyError:
        raise ParameterError(f"variant = {name!r}: must be one of {sorted(ABSORBERS)}") from None


def make(name, **params):
    """Build the core of absorber ``name`` with ``params``.

    Parameters
    ----------
    name : str
        Variant name.
    **params : float
        Parameter values by name, in the units of the variant's ``PARAMETERS`` [SI].

    Returns
    -------
    AbsorberBase
        The core, validated and evaluated at rest.
    """
    return absorber_class(name)(**params)


def parameters(name, overrides=None):
    """Complete parameter dict of ``name`` with ``overrides`` applied (validated).

    Parameters
    ----------
    name : str
        Variant name.
    overrides : mapping of str to float, optional
        Values that replace the defaults, in the declared units [SI].

    Returns
    -------
    dict of str to float
        Every parameter of the variant [SI, as declared].
    """
    return check_parameters(absorber_class(name).PARAMETERS, dict(overrides or {}))


def drivetrain(name, overrides=None):
    """Generator ratio, reflected mass and efficiency of absorber ``name``: the one home.

    The cores compute their drivetrain with the same function
    (``drivetrain(p)`` of the core class, over the formulas of
    :mod:`shockfmu.physics.transmission`), so a fit or a report that needs the
    reflected mass gets the mass the FMU steps with, every inertia included
    (``J_g``, ``J_b`` of the MMR, ``J_screw`` of the ball screw, ``J_G`` of the
    rack-pinion).

    Parameters
    ----------
    name : str
        ``"rack_pinion"``, ``"mmr"`` or ``"ball_screw_mmr"``.
    overrides : dict or None
        Parameter values replacing the defaults.

    Returns
    -------
    n : float
        Generator speed per input speed [rad/m].
    m : float
        Reflected mass [kg]: the driven part ``m_1`` of the rack-pinion (ch. 2),
        the unidirectionally rotating parts ``m_s`` of the rectifiers (ch. 4 eq. 8, ch. 5).
    eta : float
        Transmission efficiency [-].

    Raises
    ------
    ParameterError
        When ``name`` has no geared drivetrain (``viscous``) or a parameter is inadmissible.

    Examples
    --------
    >>> n, m_s, eta = drivetrain("mmr")
    >>> n, round(m_s, 2), eta
    (4875.0, 337.54, 0.65)
    """
    cls = absorber_class(name)
    if not hasattr(cls, "drivetrain"):
        raise ParameterError(f"variant = {name!r}: has no geared drivetrain")
    return cls.drivetrain(parameters(name, overrides))
