"""Unit symbols and their SI base-unit exponents, shared by every layer.

The bottom layer beside :mod:`shockfmu.errors`: the physics cores declare
their variables in these symbols, the FMU layer writes them as
``UnitDefinitions`` and the SSP layer (:mod:`shockfmu.ssp.units`) as
``ssc:Units``. Only the standard library is used here.

Examples
--------
>>> UNITS["ohm"]
{'kg': 1, 'm': 2, 's': -3, 'A': -2}
>>> BASE[:3]
('kg', 'm', 's')
"""

#: Exponent names in the order of FMI's ``BaseUnit`` and SSP's ``ssc:BaseUnit``.
BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

#: Unit symbol -> SI base-unit exponents (kg, m, s, A, K, mol, cd, rad); every symbol a
#: unit of this project may use (all coherent SI, factor 1; ``"1"`` is dimensionless).
UNITS = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "Hz": {"s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
    "ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "V.s/rad": {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad": {"rad": 1},
    "m/rad": {"m": 1, "rad": -1},
    "N.s.ohm/m": {"kg": 2, "m": 2, "s": -4, "A": -2},
}
