"""Validate SSP files: XML safety, the SSP 1.0 schemas, then meaning.

:func:`validate` checks an ``.ssd``, ``.ssv`` or ``.ssp`` in three layers and
returns every problem found, each with file and line:

1. XML: well-formed, no DOCTYPE or entities (refused, never resolved);
2. schema: the SSP 1.0 XSDs shipped with fmpy (``fmpy/ssp/schema``), run
   with lxml (a dependency of fmpy); inline ``ssv:ParameterSet`` elements,
   which the SSD schema accepts as any XML, are checked against the
   parameter-values schema too;
3. meaning: everything :func:`shockfmu.ssp.read_ssd` checks (FMUs exist,
   variables exist with the connector's kind and type, parameter values fit
   their variables, units known and compatible, connections well-formed).

With ``portable=True`` it also reports what stops libcosim or fmpy's
``simulate_ssp`` from running the file as intended (see
:mod:`shockfmu.ssp.write` for those limits).
"""

import os
import tempfile
from functools import lru_cache
from pathlib import Path

from shockfmu.errors import SSPError
from shockfmu.ssp._archive import unpack_ssp
from shockfmu.ssp._xml import (MAX_XML_BYTES, NS_SSC, NS_SSD, NS_SSV, PREFIXES, Problem,
                               parse_bytes, parse_file)
from shockfmu.ssp.ssd import check_ssd, resolve_source
from shockfmu.ssp.ssv import _read as _check_ssv
from shockfmu.ssp.ssv import parse_parameter_set
from shockfmu.ssp.units import conversion

__all__ = ["Problem", "validate", "schema_dir"]


def schema_dir():
    """Folder of the SSP 1.0 XSD files shipped with fmpy, or ``None``.

    Returns
    -------
    pathlib.Path or None
        The folder, ``None`` when fmpy or its schemas are missing.
    """
    try:
        import fmpy
    except ImportError:
        return None
    base = Path(fmpy.__file__).resolve().parent
    d = base / "ssp" / "schema"
    if (d / "SystemStructureDescription.xsd").is_file():
        return d
    hit = next(base.rglob("SystemStructureDescription.xsd"), None)
    return hit.parent if hit else None


@lru_cache(maxsize=None)
def _schema(name):
    try:
        from lxml import etree
    except ImportError:
        return None
    d = schema_dir()
    if d is None:
        return None
    return etree.XMLSchema(etree.parse(str(d / name)))


def _xsd_problems(data, file, schema_name):
    """Schema problems of the document ``data`` (``[]`` if lxml or the XSDs are missing)."""
    schema = _schema(schema_name)
    if schema is None:
        return []
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                             huge_tree=False)
    try:
        doc = etree.fromstring(data, parser=parser)
    except etree.XMLSyntaxError as exc:
        return [Problem(file, exc.lineno, f"malformed XML: {exc.msg}")]
    out = []
    if not schema.validate(doc):
        out += [Problem(file, e.line, f"schema {schema_name}: {e.message}")
                for e in schema.error_log]
    if schema_name == "SystemStructureDescription.xsd":
        ssv_schema = _schema("SystemStructureParameterValues.xsd")
        for ps in doc.iterfind(f".//{{{NS_SSD}}}ParameterValues/{{{NS_SSV}}}ParameterSet"):
            if ssv_schema is not None and not ssv_schema.validate(ps):
                out += [Problem(file, e.line or ps.sourceline,
                                f"schema SystemStructureParameterValues.xsd: {e.message}")
                        for e in ssv_schema.error_log]
    return out


def _read_bytes(path):
    with open(path, "rb") as f:
        data = f.read(MAX_XML_BYTES + 1)
    if len(data) > MAX_XML_BYTES:
        raise SSPError([Problem(str(path), None, f"larger than {MAX_XML_BYTES} bytes: refused")])
    return data


def _xml_layers(path, schema_name):
    """(root Node or None, problems) of the XML and schema layers."""
    file = str(path)
    try:
        data = _read_bytes(path)
        root = parse_bytes(data, file)
    except OSError as exc:
        return None, [Problem(file, None, f"cannot read: {exc.strerror or exc}")]
    except SSPError as exc:
        return None, list(exc.problems)
    return root, _xsd_problems(data, file, schema_name)


def _portability(root, system, file):
    """What libcosim / fmpy would not run as intended."""
    out = []
    tag = "portability: "
    seen = set()
    for n in root.iter():
        want = PREFIXES.get(n.ns)
        if want and n.prefix != want and (n.ns, n.prefix) not in seen:
            seen.add((n.ns, n.prefix))
            out.append(Problem(file, n.line, f"{tag}{n.qname} uses prefix {n.prefix!r}; "
                               f"libcosim reads only the prefix '{want}:' for {n.ns}"))
    sysnode = root.find(NS_SSD, "System")
    if sysnode is None:
        return out
    if sysnode.find(NS_SSD, "ParameterBindings") is not None:
        out.append(Problem(file, sysnode.find(NS_SSD, "ParameterBindings").line,
                           f"{tag}libcosim ignores system-level parameter bindings; bind "
                           "parameters to each component"))
    elements = sysnode.find(NS_SSD, "Elements")
    connected = set()
    conns = sysnode.find(NS_SSD, "Connections")
    for c in conns.findall(NS_SSD, "Connection") if conns is not None else ():
        connected.add((c.attrib.get("startElement"), c.attrib.get("startConnector")))
        connected.add((c.attrib.get("endElement"), c.attrib.get("endConnector")))
    for comp in elements.findall(NS_SSD, "Component") if elements is not None else ():
        cname = comp.attrib.get("name")
        cs = comp.find(NS_SSD, "Connectors")
        for k in cs.findall(NS_SSD, "Connector") if cs is not None else ():
            if not any(t.ns == NS_SSC for t in k.children):
                out.append(Problem(file, k.line, f"{tag}connector {cname}.{k.attrib.get('name')}"
                                   " has no type element; libcosim needs one (<ssc:Real/>)"))
            if k.attrib.get("kind") == "input" and (cname, k.attrib.get("name")) not in connected:
                out.append(Problem(file, k.line, f"{tag}input connector {cname}."
                                   f"{k.attrib.get('name')} is not connected; fmpy's "
                                   "simulate_ssp fails on it (leave it out)"))
        pbs = comp.find(NS_SSD, "ParameterBindings")
        bindings = pbs.findall(NS_SSD, "ParameterBinding") if pbs is not None else []
        if len(bindings) > 1:
            out.append(Problem(file, bindings[1].line, f"{tag}component {cname} has "
                               f"{len(bindings)} parameter bindings; libcosim applies only the "
                               "first"))
        for b in bindings:
            if b.attrib.get("prefix"):
                out.append(Problem(file, b.line, f"{tag}libcosim ignores the binding prefix "
                                   f"{b.attrib['prefix']!r}; use bare variable names"))
        if len(bindings) == 1 and system is not None:
            out += _unit_blind_values(bindings[0], system, cname, file, tag)
    de = root.find(NS_SSD, "DefaultExperiment")
    has_step = de is not None and any(n.tag == "FixedStepAlgorithm" and "baseStepSize" in n.attrib
                                      for n in de.iter())
    if not has_step:
        out.append(Problem(file, (de or root).line, f"{tag}no osp:FixedStepAlgorithm "
                           "baseStepSize annotation in ssd:DefaultExperiment; libcosim cannot "
                           "run the file without a step size"))
    if system is not None and conns is not None:
        kinds = {(c.name, k.name): k for c in system.components for k in c.connectors}
        for c in conns.findall(NS_SSD, "Connection"):
            a = kinds.get((c.attrib.get("startElement"), c.attrib.get("startConnector")))
            b = kinds.get((c.attrib.get("endElement"), c.attrib.get("endConnector")))
            if not (a and b and a.unit and b.unit):
                continue
            if c.attrib.get("suppressUnitConversion", "false") in ("true", "1"):
                continue
            ua, ub = system.units.get(a.unit), system.units.get(b.unit)
            if ua and ub and conversion(ua, ub) not in (None, (1.0, 0.0)):
                out.append(Problem(file, c.line, f"{tag}libcosim ignores units: the conversion "
                                   f"{a.unit} -> {b.unit} is lost there; write it as "
                                   "ssc:LinearTransformation with suppressUnitConversion="
                                   "\"true\""))
    return out


def _unit_blind_values(binding, system, cname, ssd_file, tag):
    """Parameter values whose unit conversion libcosim would skip."""
    try:
        comp = system.component(cname)
    except KeyError:
        return []
    src = binding.attrib.get("source")
    inline = binding.find(NS_SSD, "ParameterValues")
    if src:
        path, msg = resolve_source(src, Path(ssd_file).parent)
        if msg or not path.is_file():
            return []
        try:
            node, file = parse_file(path), str(path)
        except SSPError:
            return []
    elif inline is not None and inline.find(NS_SSV, "ParameterSet") is not None:
        node, file = inline.find(NS_SSV, "ParameterSet"), ssd_file
    else:
        return []
    params, _, _ = parse_parameter_set(node, file)
    out = []
    for p in params:
        got = comp.parameters.get(p.name)
        if p.unit and isinstance(p.value, float) and got is not None and got != p.value:
            out.append(Problem(file, p.line, f"{tag}libcosim ignores units: "
                               f"parameter {cname}.{p.name} = {p.value!r} {p.unit} is applied "
                               f"there as {p.value!r}, not {got!r}"))
    return out


def _validate_ssd(path, portable, confine=None):
    root, problems = _xml_layers(path, "SystemStructureDescription.xsd")
    if root is None:
        return problems
    system, semantic = check_ssd(path, confine=confine)
    problems += semantic
    if system is not None:
        for src in sorted({s for c in system.components for s in c.parameter_sources}):
            _, probs = _xml_layers(src, "SystemStructureParameterValues.xsd")
            problems += probs
    if portable:
        problems += _portability(root, system, str(path))
    return problems


def _dedupe(problems):
    out, seen = [], set()
    for p in problems:
        key = (p.file, p.line, p.message)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return sorted(out, key=lambda p: (p.file, p.line or 0))


def validate(path, *, portable=False):
    """Every problem of an SSP file.

    Parameters
    ----------
    path : path-like
        An ``.ssd``, ``.ssv`` or ``.ssp`` file.
    portable : bool
        Also report what libcosim or fmpy's ``simulate_ssp`` cannot run as
        intended (messages start with ``portability:``).

    Returns
    -------
    list of Problem
        Empty when the file is valid. Problems inside an ``.ssp`` name the
        member as ``archive.ssp!member``.

    Examples
    --------
    >>> import os, tempfile
    >>> from shockfmu.ssp import write_ssv
    >>> folder = tempfile.TemporaryDirectory()
    >>> p = os.path.join(folder.name, "x.ssv")
    >>> write_ssv(p, "demo", {"R": (23.4, "ohm")})
    >>> validate(p)
    []
    >>> folder.cleanup()
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".ssv":
        root, problems = _xml_layers(path, "SystemStructureParameterValues.xsd")
        if root is not None:
            try:
                problems += _check_ssv(path)[2]
            except SSPError as exc:
                problems += exc.problems
        return _dedupe(problems)
    if suffix == ".ssp":
        with tempfile.TemporaryDirectory(prefix="shockfmu_validate_") as tmp:
            try:
                ssd = unpack_ssp(path, tmp)
            except SSPError as exc:
                return _dedupe(exc.problems)
            if not ssd.is_file():
                return [Problem(str(path), None, "no SystemStructure.ssd in the archive")]
            problems = _validate_ssd(ssd, portable, confine=Path(tmp))
            prefix = os.path.realpath(tmp) + os.sep

            def rename(f):
                real = os.path.realpath(f) if os.path.isabs(f) else f
                if real.startswith(prefix):
                    return f"{path}!{real[len(prefix):].replace(os.sep, '/')}"
                return f

            return _dedupe(Problem(rename(p.file), p.line, p.message) for p in problems)
    return _dedupe(_validate_ssd(path, portable))
