"""Delimited text tables (CSV) as engineers' tools write them.

The bottom layer beside :mod:`shockfmu.errors` and :mod:`shockfmu.units`; only the
standard library is used. Every reader of a measured table goes through here
(identify's data, the bench rig's stroke replay, the road's profile), so that
they all accept the same dialects:

* a byte-order mark at the start (spreadsheets' "CSV UTF-8");
* the delimiter of the first line that is not a comment (``#``): ``,``, ``;``
  or a tab, whichever it holds most of;
* with ``;`` or a tab as delimiter, a decimal comma (``0,25``: a spreadsheet in
  a locale that writes one);
* a unit in a column header, ``displacement [mm]`` or ``force (kN)``, scaled to
  SI by :data:`SCALED`, and header names in any case.

Examples
--------
>>> header_name(" Displacement [mm] ")
('displacement', 'mm')
>>> header_name("time")
('time', None)
>>> to_float("0,25", decimal_comma=True)
0.25
>>> sniff("time;displacement;force")
';'
>>> scale_of("mm", "m")
0.001
>>> factor_to_si("kN", "N")
1000.0
"""

import array
import csv
import itertools
import re

__all__ = ["SCALED", "factor_to_si", "header_name", "header_names", "read_rows", "scale_of",
           "sniff", "to_float", "units_of"]

DELIMITERS = (",", ";", "\t")
"""Delimiters recognised, in the order that breaks a tie."""

#: Unit symbol -> (SI symbol, factor): the units a header may give a column in. A column
#: in its SI unit takes factor 1; these are the others a bench or a logger writes.
SCALED = {
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
    "\u00b5s": ("s", 1e-6),  # micro sign
    "\u03bcs": ("s", 1e-6),  # Greek mu
    "min": ("s", 60.0),
    "km": ("m", 1e3),
    "cm": ("m", 1e-2),
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "\u00b5m": ("m", 1e-6),  # micro sign
    "\u03bcm": ("m", 1e-6),  # Greek mu
    "mm/s": ("m/s", 1e-3),
    "cm/s": ("m/s", 1e-2),
    "km/h": ("m/s", 1.0 / 3.6),
    "kN": ("N", 1e3),
    "mN": ("N", 1e-3),
    "kV": ("V", 1e3),
    "mV": ("V", 1e-3),
    "mA": ("A", 1e-3),
    "kA": ("A", 1e3),
}

_UNIT = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")
_BLANK_HEADER = re.compile(r"[^\s\[(]+(?:\s*[\[(][^\])]*[\])])?")
_DECIMAL_COMMA = re.compile(r"^[+-]?(\d+,\d*|,\d+)([eE][+-]?\d+)?$")


def sniff(line):
    """The delimiter of a line: the one of :data:`DELIMITERS` it holds most of (``,`` if none).

    Parameters
    ----------
    line : str
        A header or data line.

    Returns
    -------
    str
    """
    counts = [line.count(d) for d in DELIMITERS]
    best = max(counts)
    return DELIMITERS[counts.index(best)] if best else ","


def read_rows(path):
    """Every line of a table file, split at its delimiter.

    Parameters
    ----------
    path : str or path-like
        The file (UTF-8, with or without a byte-order mark).

    Returns
    -------
    numbers : array.array of int
        Line number [-] (1 = first line of the file) of every row.
    rows : list of list of str
        Stripped cells of every line; blank lines and comment lines (``#``) are
        left out.
    delimiter : str
        The delimiter found (:func:`sniff` on the first line kept).

    Raises
    ------
    OSError
        When the file cannot be read.
    UnicodeDecodeError
        When it is not UTF-8 text.
    """
    with open(path, newline="", encoding="utf-8-sig") as fh:
        kept = ((k, line) for k, line in enumerate(fh, 1)
                if line.strip() and not line.lstrip().startswith("#"))
        first = next(kept, None)
        if first is None:
            return [], [], ","
        delimiter = sniff(first[1])
        numbers = array.array("q")  # (8 bytes a row, not a Python int's 28)

        def lines():  # one line a row (the numbers' tables quote no line break)
            for k, line in itertools.chain((first,), kept):
                numbers.append(k)
                yield line
        rows = [[c.strip() for c in row] for row in csv.reader(lines(), delimiter=delimiter)]
    return numbers, rows, delimiter


def header_name(text):
    """A column header's name (lower case) and its unit (``None`` when it gives none).

    Parameters
    ----------
    text : str
        The header cell: ``name``, ``name [unit]`` or ``name (unit)``.

    Returns
    -------
    (str, str or None)
    """
    text = text.strip()
    m = _UNIT.match(text)
    if m and m.group(1):
        return m.group(1).strip().lower(), m.group(2) or None
    return text.lower(), None


def header_names(cells):
    """:func:`header_name` of every cell; one cell holding blanks is split at them first.

    A table separated by blanks (``s [m]  z [mm]``) reads as one cell a line; its
    names are split so that a unit in brackets stays with its name.

    Parameters
    ----------
    cells : list of str
        A header row as :func:`read_rows` gives it.

    Returns
    -------
    list of (str, str or None)

    Examples
    --------
    >>> header_names(["s [m]  z (mm)"])
    [('s', 'm'), ('z', 'mm')]
    """
    if len(cells) == 1:
        cells = _BLANK_HEADER.findall(cells[0])
    return [header_name(c) for c in cells]


def scale_of(unit, si):
    """Factor from ``unit`` to the SI unit ``si``, or ``None`` if it is not one of ``si``.

    Parameters
    ----------
    unit : str or None
        A header's unit (``None``: the SI unit).
    si : str
        The column's SI unit.

    Returns
    -------
    float or None
        The factor [-]: SI value = factor x value in ``unit``.
    """
    if unit is None or unit == si:
        return 1.0
    target = SCALED.get(unit)
    return target[1] if target is not None and target[0] == si else None


def factor_to_si(unit, si):
    """Like :func:`scale_of`, but a unit that is not one of ``si``'s raises.

    Parameters
    ----------
    unit : str or None
        A header's unit (``None``: the SI unit).
    si : str
        The column's SI unit.

    Returns
    -------
    float
        The factor [-]: SI value = factor x value in ``unit``.

    Raises
    ------
    ValueError
        ``unit 'N' is not one of m, km, ...``: the caller names the file and column.
    """
    k = scale_of(unit, si)
    if k is None:
        raise ValueError(f"unit {unit!r} is not one of {', '.join(units_of(si))}")
    return k


def units_of(si):
    """The units a header may give a column whose SI unit is ``si``, SI first.

    Parameters
    ----------
    si : str
        The column's SI unit.

    Returns
    -------
    list of str
        Unit symbols.
    """
    return [si] + [u for u, (base, _) in SCALED.items() if base == si]


def to_float(cell, decimal_comma=False):
    """A cell as a float; ``ValueError`` when it is not a number.

    Parameters
    ----------
    cell : str
        The stripped cell.
    decimal_comma : bool
        The table's delimiter is not a comma, so a comma in a number is its
        decimal separator.

    Returns
    -------
    float
        The number [the cell's unit].
    """
    if decimal_comma and "," in cell and _DECIMAL_COMMA.match(cell):
        cell = cell.replace(",", ".")
    return float(cell)
