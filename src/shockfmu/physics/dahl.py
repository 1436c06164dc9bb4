"""Dahl hysteresis: a rate-independent friction-like force with memory.

Used for the ``hysteresis`` effect (pre-sliding hysteresis of seals and MR
fluid). State ``z`` in [-1, 1]::

    dz/dt = (v / x_hyst) (1 - z sign(v)),      force = F_hyst z

With ``v`` held constant over a step the solution is exact:
``z(h) = s + (z0 - s) exp(-|v| h / x_hyst)``, ``s = sign(v)``.
"""

import math


def dahl_step(z0, v, h, x_hyst):
    """Advance the Dahl state over ``h`` with constant ``v``.

    Parameters
    ----------
    z0 : float
        Normalised Dahl state at the start of the step [-] (between -1 and 1).
    v : float
        Sliding velocity held over the step [m/s].
    h : float
        Step [s].
    x_hyst : float
        Hysteresis length, the travel over which the state saturates [m].

    Returns
    -------
    z1 : float
        State at the end of the step [-].
    zint : float
        Integral of ``z`` over the step [s] (for the dissipated energy).
    """
    if v == 0.0 or h <= 0.0:
        return z0, z0 * h
    s = 1.0 if v > 0.0 else -1.0
    k = abs(v) / x_hyst
    e = math.exp(-k * h)
    z1 = s + (z0 - s) * e
    zint = s * h + (z0 - s) * (1.0 - e) / k
    return z1, zint
