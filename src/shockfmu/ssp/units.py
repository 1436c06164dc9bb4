"""Unit definitions and conversions as SSP and FMI define them.

A unit is SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) plus an
affine map to SI: ``value_SI = factor * value + offset`` (``ssc:BaseUnit``,
FMI 2.0 ``BaseUnit``). Two units are *compatible* when their exponents are
equal; a value then converts ``a -> b`` as ``y = (f_a x + o_a - o_b) / f_b``.

:data:`KNOWN` holds the units of :data:`shockfmu.units.UNITS` (all
coherent SI, factor 1) and a few scaled ones that measured data and other
tools use; the writer takes definitions from it when a system does not carry
its own.
"""

import math
from dataclasses import dataclass

from shockfmu.units import BASE, UNITS


@dataclass(frozen=True)
class UnitDef:
    """One unit: exponents of the SI base units, factor and offset to SI.

    Attributes
    ----------
    name : str
        Unit symbol, e.g. ``"mm"``.
    exponents : tuple of int
        Exponents in the order of :data:`BASE`.
    factor, offset : float
        ``value_SI = factor * value + offset``.
    """

    name: str
    exponents: tuple = (0,) * len(BASE)
    factor: float = 1.0
    offset: float = 0.0

    @classmethod
    def from_dict(cls, name, exponents, factor=1.0, offset=0.0):
        """Build from ``{"m": 1, "s": -1}``-style exponents.

        Parameters
        ----------
        name : str
            Unit symbol, e.g. ``"km/h"``.
        exponents : mapping of str to int
            Exponent per SI base unit of :data:`BASE`; base units left out are 0.
        factor : float, optional
            Scale to SI in ``value_SI = factor * value + offset`` [SI unit per unit],
            e.g. ``1e-3`` for ``"mm"``.
        offset : float, optional
            Offset to SI in the same map [SI unit], e.g. ``273.15`` for ``"degC"``.

        Returns
        -------
        UnitDef
            The unit, exponents in the order of :data:`BASE`.

        Raises
        ------
        ValueError
            If ``exponents`` names a base unit not in :data:`BASE`.

        Examples
        --------
        >>> UnitDef.from_dict("mm/s", {"m": 1, "s": -1}, 1e-3).dimension()
        'm s-1'
        """
        unknown = set(exponents) - set(BASE)
        if unknown:
            raise ValueError(f"unit {name!r}: unknown base units {sorted(unknown)}")
        return cls(name, tuple(int(exponents.get(b, 0)) for b in BASE), float(factor),
                   float(offset))

    def same_as(self, other):
        """``True`` if both define the same quantity scale (names may differ).

        Parameters
        ----------
        other : UnitDef
            The unit to compare with.

        Returns
        -------
        bool
            Equal exponents, and factor and offset equal to a relative 1e-12.

        Examples
        --------
        >>> KNOWN["kN"].same_as(UnitDef.from_dict("kilonewton", {"kg": 1, "m": 1, "s": -2}, 1e3))
        True
        """
        return (self.exponents == other.exponents
                and math.isclose(self.factor, other.factor, rel_tol=1e-12)
                and math.isclose(self.offset, other.offset, rel_tol=1e-12, abs_tol=1e-300))

    def dimension(self):
        """Exponents as text, e.g. ``"kg m s-2"`` (``"1"`` when dimensionless).

        Returns
        -------
        str
            The base units with a nonzero exponent, in the order of :data:`BASE`,
            the exponent written after the symbol unless it is 1.
        """
        parts = [b if e == 1 else f"{b}{e}" for b, e in zip(BASE, self.exponents) if e]
        return " ".join(parts) or "1"


def conversion(a, b):
    """Affine map ``y = factor * x + offset`` from unit ``a`` to unit ``b``.

    Parameters
    ----------
    a, b : UnitDef
        Units of the start and the end of a connection.

    Returns
    -------
    tuple of float or None
        ``(factor, offset)``: ``factor`` in [unit b per unit a] (dimensionless
        for units of one quantity, e.g. 0.001 from mm to m) and ``offset`` in
        [unit b]; or ``None`` when the units are incompatible (different
        exponents).

    Examples
    --------
    >>> conversion(KNOWN["mm"], KNOWN["m"])
    (0.001, 0.0)
    >>> conversion(KNOWN["N"], KNOWN["m/s"]) is None
    True
    """
    if a.exponents != b.exponents:
        return None
    if a.same_as(b):
        return 1.0, 0.0
    return a.factor / b.factor, (a.offset - b.offset) / b.factor


def _known():
    out = {name: UnitDef.from_dict(name, exps) for name, exps in UNITS.items()}
    extra = {
        # name: (exponents, factor, offset)
        "mm": ({"m": 1}, 1e-3, 0.0),
        "cm": ({"m": 1}, 1e-2, 0.0),
        "km": ({"m": 1}, 1e3, 0.0),
        "mm/s": ({"m": 1, "s": -1}, 1e-3, 0.0),
        "km/h": ({"m": 1, "s": -1}, 1.0 / 3.6, 0.0),
        "ms": ({"s": 1}, 1e-3, 0.0),
        "kN": ({"kg": 1, "m": 1, "s": -2}, 1e3, 0.0),
        "kN/m": ({"kg": 1, "s": -2}, 1e3, 0.0),
        "mA": ({"A": 1}, 1e-3, 0.0),
        "kW": ({"kg": 1, "m": 2, "s": -3}, 1e3, 0.0),
        "deg": ({"rad": 1}, math.pi / 180.0, 0.0),
        "rpm": ({"rad": 1, "s": -1}, math.pi / 30.0, 0.0),
        "degC": ({"K": 1}, 1.0, 273.15),
        "K": ({"K": 1}, 1.0, 0.0),
    }
    for name, (exps, f, o) in extra.items():
        out.setdefault(name, UnitDef.from_dict(name, exps, f, o))
    return out


#: Unit symbol -> definition, for writing ``ssc:Units``.
KNOWN = _known()
