"""Write SSP 1.0 system structure descriptions and pack them as ``.ssp`` archives.

What the written files are shaped by (each reader's limits, measured):

* libcosim reads elements by their literal names, so the prefixes are always
  ``ssd:``, ``ssc:``, ``ssv:``; it needs an explicit type in every connector
  (``<ssc:Real/>``); it cannot run without a step size, which it takes from
  ``ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type=
  "com.opensimulationplatform"]/osp:Algorithm/osp:FixedStepAlgorithm/@baseStepSize``
  (an ``osp:SimulationInformation/osp:FixedStepMaster`` annotation is not
  enough); it applies ``ssc:LinearTransformation`` and the *first*
  parameter binding of each component (an ``.ssv`` file or inline
  ``ssd:ParameterValues``) but ignores units (of connectors and of parameter
  values), further bindings, system-level bindings and the binding
  ``prefix``.
* fmpy's ``simulate_ssp`` validates the SSD and every bound ``.ssv`` against
  the SSP 1.0 schemas, then ignores bindings, transformations and units.

Hence: each component gets one binding with bare variable names -- its
``.ssv`` when that file alone gives exactly its parameters in the FMU's
units, else all its parameters inline; a
connection between connectors of different units carries the whole affine
map (unit conversion folded in) as ``ssc:LinearTransformation`` with
``suppressUnitConversion="true"``, which means the same to a reader that
converts units (SSP 1.0: the transformation replaces the conversion) and to
one that does not (libcosim).
"""

import os
import shutil
import tempfile
import zipfile
from dataclasses import replace
from pathlib import Path, PurePosixPath

import shockfmu
from shockfmu.errors import SSPError
from shockfmu.ssp._archive import unpack_ssp
from shockfmu.ssp._xml import NS_OSP, NS_SSC, NS_SSD, NS_SSV, E, Problem, fmt_real, to_xml
from shockfmu.ssp.ssd import fmu_info, read_ssd
from shockfmu.ssp.ssv import parameter_set_element, read_ssv, units_element
from shockfmu.ssp.units import KNOWN, conversion

OSP_ANNOTATION = "com.opensimulationplatform"


def _relative(path, base_dir):
    """``path`` relative to ``base_dir`` with ``/`` separators (absolute if on another drive)."""
    try:
        rel = os.path.relpath(os.path.abspath(path), os.path.abspath(base_dir))
    except ValueError:  # another drive (Windows)
        return Path(os.path.abspath(path)).as_uri()
    return PurePosixPath(*Path(rel).parts).as_posix()


def _variable_types(source):
    """Variable name -> FMI type of the FMU at ``source``, or ``{}`` if it cannot be read."""
    try:
        return {n: v.type for n, v in fmu_info(source).variables.items()}
    except (OSError, ValueError):
        return {}


def _typed(value, vtype):
    """``value`` as the Python type that writes as ``vtype`` (Real, Integer, ...)."""
    if vtype == "Real" and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if vtype in ("Integer", "Enumeration") and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _unit_def(name, system):
    return system.units.get(name) or KNOWN.get(name)


def _bindings(comp, types):
    """``(source or None, inline parameters)`` of the one binding written for ``comp``.

    libcosim applies only the *first* parameter binding of a component and
    ignores the units of the values, so the ``.ssv`` is referenced only when
    it is the component's single source and its values, as written, are
    exactly the component's parameters; otherwise every parameter is written
    inline, in the FMU variable's unit.
    """
    params = {k: _typed(v, types.get(k)) for k, v in comp.parameters.items()}
    if len(comp.parameter_sources) == 1:
        raw = {k: _typed(v, types.get(k)) for k, v in read_ssv(comp.parameter_sources[0]).items()}
        if raw.keys() == params.keys() and all(
                raw[k] == params[k] and type(raw[k]) is type(params[k]) for k in raw):
            return comp.parameter_sources[0], {}
    return None, params


def system_element(system, ssd_dir, units=True):
    """The ``ssd:SystemStructureDescription`` element of ``system`` (see :func:`write_ssd`).

    Parameters
    ----------
    system : System
        The system.
    ssd_dir : str or path-like
        Folder the SSD will be written to (sources are made relative to it).
    units : bool
        Whether to write the units of connectors and parameters.

    Returns
    -------
    Element
        The root element.

    Raises
    ------
    SSPError
        Listing every problem (no fixed step size, a source that cannot be written, ...).
    """
    problems = []
    if system.step_size is None or not system.step_size > 0:
        problems.append(f"system {system.name!r}: step_size = {system.step_size!r}; libcosim "
                        "cannot run an SSD without a fixed step size")
    root = E("ssd:SystemStructureDescription", {
        "xmlns:ssd": NS_SSD, "xmlns:ssc": NS_SSC, "xmlns:ssv": NS_SSV, "xmlns:osp": NS_OSP,
        "version": "1.0", "name": system.name,
        "generationTool": f"shockfmu {shockfmu.__version__}",
        **({"description": system.description} if system.description else {}),
    })
    sysel = root.add(E("ssd:System", {"name": system.name}))
    elements = sysel.add(E("ssd:Elements"))
    used_units = []
    connectors = {}
    for comp in system.components:
        el = elements.add(E("ssd:Component", {"name": comp.name,
                                              "source": _relative(comp.source, ssd_dir)}))
        if comp.connectors:
            cs = el.add(E("ssd:Connectors"))
            for c in comp.connectors:
                connectors[(comp.name, c.name)] = c
                unit = c.unit if (units and c.type == "Real") else None
                if unit is not None:
                    used_units.append(unit)
                cs.add(E("ssd:Connector", {"name": c.name, "kind": c.kind},
                         [E(f"ssc:{c.type}", {"unit": unit})]))
        source, inline = _bindings(comp, _variable_types(comp.source))
        if source is not None:
            el.add(E("ssd:ParameterBindings", {}, [
                E("ssd:ParameterBinding", {"source": _relative(source, ssd_dir)})]))
        elif inline:
            # One name for every set of the system: an importer that applies one named
            # set (ecos: --parameterSet NAME) then applies all of them.
            pset = parameter_set_element(system.name, inline, declare_ns=False)
            el.add(E("ssd:ParameterBindings", {}, [
                E("ssd:ParameterBinding", {}, [E("ssd:ParameterValues", {}, [pset])])]))
    if system.connections:
        conns = sysel.add(E("ssd:Connections"))
        for k in system.connections:
            a = connectors.get((k.start_element, k.start_connector))
            b = connectors.get((k.end_element, k.end_connector))
            for end, (el, cn) in ((a, (k.start_element, k.start_connector)),
                                  (b, (k.end_element, k.end_connector))):
                if end is None:
                    problems.append(f"connection {k.start_element}.{k.start_connector} -> "
                                    f"{k.end_element}.{k.end_connector}: no connector {el}.{cn}")
            suppress = None
            if a is not None and b is not None and a.unit and b.unit and a.unit != b.unit:
                ua, ub = _unit_def(a.unit, system), _unit_def(b.unit, system)
                if ua is not None and ub is not None and conversion(ua, ub) != (1.0, 0.0):
                    suppress = "true"  # the transformation below carries the conversion
            attrs = {"startElement": k.start_element, "startConnector": k.start_connector,
                     "endElement": k.end_element, "endConnector": k.end_connector,
                     "suppressUnitConversion": suppress}
            lt = None
            if (k.factor, k.offset) != (1.0, 0.0) or suppress:
                lt = E("ssc:LinearTransformation", {"factor": fmt_real(k.factor),
                                                     "offset": fmt_real(k.offset)})
            conns.add(E("ssd:Connection", attrs, [lt]))
    if problems:
        raise SSPError(problems)
    if units:
        root.add(units_element("ssd:Units", used_units, system.units))
    de = root.add(E("ssd:DefaultExperiment", {
        "startTime": fmt_real(system.start_time),
        "stopTime": fmt_real(system.stop_time) if system.stop_time is not None else None}))
    de.add(E("ssd:Annotations", {}, [
        E("ssc:Annotation", {"type": OSP_ANNOTATION}, [
            E("osp:Algorithm", {}, [
                E("osp:FixedStepAlgorithm", {"baseStepSize": fmt_real(system.step_size)})])])]))
    return root


def write_ssd(system, path, units=True):
    """Write ``system`` as an SSP 1.0 SSD file.

    Parameters
    ----------
    system : System
        Flat system; component sources and ``parameter_sources`` are paths
        (written relative to the SSD's folder); ``step_size`` must be set.
    path : path-like
        Output ``.ssd`` file; its folder must exist.
    units : bool
        Write connector units and their ``ssd:Units`` definitions (from
        ``system.units``, else :data:`shockfmu.ssp.units.KNOWN`).

    Raises
    ------
    SSPError
        If the step size is missing, a connection names an undeclared
        connector, or a unit has no definition.

    Notes
    -----
    Each component gets one parameter binding (libcosim reads only the
    first): its ``.ssv`` if ``parameter_sources`` is that one file and its
    values as written equal ``parameters``, else ``parameters`` inline. A
    connection gets ``ssc:LinearTransformation`` when ``(factor, offset) !=
    (1, 0)`` and ``suppressUnitConversion="true"`` when its connectors'
    units differ (the factor already converts them).
    """
    path = Path(path)
    text = to_xml(system_element(system, path.parent, units))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def _unique(name, taken):
    stem, suffix = os.path.splitext(name)
    k, out = 1, name
    while out in taken:
        k += 1
        out = f"{stem}_{k}{suffix}"
    taken.add(out)
    return out


def pack_ssp(ssd_path, out_path, extra_files=()):
    """Pack an SSD, its FMUs and ``.ssv`` files into an ``.ssp`` archive.

    Parameters
    ----------
    ssd_path : path-like
        The SSD; it is read (and must be free of problems) and rewritten as
        ``SystemStructure.ssd`` with sources under ``resources/``.
    out_path : path-like
        The archive to write.
    extra_files : iterable or dict
        More files to include: paths (stored as ``resources/<name>``) or a
        dict ``{name in the archive: path}``.

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    SSPError
        For any problem of the SSD, or an archive name that escapes the
        archive's folder.
    """
    system = read_ssd(ssd_path)
    out_path = Path(out_path)
    taken = set()
    members = {}  # arcname -> source path
    by_source = {}
    comps = []
    for comp in system.components:
        arc = by_source.get(comp.source)
        if arc is None:
            arc = by_source[comp.source] = "resources/" + _unique(Path(comp.source).name, taken)
            members[arc] = comp.source
        srcs = []
        for s in comp.parameter_sources:
            sarc = by_source.get(s)
            if sarc is None:
                sarc = by_source[s] = "resources/" + _unique(Path(s).name, taken)
                members[sarc] = s
            srcs.append(sarc)
        comps.append((comp, arc, srcs))
    if isinstance(extra_files, dict):
        extra = dict(extra_files)
    else:
        extra = {"resources/" + _unique(Path(p).name, taken): p for p in extra_files}
    bad = [n for n in extra if n.startswith("/") or "\\" in n
           or ".." in PurePosixPath(n).parts or n == "SystemStructure.ssd"]
    if bad:
        raise SSPError([Problem(str(out_path), None, f"archive name {n!r}: refused")
                        for n in bad])
    members.update(extra)
    with tempfile.TemporaryDirectory(prefix="shockfmu_ssp_") as tmp:
        stage = Path(tmp)
        packed = replace(system, components=[
            replace(comp, source=str(stage / arc),
                    parameter_sources=[str(stage / s) for s in srcs])
            for comp, arc, srcs in comps])
        for arc, src in members.items():
            target = stage / arc
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, target)
        write_ssd(packed, stage / "SystemStructure.ssd")
        tmp_out = out_path.with_name(f".{out_path.name}.{os.getpid()}.tmp")
        try:
            with zipfile.ZipFile(tmp_out, "w", zipfile.ZIP_DEFLATED) as zf:
                zf.write(stage / "SystemStructure.ssd", "SystemStructure.ssd")
                for arc in sorted(members):
                    zf.write(stage / arc, arc)
            os.replace(tmp_out, out_path)
        finally:
            if tmp_out.exists():
                tmp_out.unlink()
    return out_path


__all__ = ["write_ssd", "pack_ssp", "unpack_ssp", "system_element"]
