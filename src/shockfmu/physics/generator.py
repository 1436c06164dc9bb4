"""DC machine used as a generator (thesis ch. 2.2.1, 3.2.1, 4.3.1).

Symbols
-------
k_e : back-EMF constant [V s/rad], ``V_ef = k_e omega``
k_t : torque constant [N m/A], ``tau = k_t i``
R_internal : coil resistance [ohm]
L : coil inductance [H], ``V_ef - L di/dt - i (R_internal + R_ext) = 0``
J_m : rotor (+ gearhead) inertia [kg m^2]

With the inductance neglected the generator is a rotational damper
``c_m = k_t k_e / R`` (ch. 2 eq. for c_m, ``R = R_internal + R_ext``).

Motor-rated vs generator-rated power (ch. 3.2.1, eq. 3): at nominal speed and
current a motor rated ``P_m = U_m I_n`` delivers as a generator only
``P_g = P_m - 2 I_n^2 r_i``.
"""

import math


def generator_damping(k_t, k_e, R):
    """Rotational damping coefficient of the generator [N m s/rad]: ``c_m = k_t k_e / R``.

    Parameters
    ----------
    k_t : float
        Torque constant [N m/A].
    k_e : float
        Back-EMF constant [V s/rad].
    R : float
        Total circuit resistance (coil plus load) [ohm].

    Returns
    -------
    float
        Damping coefficient ``c_m`` [N m s/rad].

    Examples
    --------
    >>> round(generator_damping(0.055, 0.07, 1.8), 6)
    0.002139
    """
    return k_t * k_e / R


def generator_rated_power(U_m, I_n, r_i):
    """Output power [W] of a DC motor used as a generator at its nominal point.

    Parameters
    ----------
    U_m : float
        Nominal (motor) voltage [V].
    I_n : float
        Nominal current [A].
    r_i : float
        Internal resistance [ohm].

    Returns
    -------
    float
        ``P_g = U_m I_n - 2 I_n^2 r_i`` [W] (thesis ch. 3 eq. 3).

    Examples
    --------
    The 150 W motor of Table 3.1 (48 V, 1.38 A, 6.6 ohm):

    >>> round(generator_rated_power(48.0, 1.38, 6.6), 1)
    41.1
    """
    return U_m * I_n - 2.0 * I_n * I_n * r_i


def generator_rated_voltage(U_m, I_n, r_i):
    """Terminal voltage [V] as a generator at nominal speed and current: ``U_m - 2 I_n r_i``.

    Parameters
    ----------
    U_m : float
        Nominal (motor) voltage [V].
    I_n : float
        Nominal current [A].
    r_i : float
        Internal resistance [ohm].

    Returns
    -------
    float
        Terminal voltage ``U_m - 2 I_n r_i`` [V].
    """
    return U_m - 2.0 * I_n * r_i


def back_emf_constant_from_rating(U_m, I_n, r_i, n_rpm):
    """Back-EMF constant [V s/rad] from a motor rating: ``(U_m - I_n r_i) / omega_n``.

    Parameters
    ----------
    U_m : float
        Nominal (motor) voltage [V].
    I_n : float
        Nominal current [A].
    r_i : float
        Internal resistance [ohm].
    n_rpm : float
        Nominal speed [rev/min].

    Returns
    -------
    float
        Back-EMF constant ``k_e`` [V s/rad].

    Examples
    --------
    The 150 W motor of Table 3.1 (48 V, 1.38 A, 6.6 ohm, 2700 rpm):

    >>> round(back_emf_constant_from_rating(48.0, 1.38, 6.6, 2700.0), 4)
    0.1376
    """
    return (U_m - I_n * r_i) / (n_rpm * 2.0 * math.pi / 60.0)


def generator_energy_split(R, R_internal, k_t, k_e, eta, int_i2, P_shaft_i):
    """Split the generator's energy over a segment into load and losses.

    Parameters
    ----------
    R : float
        External load [ohm]; ``inf`` for an open circuit (no current, nothing
        into the load).
    R_internal : float
        Coil resistance [ohm].
    k_t : float
        Torque constant [N m/A].
    k_e : float
        Back-EMF constant [V s/rad].
    eta : float
        Transmission efficiency [-].
    int_i2 : float
        Integral of the squared current over the segment [A^2 s].
    P_shaft_i : float
        Integral of ``n i v`` over the segment [A m] (``n`` the generator speed
        per input speed, ``v`` the speed at the input of the gears).

    Returns
    -------
    E_load : float
        Energy into the external load ``R int i^2`` [J].
    E_loss : float
        Copper loss ``R_internal int i^2``, gear loss
        ``(1/eta - 1) k_t P_shaft_i`` and the electromechanical conversion term
        ``(k_t - k_e) P_shaft_i`` (negative when ``k_t < k_e``) [J].

    Examples
    --------
    >>> E_load, E_loss = generator_energy_split(10.0, 1.0, 0.1, 0.1, 0.5, 2.0, 3.0)
    >>> E_load, round(E_loss, 12)   # 10 * 2; 1 * 2 + (1/0.5 - 1) * 0.1 * 3
    (20.0, 2.3)
    """
    E_gear = (1.0 / eta - 1.0) * k_t * P_shaft_i
    E_conv = (k_t - k_e) * P_shaft_i
    return (R * int_i2 if int_i2 else 0.0), R_internal * int_i2 + E_gear + E_conv


#: Back-EMF constant of the 150 W motor of Table 3.1 [V s/rad].
K_E_150W = back_emf_constant_from_rating(48.0, 1.38, 6.6, 2700.0)
