"""Read SSP 1.0 system structure descriptions (``.ssd``) and packages (``.ssp``).

:func:`read_ssd` turns an SSD into a :class:`~shockfmu.ssp.model.System`
with everything resolved that a master needs:

* component ``source`` -> absolute path of the FMU (relative to the SSD's
  folder, then to its ``resources/`` folder; ``file:`` URIs accepted);
* connectors -> kind, type and unit, checked against the FMU's
  modelDescription (variable exists, causality fits the kind, type matches);
  a connector without a type or unit takes the FMU variable's;
* parameter bindings (``.ssv`` files and inline ``ssd:ParameterValues``,
  with ``prefix``) -> ``Component.parameters``, each value checked against
  the variable's type and converted to the variable's unit;
* connections -> ``end = factor * start + offset``, where the unit
  conversion start unit -> end unit comes first and ``ssc:LinearTransformation``
  second (SSP 1.0); ``suppressUnitConversion="true"`` leaves only the
  transformation. Incompatible units (different SI exponents) are refused;
* ``ssd:DefaultExperiment`` and its OSP step-size annotation
  (``osp:Algorithm/osp:FixedStepAlgorithm@baseStepSize``) -> start, stop
  and step.

Every problem found is collected, with its file and line, into one
:class:`~shockfmu.errors.SSPError`.

Supported: flat systems of FMU components (what libcosim and the shockfmu
master run). Nested systems, system connectors, signal dictionaries and
parameter mappings are reported as problems.

Precedence of parameter values: bindings are applied in document order,
component bindings first, then the system's; a later value wins.
"""

import os
import re
from pathlib import Path
from urllib.parse import unquote, urlparse

from shockfmu.errors import SSPError
from shockfmu.ssp._xml import NS_SSC, NS_SSD, NS_SSV, Problem, parse_file
from shockfmu.ssp.model import Component, Connection, Connector, System
from shockfmu.ssp.ssv import parse_parameter_set, parse_units, parse_value
from shockfmu.ssp.units import BASE, UnitDef, conversion

KINDS = ("input", "output", "parameter", "calculatedParameter", "inout")
CONNECTOR_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
FMU_TYPE = "application/x-fmu-sharedlibrary"
#: Kinds a connection may start at / end at.
START_KINDS = ("output", "calculatedParameter", "parameter")
END_KINDS = ("input", "parameter")
#: FMI 2.0 causality expected for each SSP connector kind.
CAUSALITY = {"input": ("input",), "output": ("output",), "parameter": ("parameter",),
             "calculatedParameter": ("calculatedParameter",)}
#: Parameter value type -> FMU variable types it may set.
VALUE_FITS = {"Real": ("Real",), "Integer": ("Integer", "Enumeration", "Real"),
              "Boolean": ("Boolean",), "String": ("String",)}

_md_cache = {}


# ------------------------------------------------------------------ FMU info
class FMUInfo:
    """What the reader needs of an FMU's modelDescription."""

    def __init__(self, md):
        self.model_identifier = md.coSimulation.modelIdentifier if md.coSimulation else None
        self.variables = {v.name: v for v in md.modelVariables}
        self.units = {}
        for u in md.unitDefinitions or ():
            b = u.baseUnit
            if b is None:
                self.units[u.name] = UnitDef(u.name)
            else:
                self.units[u.name] = UnitDef(
                    u.name, tuple(int(getattr(b, k, 0) or 0) for k in BASE),
                    float(b.factor if b.factor is not None else 1.0),
                    float(b.offset if b.offset is not None else 0.0))

    def unit_of(self, name):
        """Unit symbol of variable ``name`` (``None`` if it has none).

        Parameters
        ----------
        name : str
            Variable name.

        Returns
        -------
        str or None
            The unit symbol (the variable's own, else its declared type's).
        """
        v = self.variables.get(name)
        if v is None:
            return None
        unit = v.unit
        if unit is None and getattr(v, "declaredType", None) is not None:
            unit = getattr(v.declaredType, "unit", None)
        return unit


def fmu_info(path):
    """The :class:`FMUInfo` of the FMU at ``path`` (cached by path, size and time).

    Parameters
    ----------
    path : str or path-like
        The FMU file.

    Returns
    -------
    FMUInfo
        Variables, causalities, units and capabilities of the FMU.

    Raises
    ------
    ValueError
        If the modelDescription cannot be read.
    """
    from fmpy import read_model_description

    st = os.stat(path)
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
    info = _md_cache.get(key)
    if info is None:
        try:
            md = read_model_description(str(path), validate=False)
        except Exception as exc:  # fmpy raises bare Exceptions and zip/XML errors
            raise ValueError(f"{type(exc).__name__}: {exc}") from None
        info = _md_cache[key] = FMUInfo(md)
    return info


# --------------------------------------------------------------------- paths
def _uri_to_path(uri):
    """A relative or ``file:`` URI as a filesystem path string; ``None`` for other schemes."""
    u = urlparse(uri)
    if u.scheme == "file":
        return unquote(u.path)
    if u.scheme and len(u.scheme) > 1:  # "c:" of a Windows path is not a scheme
        return None
    return unquote(uri) if "%" in uri else uri


def resolve_source(uri, base_dir, confine=None):
    """Resolve a ``source`` URI against ``base_dir``.

    Parameters
    ----------
    uri : str
        The attribute value.
    base_dir : Path
        Folder of the SSD.
    confine : Path, optional
        If given, the result must lie inside it (an extracted ``.ssp``).

    Returns
    -------
    tuple
        ``(path or None, message or None)``: the first existing candidate
        (``base_dir/uri``, then ``base_dir/resources/uri``), else the first
        candidate and no message; ``None`` and a message when the URI cannot
        be used.
    """
    p = _uri_to_path(uri)
    if p is None:
        return None, f"source {uri!r}: only relative paths and file: URIs are supported"
    if "#" in p:
        return None, f"source {uri!r}: fragments (SSD inside an SSP) are not supported"
    candidates = [Path(base_dir) / p]
    if not os.path.isabs(p):
        candidates.append(Path(base_dir) / "resources" / p)
    chosen = next((c for c in candidates if c.exists()), candidates[0])
    chosen = Path(os.path.abspath(chosen))
    if confine is not None:
        root = os.path.realpath(confine)
        real = os.path.realpath(chosen)
        if not (real == root or real.startswith(root + os.sep)):
            return None, f"source {uri!r} points outside the package: refused"
    return chosen, None


def _float(text, what, file, line, problems):
    try:
        return parse_value("Real", text)
    except ValueError:
        problems.append(Problem(file, line, f"{what}={text!r} is not a number"))
        return None


# -------------------------------------------------------------------- reader
class _Reader:
    def __init__(self, path, confine=None):
        self.path = Path(os.path.abspath(path))
        self.file = str(path)
        self.dir = self.path.parent
        self.confine = confine
        self.problems = []
        self.ssd_units = {}
        self.fmus = {}  # component name -> FMUInfo
        self.system = None

    def problem(self, line, message, file=None):
        self.problems.append(Problem(file or self.file, line, message))

    # -- top level
    def read(self):
        try:
            root = parse_file(self.path)
        except SSPError as exc:
            self.problems.extend(exc.problems)
            return None
        if not root.is_(NS_SSD, "SystemStructureDescription"):
            self.problem(root.line, f"root element is {root.qname}, expected "
                         f"ssd:SystemStructureDescription (namespace {NS_SSD})")
            return None
        version = root.attrib.get("version", "")
        if not re.fullmatch(r"1[.][0-9]+(-.*)?", version):
            self.problem(root.line, f"version={version!r}: expected 1.0")
        self.ssd_units = parse_units(root.find(NS_SSD, "Units"), self.file, self.problems)
        systems = root.findall(NS_SSD, "System")
        if len(systems) != 1:
            self.problem(root.line, f"expected one ssd:System, found {len(systems)}")
            return None
        sysnode = systems[0]
        name = root.attrib.get("name") or sysnode.attrib.get("name") or self.path.stem
        system = self.system = System(name=sysnode.attrib.get("name") or name,
                                      source_file=str(self.path),
                                      description=root.attrib.get("description", ""))
        system.units.update(self.ssd_units)
        self._elements(sysnode)
        self._bindings(sysnode, None)
        self._connections(sysnode)
        self._experiment(root.find(NS_SSD, "DefaultExperiment"))
        return system

    # -- components
    def _elements(self, sysnode):
        elements = sysnode.find(NS_SSD, "Elements")
        if elements is None:
            self.problem(sysnode.line, "the system has no ssd:Elements")
            return
        seen = {}
        for el in elements.children:
            if el.ns != NS_SSD:
                continue
            if el.tag == "System":
                self.problem(el.line, f"nested system {el.attrib.get('name')!r}: only flat "
                             "systems are supported (libcosim needs one level); flatten it")
                continue
            if el.tag != "Component":
                self.problem(el.line, f"ssd:{el.tag} is not supported (only ssd:Component)")
                continue
            name = el.attrib.get("name")
            if not name:
                self.problem(el.line, "ssd:Component without a name")
                continue
            if name in seen:
                self.problem(el.line, f"component {name!r} defined twice (first on line "
                             f"{seen[name]})")
                continue
            seen[name] = el.line
            self._component(el, name)

    def _component(self, el, name):
        ctype = el.attrib.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            self.problem(el.line, f"component {name!r}: type={ctype!r} is not supported "
                         f"(only FMUs, {FMU_TYPE})")
        impl = el.attrib.get("implementation", "any")
        if impl not in ("any", "CoSimulation"):
            self.problem(el.line, f"component {name!r}: implementation={impl!r}: only "
                         "co-simulation FMUs are supported")
        uri = el.attrib.get("source")
        info = None
        if not uri:
            self.problem(el.line, f"component {name!r} has no source")
            path = None
        else:
            path, msg = resolve_source(uri, self.dir, self.confine)
            if msg:
                self.problem(el.line, f"component {name!r}: {msg}")
            elif not path.is_file():
                self.problem(el.line, f"component {name!r}: FMU file not found: source="
                             f"{uri!r} (looked for {path})")
            else:
                try:
                    info = fmu_info(path)
                except (ValueError, OSError) as exc:
                    self.problem(el.line, f"component {name!r}: cannot read the "
                                 f"modelDescription of {path.name}: {exc}")
                else:
                    if info.model_identifier is None:
                        self.problem(el.line, f"component {name!r}: {path.name} does not "
                                     "support co-simulation")
                        info = None
        comp = Component(name=name, source=str(path) if path else (uri or ""))
        self.system.components.append(comp)
        if info is not None:
            self.fmus[name] = info
            for uname, udef in info.units.items():
                known = self.system.units.get(uname)
                if known is None:
                    self.system.units[uname] = udef
                elif not known.same_as(udef):
                    where = "ssd:Units" if uname in self.ssd_units else "another FMU"
                    self.problem(el.line, f"component {name!r}: unit {uname!r} of "
                                 f"{Path(path).name} differs from its definition in {where}")
        conns = el.find(NS_SSD, "Connectors")
        seen = {}
        for c in conns.findall(NS_SSD, "Connector") if conns is not None else ():
            conn = self._connector(c, name, info)
            if conn is None:
                continue
            if conn.name in seen:
                self.problem(c.line, f"connector {name}.{conn.name} declared twice (first on "
                             f"line {seen[conn.name]})")
                continue
            seen[conn.name] = c.line
            comp.connectors.append(conn)
        self._bindings(el, comp)

    def _connector(self, c, comp, info):
        cname = c.attrib.get("name")
        kind = c.attrib.get("kind")
        if not cname:
            self.problem(c.line, f"connector of {comp!r} without a name")
            return None
        where = f"connector {comp}.{cname}"
        if kind not in KINDS:
            self.problem(c.line, f"{where}: kind={kind!r} must be one of {', '.join(KINDS)}")
            return None
        typed = [t for t in c.children if t.ns == NS_SSC and t.tag in CONNECTOR_TYPES]
        ctype = typed[0].tag if typed else None
        unit = typed[0].attrib.get("unit") if typed and ctype == "Real" else None
        line = typed[0].line if typed else c.line
        if ctype == "Binary":
            self.problem(line, f"{where}: ssc:Binary connectors are not supported")
            return None
        var = info.variables.get(cname) if info else None
        if info is not None:
            if var is None:
                self.problem(c.line, f"{where}: the FMU has no variable {cname!r}")
            else:
                if kind == "inout":
                    self.problem(c.line, f"{where}: kind 'inout' has no FMI 2.0 causality")
                elif var.causality not in CAUSALITY[kind]:
                    self.problem(c.line, f"{where}: kind={kind!r} but the FMU variable has "
                                 f"causality {var.causality!r}")
                vtype = var.type
                if ctype is None:
                    ctype = vtype
                elif ctype != vtype and not (ctype == "Enumeration" and vtype == "Integer"):
                    self.problem(line, f"{where}: type ssc:{ctype} but the FMU variable is "
                                 f"{vtype}")
        ctype = ctype or "Real"
        fmu_unit = info.unit_of(cname) if (info and var is not None) else None
        if unit is not None:
            udef = self.system.units.get(unit)
            if unit not in self.ssd_units and (info is None or unit not in info.units):
                self.problem(line, f"{where}: unknown unit {unit!r} (define it in ssd:Units)")
            elif fmu_unit is not None and udef is not None:
                fdef = self.fmus_unit(info, fmu_unit)
                if fdef is not None and not udef.same_as(fdef):
                    self.problem(line, f"{where}: unit {unit!r} but the FMU variable is in "
                                 f"{fmu_unit!r}; declare the FMU's unit and convert on the "
                                 "connection")
        elif ctype == "Real":
            unit = fmu_unit
        return Connector(name=cname, kind=kind, type=ctype, unit=unit)

    def fmus_unit(self, info, name):
        """Definition of unit ``name`` as the FMU uses it."""
        return info.units.get(name) or self.ssd_units.get(name) or self.system.units.get(name)

    # -- parameters
    def _bindings(self, el, comp):
        pbs = el.find(NS_SSD, "ParameterBindings")
        if pbs is None:
            return
        for b in pbs.findall(NS_SSD, "ParameterBinding"):
            btype = b.attrib.get("type", "application/x-ssp-parameter-set")
            if btype != "application/x-ssp-parameter-set":
                self.problem(b.line, f"parameter binding type={btype!r} is not supported")
                continue
            if b.find(NS_SSD, "ParameterMapping") is not None:
                self.problem(b.line, "ssd:ParameterMapping is not supported")
            if b.attrib.get("sourceBase", "SSD") != "SSD":
                self.problem(b.line, "sourceBase='component' is not supported")
                continue
            prefix = b.attrib.get("prefix", "")
            source = b.attrib.get("source")
            inline = b.find(NS_SSD, "ParameterValues")
            if source and inline is not None:
                self.problem(b.line, "parameter binding with both a source and inline "
                             "ssd:ParameterValues")
            if source:
                path, msg = resolve_source(source, self.dir, self.confine)
                if msg:
                    self.problem(b.line, f"parameter binding: {msg}")
                    continue
                if not path.is_file():
                    self.problem(b.line, f"parameter binding: file not found: source="
                                 f"{source!r} (looked for {path})")
                    continue
                try:
                    root = parse_file(path)
                except SSPError as exc:
                    self.problems.extend(exc.problems)
                    continue
                params, units, probs = parse_parameter_set(root, str(path))
                self.problems.extend(probs)
                self._apply(params, units, prefix, comp, str(path))
                if comp is not None:
                    comp.parameter_sources.append(str(path))
            elif inline is not None:
                sets = inline.findall(NS_SSV, "ParameterSet")
                if len(sets) != 1:
                    self.problem(inline.line, "ssd:ParameterValues must hold one "
                                 "ssv:ParameterSet")
                    continue
                params, units, probs = parse_parameter_set(sets[0], self.file)
                self.problems.extend(probs)
                self._apply(params, units, prefix, comp, self.file)
            else:
                self.problem(b.line, "parameter binding with neither a source nor "
                             "ssd:ParameterValues")

    def _target(self, full, comp):
        """(Component, variable name) that the full parameter name sets, or a message."""
        if comp is not None:
            return comp, full, None
        names = sorted((c.name for c in self.system.components), key=len, reverse=True)
        for n in names:
            if full.startswith(n + "."):
                return self.system.component(n), full[len(n) + 1:], None
        return None, None, ("names no component of the system (expected "
                            "'<component>.<variable>')")

    def _apply(self, params, set_units, prefix, comp, file):
        for p in params:
            full = prefix + p.name
            target, var_name, msg = self._target(full, comp)
            where = f"parameter {full!r}"
            if msg:
                self.problems.append(Problem(file, p.line, f"{where} {msg}"))
                continue
            if p.value is None:  # invalid literal, already reported
                continue
            info = self.fmus.get(target.name)
            value = p.value
            if info is not None:
                var = info.variables.get(var_name)
                if var is None:
                    self.problems.append(Problem(file, p.line, f"{where}: component "
                                                 f"{target.name!r} has no variable "
                                                 f"{var_name!r}"))
                    continue
                if var.causality not in ("parameter", "input") or var.variability == "constant":
                    self.problems.append(Problem(
                        file, p.line, f"{where}: {target.name}.{var_name} has causality "
                        f"{var.causality!r} and variability {var.variability!r}; only "
                        "parameters and inputs can be set"))
                    continue
                if var.type not in VALUE_FITS[p.type]:
                    self.problems.append(Problem(
                        file, p.line, f"{where}: value {value!r} (ssv:{p.type}) does not fit "
                        f"the {var.type} variable {target.name}.{var_name}"))
                    continue
                if var.type == "Real":
                    value = float(value)
                if p.unit is not None:
                    value = self._convert(p, value, set_units, info.unit_of(var_name), info,
                                          file, where)
                    if value is None:
                        continue
            elif p.unit is not None and p.unit not in set_units and p.unit not in self.ssd_units:
                self.problems.append(Problem(file, p.line, f"{where}: unknown unit {p.unit!r}"))
                continue
            target.parameters[var_name] = value

    def _convert(self, p, value, set_units, var_unit, info, file, where):
        src = set_units.get(p.unit) or self.ssd_units.get(p.unit) or info.units.get(p.unit)
        if src is None:
            self.problems.append(Problem(file, p.line, f"{where}: unknown unit {p.unit!r} "
                                         "(define it in ssv:Units or ssd:Units)"))
            return None
        if var_unit is None:
            return value
        dst = self.fmus_unit(info, var_unit)
        if dst is None:
            return value
        conv = conversion(src, dst)
        if conv is None:
            self.problems.append(Problem(
                file, p.line, f"{where} = {value!r} {p.unit}: unit {p.unit!r} "
                f"[{src.dimension()}] is incompatible with the variable's unit {var_unit!r} "
                f"[{dst.dimension()}]"))
            return None
        return conv[0] * value + conv[1]

    # -- connections
    def _connections(self, sysnode):
        conns = sysnode.find(NS_SSD, "Connections")
        if conns is None:
            return
        comps = {c.name: c for c in self.system.components}
        driven = {}
        for c in conns.findall(NS_SSD, "Connection"):
            a = c.attrib
            se, sc = a.get("startElement"), a.get("startConnector")
            ee, ec = a.get("endElement"), a.get("endConnector")
            text = f"connection {se or '<system>'}.{sc} -> {ee or '<system>'}.{ec}"
            if not se or not ee:
                self.problem(c.line, f"{text}: connections to system connectors are not "
                             "supported (flat systems only)")
                continue
            ends = []
            for elem, conn, role in ((se, sc, "start"), (ee, ec, "end")):
                comp = comps.get(elem)
                if comp is None:
                    self.problem(c.line, f"{text}: {role}Element {elem!r} is not a component "
                                 "of the system")
                    ends.append(None)
                    continue
                k = next((x for x in comp.connectors if x.name == conn), None)
                if k is None:
                    self.problem(c.line, f"{text}: {elem} has no connector {conn!r} (declare "
                                 "it in ssd:Connectors)")
                ends.append(k)
            start, end = ends
            if start is None or end is None:
                continue
            ok = True
            if start.kind not in START_KINDS:
                self.problem(c.line, f"{text}: starts at a connector of kind {start.kind!r} "
                             f"(expected {' or '.join(START_KINDS)})")
                ok = False
            if end.kind not in END_KINDS:
                self.problem(c.line, f"{text}: ends at a connector of kind {end.kind!r} "
                             f"(expected {' or '.join(END_KINDS)})")
                ok = False
            if start.type != end.type:
                self.problem(c.line, f"{text}: connects {start.type} to {end.type}")
                ok = False
            key = (ee, ec)
            if key in driven:
                self.problem(c.line, f"{text}: {ee}.{ec} is already driven by the connection "
                             f"on line {driven[key]}")
                ok = False
            driven[key] = c.line
            factor, offset = self._transformation(c, text, start)
            suppress = a.get("suppressUnitConversion", "false").strip()
            if suppress not in ("true", "false", "1", "0"):
                self.problem(c.line, f"{text}: suppressUnitConversion={suppress!r} is not a "
                             "boolean")
                suppress = "false"
            if suppress in ("false", "0") and start.unit and end.unit and start.type == "Real":
                ua, ub = self.system.units.get(start.unit), self.system.units.get(end.unit)
                if ua is not None and ub is not None:
                    conv = conversion(ua, ub)
                    if conv is None:
                        self.problem(c.line, f"{text}: incompatible units {start.unit!r} "
                                     f"[{ua.dimension()}] -> {end.unit!r} [{ub.dimension()}]")
                        ok = False
                    elif factor is not None:
                        factor, offset = factor * conv[0], factor * conv[1] + offset
            if ok and factor is not None:
                self.system.connections.append(Connection(se, sc, ee, ec, factor, offset))

    def _transformation(self, c, text, start):
        ts = [t for t in c.children if t.ns == NS_SSC and t.tag.endswith("Transformation")]
        if not ts:
            return 1.0, 0.0
        t = ts[0]
        if t.tag != "LinearTransformation":
            self.problem(t.line, f"{text}: ssc:{t.tag} is not supported")
            return None, None
        if start.type != "Real":
            self.problem(t.line, f"{text}: ssc:LinearTransformation on a {start.type} "
                         "connection (Real only)")
            return None, None
        f = _float(t.attrib.get("factor", "1"), "factor", self.file, t.line, self.problems)
        o = _float(t.attrib.get("offset", "0"), "offset", self.file, t.line, self.problems)
        if f is None or o is None:
            return None, None
        return f, o

    # -- experiment
    def _experiment(self, de):
        s = self.system
        if de is None:
            return
        if "startTime" in de.attrib:
            v = _float(de.attrib["startTime"], "startTime", self.file, de.line, self.problems)
            s.start_time = v if v is not None else 0.0
        if "stopTime" in de.attrib:
            s.stop_time = _float(de.attrib["stopTime"], "stopTime", self.file, de.line,
                                 self.problems)
        if s.stop_time is not None and not s.stop_time > s.start_time:
            self.problem(de.line, f"stopTime={s.stop_time!r} must be > startTime="
                         f"{s.start_time!r}")
        anns = de.find(NS_SSD, "Annotations")
        for ann in anns.findall(NS_SSC, "Annotation") if anns is not None else ():
            if ann.attrib.get("type") != "com.opensimulationplatform":
                continue
            for node in ann.iter():
                if node.tag == "FixedStepAlgorithm" and "baseStepSize" in node.attrib:
                    text = node.attrib["baseStepSize"]
                elif node.tag == "FixedStepMaster" and "stepSize" in node.attrib:
                    text = node.attrib["stepSize"]
                else:
                    continue
                h = _float(text, node.tag + " step size", self.file, node.line, self.problems)
                if h is not None and not h > 0:
                    self.problem(node.line, f"step size {h!r} must be > 0")
                elif h is not None and s.step_size is None:
                    s.step_size = h


def check_ssd(path, *, confine=None):
    """Read an SSD and collect its problems without raising.

    Parameters
    ----------
    path : str or path-like
        The SSD file.
    confine : str or path-like, optional
        A folder that every FMU source must lie in (for an unpacked archive).

    Returns
    -------
    system : System or None
        ``None`` when the file could not be parsed at all.
    problems : list of Problem
    """
    r = _Reader(path, confine)
    system = r.read()
    return system, r.problems


def read_ssd(path):
    """Read an SSD file into a :class:`~shockfmu.ssp.model.System`.

    Parameters
    ----------
    path : path-like
        The ``.ssd`` file. Relative component and ``.ssv`` sources resolve
        against its folder (then its ``resources/`` folder).

    Returns
    -------
    System
        Flat system; component sources are absolute paths; parameters, units
        and connection factors resolved (see the module docstring).

    Raises
    ------
    SSPError
        Listing every problem with file and line.
    """
    system, problems = check_ssd(path)
    if problems:
        raise SSPError(problems)
    return system


def read_ssp(path, extract_dir, ssd_name="SystemStructure.ssd"):
    """Unpack an ``.ssp`` archive into ``extract_dir`` and read its SSD.

    Returns
    -------
    System
        The system, its sources resolved into ``extract_dir``.

    Parameters
    ----------
    path : path-like
        The archive.
    extract_dir : path-like
        Where to unpack (created if needed). FMUs stay there: the returned
        system's sources point into it.
    ssd_name : str
        The SSD inside the archive (default the standard one).

    Raises
    ------
    SSPError
        If a member escapes the folder (``..``, absolute path, symlink), or
        for any problem of the SSD; sources pointing outside the extracted
        package are refused too.
    """
    from shockfmu.ssp._archive import unpack_ssp

    unpack_ssp(path, extract_dir, ssd_name)
    ssd = Path(extract_dir) / ssd_name
    if not ssd.is_file():
        raise SSPError([Problem(str(path), None, f"no {ssd_name} in the archive")])
    system, problems = check_ssd(ssd, confine=Path(extract_dir))
    if problems:
        raise SSPError(problems)
    return system


__all__ = ["read_ssd", "read_ssp", "check_ssd", "fmu_info", "resolve_source"]
