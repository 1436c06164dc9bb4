"""SSP 1.0 parameter sets (``.ssv``): read and write.

Format::

    <ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
                      version="1.0" name="table_2_1">
      <ssv:Parameters>
        <ssv:Parameter name="k_e"><ssv:Real value="0.07" unit="V.s/rad"/></ssv:Parameter>
        <ssv:Parameter name="n"><ssv:Integer value="3"/></ssv:Parameter>
        <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
        <ssv:Parameter name="file"><ssv:String value="road.csv"/></ssv:Parameter>
      </ssv:Parameters>
      <ssv:Units>...</ssv:Units>
    </ssv:ParameterSet>

Values are checked against their ``xs:`` type (``xs:double``, ``xs:int``,
``xs:boolean``); a bad value is an error naming the parameter, the value and
the line.
"""

import math
import re
from dataclasses import dataclass

from shockfmu.errors import SSPError
from shockfmu.ssp._xml import NS_SSC, NS_SSV, E, Problem, fmt_real, parse_file, to_xml
from shockfmu.ssp.units import BASE, KNOWN, UnitDef

_DOUBLE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?|[+-]?INF|NaN")
_INT = re.compile(r"[+-]?\d+")
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


@dataclass(frozen=True)
class Param:
    """One parameter as read: ``value`` is ``None`` when it is invalid (a problem says why)."""

    name: str
    type: str
    value: object
    unit: str | None
    line: int


def parse_value(type_, text):
    """Parse the ``value`` attribute of an ``ssv:<type_>`` element.

    Parameters
    ----------
    type_ : str
        ``Real``, ``Integer``, ``Boolean`` or ``String``.
    text : str
        The attribute's text.

    Returns
    -------
    object
        ``float``, ``int``, ``bool`` or ``str``.

    Raises
    ------
    ValueError
        If ``text`` is not a literal of the type.

    Examples
    --------
    >>> parse_value("Real", "1e-3"), parse_value("Integer", "-4"), parse_value("Boolean", "1")
    (0.001, -4, True)
    """
    s = text.strip()
    if type_ == "Real":
        if not _DOUBLE.fullmatch(s):
            raise ValueError("not an xs:double")
        return float(s.replace("INF", "inf").replace("NaN", "nan"))
    if type_ == "Integer":
        if not _INT.fullmatch(s) or not -2**31 <= int(s) < 2**31:
            raise ValueError("not an xs:int (32-bit integer)")
        return int(s)
    if type_ == "Boolean":
        if s not in ("true", "false", "1", "0"):
            raise ValueError("not an xs:boolean (true, false, 1, 0)")
        return s in ("true", "1")
    return text


def parse_units(node, file, problems):
    """``ssc:Unit`` children of a ``Units`` element -> ``{name: UnitDef}``.

    Parameters
    ----------
    node : Element or None
        The ``Units`` element (``None``: no units).
    file : str
        The file, for the problems.
    problems : list of Problem
        Where a bad unit definition is appended.

    Returns
    -------
    dict of str to UnitDef
        The units by name.
    """
    out = {}
    if node is None:
        return out
    for u in node.findall(NS_SSC, "Unit"):
        name = u.attrib.get("name")
        if not name:
            problems.append(Problem(file, u.line, "ssc:Unit without a name"))
            continue
        bu = u.find(NS_SSC, "BaseUnit")
        if bu is None:
            problems.append(Problem(file, u.line, f"unit {name!r}: no ssc:BaseUnit"))
            continue
        exps, ok = [], True
        for b in BASE:
            t = bu.attrib.get(b, "0")
            if not _INT.fullmatch(t.strip()):
                problems.append(Problem(file, bu.line, f"unit {name!r}: exponent {b}={t!r} "
                                        "is not an integer"))
                ok = False
                continue
            exps.append(int(t))
        fo = []
        for attr, default in (("factor", "1"), ("offset", "0")):
            t = bu.attrib.get(attr, default)
            try:
                fo.append(parse_value("Real", t))
            except ValueError:
                problems.append(Problem(file, bu.line, f"unit {name!r}: {attr}={t!r} is not "
                                        "a number"))
                ok = False
        if ok and not (math.isfinite(fo[0]) and fo[0] != 0.0 and math.isfinite(fo[1])):
            problems.append(Problem(file, bu.line, f"unit {name!r}: factor={fo[0]!r}, "
                                    f"offset={fo[1]!r}: factor must be finite and non-zero"))
            ok = False
        if not ok:
            continue
        if name in out:
            problems.append(Problem(file, u.line, f"unit {name!r} defined twice"))
        out[name] = UnitDef(name, tuple(exps), fo[0], fo[1])
    return out


def parse_parameter_set(node, file):
    """Read an ``ssv:ParameterSet`` element.

    Parameters
    ----------
    node : Node
        The ``ssv:ParameterSet`` element.
    file : str
        File name for problems.

    Returns
    -------
    params : list of Param
    units : dict
        Unit definitions of the set's own ``ssv:Units``.
    problems : list of Problem
    """
    problems = []
    if not node.is_(NS_SSV, "ParameterSet"):
        problems.append(Problem(file, node.line, f"root element is {node.qname}, expected "
                                "ssv:ParameterSet (namespace " + NS_SSV + ")"))
        return [], {}, problems
    version = node.attrib.get("version", "")
    if not re.fullmatch(r"1[.][0-9]+(-.*)?", version):
        problems.append(Problem(file, node.line, f"ssv:ParameterSet version={version!r}: "
                                "expected 1.0"))
    units = parse_units(node.find(NS_SSV, "Units"), file, problems)
    params, seen = [], {}
    ps = node.find(NS_SSV, "Parameters")
    if ps is None:
        problems.append(Problem(file, node.line, "ssv:ParameterSet without ssv:Parameters"))
        return [], units, problems
    for p in ps.findall(NS_SSV, "Parameter"):
        name = p.attrib.get("name")
        if not name:
            problems.append(Problem(file, p.line, "ssv:Parameter without a name"))
            continue
        typed = [c for c in p.children if c.ns == NS_SSV and c.tag in TYPES]
        if len(typed) != 1:
            problems.append(Problem(file, p.line, f"parameter {name!r}: needs exactly one of "
                                    "ssv:Real, ssv:Integer, ssv:Boolean, ssv:String"))
            continue
        t = typed[0]
        if t.tag in ("Enumeration", "Binary"):
            problems.append(Problem(file, t.line, f"parameter {name!r}: ssv:{t.tag} values are "
                                    "not supported"))
            continue
        raw = t.attrib.get("value")
        if raw is None:
            problems.append(Problem(file, t.line, f"parameter {name!r}: ssv:{t.tag} without "
                                    "a value"))
            continue
        try:
            value = parse_value(t.tag, raw)
        except ValueError as exc:
            problems.append(Problem(file, t.line, f"parameter {name!r}: value {raw!r} is "
                                    f"{exc} (ssv:{t.tag})"))
            value = None
        unit = t.attrib.get("unit") if t.tag == "Real" else None
        if name in seen:
            problems.append(Problem(file, p.line, f"parameter {name!r} given twice (first on "
                                    f"line {seen[name]})"))
        seen[name] = p.line
        params.append(Param(name, t.tag, value, unit, t.line))
    return params, units, problems


def _read(path):
    root = parse_file(path)
    params, units, problems = parse_parameter_set(root, str(path))
    for p in params:
        if p.unit is not None and p.unit not in units and p.unit not in KNOWN:
            problems.append(Problem(str(path), p.line, f"parameter {p.name!r}: unknown unit "
                                    f"{p.unit!r} (define it in ssv:Units)"))
    return params, units, problems


def read_ssv(path, *, units=False):
    """Read a parameter set.

    Parameters
    ----------
    path : path-like
        The ``.ssv`` file.
    units : bool
        Return ``(value, unit)`` pairs instead of bare values.

    Returns
    -------
    dict
        Parameter name -> value (``float``, ``int``, ``bool`` or ``str``), or
        -> ``(value, unit or None)`` with ``units=True``. Values are as
        written; unit conversion to an FMU variable happens when an SSD binds
        the set (:func:`shockfmu.ssp.read_ssd`).

    Raises
    ------
    SSPError
        Listing every problem (file and line): malformed XML, DOCTYPE, wrong
        root element, a value that is not of its type, an unknown unit.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.TemporaryDirectory()
    >>> p = os.path.join(folder.name, "x.ssv")
    >>> write_ssv(p, "demo", {"R": (23.4, "ohm"), "n": (3, None), "on": True})
    >>> read_ssv(p)
    {'R': 23.4, 'n': 3, 'on': True}
    >>> folder.cleanup()
    """
    params, _, problems = _read(path)
    if problems:
        raise SSPError(problems)
    if units:
        return {p.name: (p.value, p.unit) for p in params}
    return {p.name: p.value for p in params}


def value_element(prefix, value, unit=None):
    """``<prefix:Real value=... unit=.../>`` (or Integer/Boolean/String) for a Python value.

    Parameters
    ----------
    prefix : str
        Namespace prefix (``ssv`` or ``ssd``).
    value : float, int, bool or str
        The value, in ``unit`` [unit].
    unit : str, optional
        Its unit symbol (only for Real).

    Returns
    -------
    Element
        The element.
    """
    if isinstance(value, bool):
        tag, text = "Boolean", "true" if value else "false"
    elif isinstance(value, int):
        tag, text = "Integer", str(value)
    elif isinstance(value, float):
        tag, text = "Real", fmt_real(value)
    elif isinstance(value, str):
        tag, text = "String", value
    else:
        raise SSPError([f"value {value!r} of type {type(value).__name__}: must be float, int, "
                        "bool or str"])
    if unit is not None and tag != "Real":
        raise SSPError([f"value {value!r} ({tag}) has unit {unit!r}: only Real values have units"])
    return E(f"{prefix}:{tag}", {"value": text, "unit": unit})


def units_element(qname, names, defined=None):
    """``<qname>`` with an ``ssc:Unit`` for each of ``names`` (sorted), or ``None`` if empty.

    Definitions come from ``defined`` (name -> UnitDef), else :data:`KNOWN`.

    Parameters
    ----------
    qname : str
        Qualified name of the element (``ssv:Units``, ``ssd:Units``).
    names : iterable of str
        Unit symbols used.
    defined : dict of str to UnitDef, optional
        Definitions to use first.

    Returns
    -------
    Element or None
        The element.

    Raises
    ------
    SSPError
        If a unit is defined nowhere.
    """
    names = sorted(set(names))
    if not names:
        return None
    defined = defined or {}
    out = E(qname)
    missing = []
    for n in names:
        d = defined.get(n) or KNOWN.get(n)
        if d is None:
            missing.append(n)
            continue
        attrs = {b: str(e) for b, e in zip(BASE, d.exponents) if e}
        if d.factor != 1.0:
            attrs["factor"] = fmt_real(d.factor)
        if d.offset != 0.0:
            attrs["offset"] = fmt_real(d.offset)
        out.add(E("ssc:Unit", {"name": n}, [E("ssc:BaseUnit", attrs)]))
    if missing:
        raise SSPError([f"unknown unit {n!r}: no definition to write" for n in missing])
    return out


def parameter_set_element(name, values, *, declare_ns=True, defined_units=None):
    """An ``ssv:ParameterSet`` element for ``values`` (name -> value or (value, unit)).

    Parameters
    ----------
    name : str
        Name of the parameter set.
    values : mapping
        Parameter name -> value, or ``(value, unit)`` for a Real with a unit [that unit].
    declare_ns : bool
        Whether the element declares the ``ssv``/``ssc`` namespaces (a file of its own).
    defined_units : dict of str to UnitDef, optional
        Unit definitions to use first.

    Returns
    -------
    Element
        The element, with its ``ssv:Units``.
    """
    attrs = {"xmlns:ssv": NS_SSV, "xmlns:ssc": NS_SSC} if declare_ns else {}
    attrs.update({"version": "1.0", "name": name})
    ps = E("ssv:ParameterSet", attrs)
    params = ps.add(E("ssv:Parameters"))
    used = []
    for pname, v in values.items():
        value, unit = v if isinstance(v, tuple) else (v, None)
        if isinstance(value, float) and unit is not None:
            used.append(unit)
        params.add(E("ssv:Parameter", {"name": pname}, [value_element("ssv", value, unit)]))
    ps.add(units_element("ssv:Units", used, defined_units))
    return ps


def write_ssv(path, name, values):
    """Write a parameter set.

    Parameters
    ----------
    path : path-like
        Output ``.ssv`` file.
    name : str
        ``name`` attribute of the set.
    values : dict
        Parameter name -> ``(value, unit or None)`` (or a bare value). The
        type follows the Python type: ``float`` Real, ``int`` Integer,
        ``bool`` Boolean, ``str`` String. Units used are defined in the set's
        ``ssv:Units`` (from :data:`shockfmu.ssp.units.KNOWN`).

    Raises
    ------
    SSPError
        For a value of another type, a unit on a non-Real value or a unit
        without a known definition.
    """
    root = parameter_set_element(name, values)
    text = to_xml(root)
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
