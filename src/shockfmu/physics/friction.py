"""Friction models of thesis ch. 2.2.2.

Symbols
-------
F_c : Coulomb sliding friction force [N]
F_s : maximum static (breakaway) friction force [N]; Stribeck peak
v_s : Stribeck sliding-speed coefficient [m/s]
q   : Stribeck exponent [-]
k_v : viscous friction coefficient [N s/m]
f_10 : Coulomb friction of bevel gears and geared motor [N], f_1 = f_10 sign(v)

Stribeck (ch. 2.2.2)::

    f_2 = (F_c + (F_s - F_c) exp(-(|v|/v_s)^q)) sign(v) + k_v v

The Stribeck term is active only when ``F_s > F_c``; ``F_s <= F_c`` gives the
plain Coulomb + viscous model.
"""

import math


def sign(v):
    """Sign of ``v`` with ``sign(0) = 0`` (a resting contact carries no sliding friction).

    Parameters
    ----------
    v : float
        Velocity [m/s].

    Returns
    -------
    float
        -1, 0 or 1 [-].
    """
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


def stribeck(v, F_c, F_s, v_s, q, k_v):
    """Friction force of the Stribeck model [N], opposing ``v``.

    Parameters
    ----------
    v : float
        Sliding velocity [m/s].
    F_c : float
        Coulomb friction force [N].
    F_s : float
        Static (breakaway) friction force [N]; a value above ``F_c`` adds the Stribeck hump.
    v_s : float
        Stribeck velocity [m/s].
    q : float
        Exponent of the Stribeck curve [-].
    k_v : float
        Viscous friction coefficient [N s/m].

    Returns
    -------
    float
        Friction force [N], of the sign of ``v`` (0 at rest).

    Examples
    --------
    >>> stribeck(0.0, 10.0, 15.0, 0.01, 2.0, 100.0)
    0.0
    >>> round(stribeck(1.0, 10.0, 15.0, 0.01, 2.0, 100.0), 9)
    110.0
    """
    s = sign(v)
    if s == 0.0:
        return 0.0
    a = abs(v)
    f = F_c
    if F_s > F_c:
        f += (F_s - F_c) * math.exp(-((a / v_s) ** q))
    return f * s + k_v * v
