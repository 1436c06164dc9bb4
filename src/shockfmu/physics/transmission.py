"""Motion transmissions: rack-pinion, bevel gears, planetary gearhead, ball screw.

Symbols (thesis ch. 2.2.1 and ch. 4.3.1)
-----------------------------------------
r_pinion : pinion radius [m]; ``omega_pin = v / r``
k_h : planetary gearhead ratio [-]; ``omega_m = k_h omega_pin``
k_b : bevel gear ratio [-] (1 in ch. 2)
eta : overall transmission efficiency [-]
lead : ball-screw lead [m/rev]; ``omega = 2 pi v / lead``

Generator speed per unit rack speed (ch. 4 ``i_t = k_h k_b / r``)::

    n = k_h k_b / r                      (rack-pinion)
    n = 2 pi k_h / lead                  (ball screw, gearhead optional)

Equivalent (reflected) masses at the rack::

    m_1 = (J_G + J_m k_h^2 k_b^2) / (r^2 eta)            ch. 2, driven part (k_b = 1 there)
    m_s = (J_m k_h^2 k_b^2 + J_g k_b^2 + J_b) / r^2       ch. 4 eq. 8
    m_s = (J_m k_h^2 + J_screw) (2 pi / lead)^2          ch. 5, ball screw

Generator damping at the input (ch. 2 eq. 10, ch. 4 ``c_g``), ``L = 0``::

    c_g = n^2 k_t k_e / (eta R_tot)

These are the only homes of the formulas: the cores, ``identify`` and the
controller defaults call them.
"""

import math


def rack_pinion_ratio(k_h, k_b, r_pinion):
    """Generator speed per rack speed [rad/m]: ``k_h k_b / r``.

    Parameters
    ----------
    k_h : float
        Planetary gearhead ratio [-].
    k_b : float
        Bevel gear ratio [-].
    r_pinion : float
        Pinion radius [m].

    Returns
    -------
    float
        ``n = k_h k_b / r`` [rad/m].
    """
    return k_h * k_b / r_pinion


def ball_screw_ratio(lead, k_h=1.0):
    """Generator speed per nut speed [rad/m]: ``2 pi k_h / lead``.

    Parameters
    ----------
    lead : float
        Ball-screw lead [m/rev].
    k_h : float
        Gearhead ratio after the screw [-] (1: none).

    Returns
    -------
    float
        ``n = 2 pi k_h / lead`` [rad/m].
    """
    return 2.0 * math.pi / lead * k_h  # (2 pi / lead first: the order the core always used)


def driven_mass_ch2(J_G, J_m, k_h, r_pinion, eta, k_b=1.0):
    """Equivalent mass of the driven part of the rack-pinion absorber (ch. 2) [kg].

    Parameters
    ----------
    J_G : float
        Inertia of pinion, bevel gears, coupler and shafts [kg m^2].
    J_m : float
        Inertia of rotor and gearhead [kg m^2].
    k_h : float
        Planetary gearhead ratio [-].
    r_pinion : float
        Pinion radius [m].
    eta : float
        Transmission efficiency [-].
    k_b : float
        Bevel gear ratio [-] (1 in ch. 2).

    Returns
    -------
    float
        ``m_1 = (J_G + J_m k_h^2 k_b^2) / (r^2 eta)`` [kg].

    Examples
    --------
    >>> round(driven_mass_ch2(2.0e-4, 1.45e-4, 9.0, 0.0075, 0.85), 2)
    249.83
    """
    return (J_G + J_m * k_h ** 2 * k_b ** 2) / (r_pinion ** 2 * eta)


def flywheel_mass_ch4(J_m, J_g, J_b, k_h, k_b, r_pinion):
    """Equivalent mass of the unidirectionally rotating parts of the rack-pinion MMR (ch. 4 eq. 8).

    Parameters
    ----------
    J_m : float
        Inertia of rotor and gearhead [kg m^2].
    J_g : float
        Inertia of the planetary gearhead, input side [kg m^2].
    J_b : float
        Inertia of the two large bevel gears [kg m^2].
    k_h : float
        Planetary gearhead ratio [-].
    k_b : float
        Bevel gear ratio [-].
    r_pinion : float
        Pinion radius [m].

    Returns
    -------
    float
        ``m_s = (J_m k_h^2 k_b^2 + J_g k_b^2 + J_b) / r^2`` [kg].

    Examples
    --------
    The ch. 4 prototype defaults of :class:`~shockfmu.physics.mmr.MMRAbsorber`:

    >>> round(flywheel_mass_ch4(1.42e-5, 1.0e-6, 2.0e-6, 26.0, 1.5, 0.008), 1)
    337.5
    """
    return (J_m * k_h ** 2 * k_b ** 2 + J_g * k_b ** 2 + J_b) / r_pinion ** 2


def flywheel_mass_ball_screw(J_m, J_screw, k_h, lead):
    """Equivalent mass of the rotating parts of the ball-screw MMR at the nut (ch. 5) [kg].

    Parameters
    ----------
    J_m : float
        Inertia of rotor and gearhead [kg m^2].
    J_screw : float
        Inertia of screw shaft and coupling [kg m^2].
    k_h : float
        Gearhead ratio between screw and generator [-].
    lead : float
        Lead of the screw [m] (advance per revolution).

    Returns
    -------
    float
        ``m_s = (J_m k_h^2 + J_screw) (2 pi / lead)^2`` [kg].

    Examples
    --------
    The ch. 5.2.1 screw (0.2 in lead) with the defaults of
    :class:`~shockfmu.physics.mmr.BallScrewMMRAbsorber`:

    >>> round(flywheel_mass_ball_screw(1.42e-5, 2.0e-5, 5.0, 0.2 * 0.0254), 1)
    573.7
    """
    g = 2.0 * math.pi / lead
    return (J_m * k_h ** 2 + J_screw) * g * g


def generator_damping_at_input(n, k_t, k_e, eta, R_tot):
    """Damping of the generator seen at the input [N s/m] (``L = 0``).

    Parameters
    ----------
    n : float
        Generator speed per unit input speed [rad/m] (:func:`rack_pinion_ratio`,
        :func:`ball_screw_ratio`).
    k_t : float
        Torque constant [N m/A].
    k_e : float
        Back-EMF constant [V s/rad].
    eta : float
        Transmission efficiency [-].
    R_tot : float
        Total circuit resistance [ohm], internal plus external; ``inf`` for an
        open circuit (no damping). ``R_tot = 1`` gives the generator constant
        ``k_g = n^2 k_t k_e / eta`` [N s ohm/m] of ``c_g = k_g / R_tot``.

    Returns
    -------
    float
        ``c_g = n^2 k_t k_e / (eta R_tot)`` [N s/m].

    Examples
    --------
    Table 2.1 (``n = 9 / 7.5 mm``) with the 1 ohm load (``R_tot = 1.8 ohm``):

    >>> round(generator_damping_at_input(1200.0, 0.055, 0.07, 0.85, 1.8))
    3624
    """
    return n * n * k_t * k_e / (eta * R_tot)


def equivalent_damping(k_h, k_t, k_e, r_pinion, eta, R, k_v=0.0):
    """Equivalent damping coefficient of ch. 2 eq. (10) [N s/m].

    ``C_eq = k_h^2 k_t k_e / (r^2 eta R) + k_v`` with ``R`` the total circuit
    resistance (internal + external).

    Parameters
    ----------
    k_h : float
        Planetary gearhead ratio [-] (bevel ratio 1, as in ch. 2).
    k_t : float
        Torque constant [N m/A].
    k_e : float
        Back-EMF constant [V s/rad].
    r_pinion : float
        Pinion radius [m].
    eta : float
        Transmission efficiency [-].
    R : float
        Total circuit resistance [ohm].
    k_v : float
        Viscous friction of casing and guides [N s/m].

    Returns
    -------
    float
        ``C_eq`` [N s/m].

    Examples
    --------
    Table 2.1 with the 1 ohm load (R = 1.8 ohm):

    >>> round(equivalent_damping(9.0, 0.055, 0.07, 0.0075, 0.85, 1.8))
    3624
    """
    return generator_damping_at_input(rack_pinion_ratio(k_h, 1.0, r_pinion), k_t, k_e, eta,
                                      R) + k_v


def virtual_stiffness(m_eq, omega):
    """Negative "virtual stiffness" of an inertia under sine motion: ``K_eq = -m_eq omega^2``.

    Parameters
    ----------
    m_eq : float
        Equivalent mass [kg].
    omega : float
        Angular frequency of the motion [rad/s].

    Returns
    -------
    float
        ``K_eq`` [N/m].
    """
    return -m_eq * omega * omega
