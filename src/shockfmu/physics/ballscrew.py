"""Ball screw: lead angle, efficiency, dead zone and the ch. 5.2.1 design calculation.

Symbols (thesis ch. 5)
----------------------
lead : advance per revolution [m]; d_p : pitch diameter [m]
theta : lead angle, ``tan(theta) = lead / (pi d_p)``
mu_t : friction coefficient of the screw (nut/shaft) contact
mu_b : friction coefficient of the thrust bearing

Dead zone (ch. 5.2.2): the nut can drive the shaft only if

    tan(theta) > (mu_t + mu_b) / (1 - mu_t mu_b)

i.e. ``theta > rho_t + rho_b`` with friction angles ``rho = atan(mu)``. Inside
the dead zone the mechanism locks whatever the force. Outside, the efficiency
of converting nut force to shaft torque (back-driving) is
``eta = tan(theta - rho_t - rho_b) / tan(theta)``.
"""

import math

from shockfmu.errors import DesignError
from shockfmu.physics.constants import INCH  # noqa: F401 (re-exported: m per in)

LBF = 4.4482216152605  # N per lbf


def lead_angle(lead, d_p):
    """Lead angle [rad] of a screw of ``lead`` [m] and pitch diameter ``d_p`` [m].

    Parameters
    ----------
    lead : float
        Advance per revolution [m].
    d_p : float
        Pitch diameter [m].

    Returns
    -------
    float
        Lead angle ``theta = atan(lead / (pi d_p))`` [rad].
    """
    return math.atan(lead / (math.pi * d_p))


def dead_zone_margin(lead, d_p, mu_t, mu_b):
    """``tan(theta) - (mu_t + mu_b) / (1 - mu_t mu_b)``; > 0 outside the dead zone.

    Parameters
    ----------
    lead : float
        Advance per revolution [m].
    d_p : float
        Pitch diameter [m].
    mu_t : float
        Friction coefficient of the screw contact [-].
    mu_b : float
        Friction coefficient of the thrust bearing [-].

    Returns
    -------
    float
        The margin [-]; ``-inf`` when ``mu_t mu_b >= 1``.
    """
    tan_t, bound = _dead_zone_terms(lead, d_p, mu_t, mu_b)
    return tan_t - bound


def _dead_zone_terms(lead, d_p, mu_t, mu_b):
    """``(tan(theta), (mu_t + mu_b) / (1 - mu_t mu_b))``, the bound ``inf`` when ``mu_t mu_b >= 1``."""
    bound = (mu_t + mu_b) / (1.0 - mu_t * mu_b) if mu_t * mu_b < 1.0 else math.inf
    return math.tan(lead_angle(lead, d_p)), bound


def check_dead_zone(lead, d_p, mu_t, mu_b):
    """Raise :class:`DesignError` when the design is inside the dead zone (ch. 5.2.2).

    Parameters
    ----------
    lead : float
        Advance per revolution [m].
    d_p : float
        Pitch diameter [m].
    mu_t : float
        Friction coefficient of the screw contact [-].
    mu_b : float
        Friction coefficient of the thrust bearing [-].

    Raises
    ------
    DesignError
        When ``tan(theta) <= (mu_t + mu_b) / (1 - mu_t mu_b)``, naming the values.

    Examples
    --------
    The ch. 5 screw (lead 0.2 in, pitch diameter 0.87 in) with rolling
    friction works; with the sliding friction 0.2 used in ch. 5.2.1 it locks:

    >>> check_dead_zone(0.2 * INCH, 0.87 * INCH, 0.01, 0.005)
    >>> check_dead_zone(0.2 * INCH, 0.87 * INCH, 0.2, 0.005)
    Traceback (most recent call last):
    ...
    shockfmu.errors.DesignError: ball screw inside its dead zone: tan(theta) = 0.07317 <= (mu_t + mu_b)/(1 - mu_t mu_b) = 0.2052 with lead = 0.00508 m, d_p = 0.022098 m, mu_t = 0.2, mu_b = 0.005; the nut cannot drive the shaft (thesis ch. 5.2.2)
    """
    tan_t, bound = _dead_zone_terms(lead, d_p, mu_t, mu_b)
    if not tan_t > bound:
        raise DesignError(
            f"ball screw inside its dead zone: tan(theta) = {tan_t:.4g} <= "
            f"(mu_t + mu_b)/(1 - mu_t mu_b) = {bound:.4g} with lead = {lead:g} m, "
            f"d_p = {d_p:g} m, mu_t = {mu_t:g}, mu_b = {mu_b:g}; the nut cannot drive "
            f"the shaft (thesis ch. 5.2.2)")


def backdrive_efficiency(lead, d_p, mu_t, mu_b):
    """Efficiency of nut force -> shaft torque: ``tan(theta - rho_t - rho_b) / tan(theta)``.

    Parameters
    ----------
    lead : float
        Advance per revolution [m].
    d_p : float
        Pitch diameter [m].
    mu_t : float
        Friction coefficient of the screw contact [-].
    mu_b : float
        Friction coefficient of the thrust bearing [-].

    Returns
    -------
    float
        Back-driving efficiency [-] (negative inside the dead zone).
    """
    theta = lead_angle(lead, d_p)
    rho = math.atan(mu_t) + math.atan(mu_b)
    return math.tan(theta - rho) / math.tan(theta)


# --- ch. 5.2.1 design calculation (US customary units, as in the thesis) -----------

def thread_diameters(d, p):
    """Minor and pitch diameters of a 60-degree thread: ``d - 1.299038 p``, ``d - 0.649519 p``.

    Parameters
    ----------
    d : float
        Major diameter (any length unit; the results are in the same) [in or m].
    p : float
        Thread pitch, same unit as ``d`` [in or m].

    Returns
    -------
    tuple of float
        Minor and pitch diameter, in the unit of ``d`` [in or m].

    Examples
    --------
    >>> tuple(round(x, 2) for x in thread_diameters(1.0, 0.2))
    (0.74, 0.87)
    """
    return d - 1.299038 * p, d - 0.649519 * p


def required_life(stroke_in=4.0, strokes_per_cycle=2.0, cycles_per_hour=36000.0,
                  hours_per_day=3.0, days_per_year=365.0, years=6.0):
    """Required travel life [in] (ch. 5.2.1 i).

    Parameters
    ----------
    stroke_in : float
        Stroke [in].
    strokes_per_cycle : float
        Strokes per vibration cycle [-].
    cycles_per_hour : float
        Vibration cycles per hour of driving [1/h].
    hours_per_day : float
        Driving per day [h].
    days_per_year : float
        Driving days per year [1/year].
    years : float
        Service life [year].

    Returns
    -------
    float
        Travel the screw must survive [in].

    Examples
    --------
    >>> required_life()
    1892160000.0
    """
    return stroke_in * strokes_per_cycle * cycles_per_hour * hours_per_day * days_per_year * years


def thrust_load(P_lbf=115.0, mu=0.2):
    """Thrust load on the screw [lbf]: ``F_a = P mu`` (ch. 5.2.1 ii).

    Parameters
    ----------
    P_lbf : float
        Radial load on the nut [lbf].
    mu : float
        Friction coefficient that turns it into thrust [-].

    Returns
    -------
    float
        Thrust load ``F_a`` [lbf].

    Examples
    --------
    >>> round(thrust_load(), 9)
    23.0
    """
    return P_lbf * mu


def rated_dynamic_load(life_in, P_t_lbf, reference_life_in=1.0e6):
    """Rated dynamic axial load [lbf] for the life: ``(Life / 1e6 in)^(1/3) P_t`` (ch. 5.2.1 iii).

    Parameters
    ----------
    life_in : float
        Required travel life [in].
    P_t_lbf : float
        Thrust load [lbf].
    reference_life_in : float
        Travel life at which the rating is given [in].

    Returns
    -------
    float
        Rated dynamic axial load [lbf].

    Examples
    --------
    >>> round(rated_dynamic_load(required_life(), thrust_load()), 1)
    284.5
    """
    return (life_in / reference_life_in) ** (1.0 / 3.0) * P_t_lbf


def screw_rpm(v_in_s, lead_in):
    """Screw speed [rev/min] for a nut speed [in/s] and lead [in]: ``60 v / lead``.

    Parameters
    ----------
    v_in_s : float
        Nut speed [in/s].
    lead_in : float
        Lead [in].

    Returns
    -------
    float
        Screw speed [rev/min].
    """
    return 60.0 * v_in_s / lead_in
