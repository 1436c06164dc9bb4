"""What the summaries need to know of the shipped vehicles: the static tire loads.

The master's summary (:mod:`shockfmu.cosim.results`) divides the RMS dynamic
tire force by the tire's static load, but it knows no vehicle; this module
does. :func:`static_tire_load` is the rule ``static_load(component, variable,
parameters)`` that :func:`shockfmu.cosim.results.summarize` takes: it
recognises a vehicle by the parameters it has and asks the vehicle's own
code for the load, so the load is the one its lift-off bound uses.
"""

from quarter_car.full_car import CORNERS, static_tire_loads
from quarter_car.quarter_car import QuarterCar
from shockfmu.errors import ShockFMUError

__all__ = ["static_tire_load"]

#: Parameters that make a component a full car of :mod:`quarter_car.full_car`.
_FULL_CAR_KEYS = ("m_s", "a", "b", "m_u_f", "m_u_r")
_QUARTER_CAR_PARAMETERS = tuple(p.name for p in QuarterCar.PARAMETERS)


def static_tire_load(component, variable, parameters):
    """Static load of the tire whose dynamic force is ``component.variable``.

    A quarter car (parameters ``m_s`` and ``m_u``, output ``F_tire_dyn``)
    carries ``(m_s + m_u) g`` (:class:`quarter_car.quarter_car.QuarterCar`'s
    ``W``); a full car (``m_s``, ``a``, ``b``, ``m_u_f``, ``m_u_r``; outputs
    ``F_tire_dyn_fl`` ... ``_rr``) carries on each tire what
    :func:`quarter_car.full_car.static_tire_loads` gives.

    Parameters
    ----------
    component : str
        Component name in the system (not used to recognise the vehicle).
    variable : str
        Output name of the dynamic tire force.
    parameters : dict
        The component's parameter start values.

    Returns
    -------
    float or None
        Static load [N], or ``None`` for a component this rule does not know
        or parameters its vehicle refuses.

    Examples
    --------
    >>> round(static_tire_load("car", "F_tire_dyn", {"m_s": 250.0, "m_u": 37.5}), 3)
    2819.412
    >>> static_tire_load("car", "F_tire_dyn", {"mass": 1.0}) is None
    True
    """
    try:
        if variable == "F_tire_dyn" and "m_s" in parameters and "m_u" in parameters:
            given = {k: float(v) for k, v in parameters.items() if k in _QUARTER_CAR_PARAMETERS}
            return QuarterCar(**given).W
        corner = variable.rpartition("_")[2]
        if (variable.startswith("F_tire_dyn_") and corner in CORNERS
                and all(k in parameters for k in _FULL_CAR_KEYS)):
            loads = static_tire_loads(*(float(parameters[k]) for k in _FULL_CAR_KEYS))
            return loads[CORNERS.index(corner)]
    except (ShockFMUError, TypeError, ValueError, ZeroDivisionError):
        return None
    return None
