"""Write the complete modelDescription.xml of a unit's FMU.

pythonfmu writes variables without units, no ``InitialUnknowns`` and no
dependencies. The builder therefore writes the whole modelDescription from the
unit's declaration (:func:`shockfmu.fmu.slave.layout`, the same table the
slave registers its variables from) and takes from pythonfmu's file only what
its binary defines (model identifier, log categories), after checking that
both agree on every name, type and value reference.

What is written (FMI 2.0, section 2.2):

* ``UnitDefinitions``: every unit symbol used, with its SI ``BaseUnit``
  exponents from :data:`shockfmu.physics.unit.UNITS`;
* parameters: ``causality="parameter" variability="fixed" initial="exact"``
  with ``start``; inputs: ``causality="input" variability="continuous"`` with
  ``start`` (no ``initial``, as the standard requires for inputs); outputs:
  ``causality="output" variability="continuous" initial="calculated"`` without
  ``start``; ``unit``, ``min`` and ``max`` (where declared) on every Real;
  ``derivative`` on an input that is the rate of another input
  (:attr:`shockfmu.physics.unit.Var.derivative_of`: the unit ramps that input
  by this one over a step);
* ``ModelStructure/Outputs``: every output, ``dependencies`` = the inputs of
  its ``depends_on`` (``""`` when it depends on no input);
* ``ModelStructure/InitialUnknowns``: every output (all have
  ``initial="calculated"``), depending on the inputs of its ``depends_on`` and
  on every parameter (the Knowns of initialisation mode are the inputs and the
  variables with ``initial="exact"``; a unit does not declare which
  parameters an output uses, so all are listed);
* ``dependenciesKind="dependent"`` throughout: the forces depend on ``v`` and
  ``R_load`` non-linearly (direction-dependent damping, friction,
  ``1/(R_internal + R_load)``), which the kinds ``fixed``/``constant``
  (a factor ``p*v``) would misstate;
* ``DefaultExperiment``: start 0, stop ``DEFAULT_STOP_TIME`` (1 s) and step
  ``DEFAULT_STEP_SIZE`` (1 ms) unless the unit class sets these attributes.
"""

import math
import xml.etree.ElementTree as ET

from shockfmu.errors import BuildError
from shockfmu.fmu.slave import layout
from shockfmu.physics.unit import UNITS

#: Default communication step [s] and stop time [s] of the DefaultExperiment.
DEFAULT_STEP_SIZE = 1e-3
DEFAULT_STOP_TIME = 1.0

_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _num(x, what):
    """An xs:double (shortest round-trip repr); refuses NaN and infinity."""
    x = float(x)
    if not math.isfinite(x):
        raise BuildError(f"{what} = {x}: must be finite in the modelDescription")
    return repr(x)


def check_declaration(unit, units=UNITS):
    """All problems of a unit's declaration that would make a wrong modelDescription.

    Parameters
    ----------
    unit : type
        Unit class (protocol of :mod:`shockfmu.physics.unit`).
    units : dict
        Known unit symbols and their base-unit exponents.

    Returns
    -------
    list of str
        Empty when the declaration is complete and consistent.
    """
    problems = []
    rows = layout(unit)
    seen = set()
    inputs = {r.name for r in rows if r.kind == "input"}
    by_name = {r.name: r for r in rows}
    for r in rows:
        where = f"{unit.__name__}.{r.name}"
        if r.name in seen:
            problems.append(f"{where}: variable name declared twice")
        seen.add(r.name)
        if not r.description:
            problems.append(f"{where}: no description")
        if r.type == "Real":
            if not r.unit:
                problems.append(f"{where}: no unit")
            elif r.unit not in units:
                problems.append(f"{where}: unit {r.unit!r} is not in shockfmu.physics.unit.UNITS")
        for label in ("min", "max"):
            bound = getattr(r, label)
            if bound is not None and not math.isfinite(bound):
                problems.append(f"{where}: {label} = {bound} must be finite")
        if r.kind != "output" and r.type != "String":
            if not isinstance(r.start, (int, float)) or not math.isfinite(r.start):
                problems.append(f"{where}: start = {r.start!r} must be a finite number")
            else:
                if r.min is not None and r.start < r.min:
                    problems.append(f"{where}: start = {r.start!r} < min = {r.min!r}")
                if r.max is not None and r.start > r.max:
                    problems.append(f"{where}: start = {r.start!r} > max = {r.max!r}")
        for dep in r.depends_on:
            if dep not in inputs:
                problems.append(f"{where}: depends_on names {dep!r}, which is not an input")
        if r.derivative_of is not None:
            problems += _rate_problems(where, r, by_name.get(r.derivative_of), units)
    for entry in getattr(unit, "INTEGER_PARAMETERS", ()):
        if isinstance(entry, str) and entry not in {p.name for p in unit.PARAMETERS}:
            problems.append(f"{unit.__name__}.INTEGER_PARAMETERS names {entry!r}, which is not "
                            "in PARAMETERS")
    if any(r.depends_on for r in rows) and not callable(getattr(unit, "evaluate", None)):
        problems.append(f"{unit.__name__}: outputs declare depends_on (feed-through) but the "
                        "unit has no evaluate() to compute them from new inputs")
    return problems


def _rate_problems(where, rate, value, units):
    """What is wrong with ``rate`` declared as the rate of the variable ``value``."""
    if rate.kind != "input":
        return [f"{where}: derivative_of is declared for inputs only, this is an {rate.kind}"]
    if value is None or value.kind != "input" or value.type != "Real":
        return [f"{where}: derivative_of names {rate.derivative_of!r}, which is not a Real "
                "input"]
    if value is rate:
        return [f"{where}: derivative_of names the variable itself"]
    if rate.unit in units and value.unit in units:
        expect = dict(units[value.unit])
        expect["s"] = expect.get("s", 0) - 1
        got = units[rate.unit]
        if any(expect.get(b, 0) != got.get(b, 0) for b in _BASE_UNITS):
            return [f"{where}: unit {rate.unit!r} is not that of {value.name!r} "
                    f"({value.unit!r}) per second"]
    return []


def _unit_definitions(symbols, units):
    node = ET.Element("UnitDefinitions")
    for symbol in symbols:
        u = ET.SubElement(node, "Unit", name=symbol)
        exps = units[symbol]
        ET.SubElement(u, "BaseUnit", {b: str(exps[b]) for b in _BASE_UNITS if exps.get(b)})
    return node


def _scalar_variable(r, index):
    attrib = {"name": r.name, "valueReference": str(r.vr), "description": r.description}
    if r.kind == "parameter":
        attrib.update(causality="parameter", variability="fixed", initial="exact")
    elif r.kind == "input":
        attrib.update(causality="input", variability="continuous")
    else:
        attrib.update(causality="output", variability="continuous", initial="calculated")
    sv = ET.Element("ScalarVariable", attrib)
    typed = {}
    what = f"{r.name}"
    if r.type == "Real":
        typed["unit"] = r.unit
    if r.start is not None:
        if r.type == "Real":
            typed["start"] = _num(r.start, f"{what}.start")
        elif r.type == "Integer":
            typed["start"] = str(int(r.start))
        else:
            typed["start"] = str(r.start)
    for label in ("min", "max"):
        bound = getattr(r, label)
        if bound is not None:
            typed[label] = (_num(bound, f"{what}.{label}") if r.type == "Real"
                            else str(int(bound)))
    if r.derivative_of is not None:
        typed["derivative"] = str(index[r.derivative_of])
    ET.SubElement(sv, r.type, typed)
    return sv


def _check_against_pythonfmu(rows, reference):
    """The variables pythonfmu registered must match the layout exactly."""
    theirs = {}
    for sv in reference.iter("ScalarVariable"):
        typ = next(iter(sv)).tag if len(sv) else None
        theirs[sv.get("name")] = (int(sv.get("valueReference")), typ)
    ours = {r.name: (r.vr, r.type) for r in rows}
    if theirs != ours:
        raise BuildError(f"pythonfmu registered {theirs}, the layout says {ours}")


def model_description(unit, reference, *, model_identifier, guid, generation_tool, version,
                      author="shockfmu", units=UNITS):
    """The complete modelDescription.xml of ``unit``'s FMU.

    Parameters
    ----------
    unit : type
        Unit class (protocol of :mod:`shockfmu.physics.unit`).
    reference : bytes
        The modelDescription.xml pythonfmu wrote for the slave.
    model_identifier, guid, generation_tool, version, author : str
        Attributes of the FMU.
    units : dict
        Unit symbol -> base-unit exponents.

    Returns
    -------
    bytes
        UTF-8 XML.

    Raises
    ------
    BuildError
        When the declaration is incomplete (see :func:`check_declaration`)
        or pythonfmu's variables differ from the layout.
    """
    problems = check_declaration(unit, units)
    if problems:
        raise BuildError(f"cannot describe {unit.__name__}:\n  " + "\n  ".join(problems))
    ref = ET.fromstring(reference)
    rows = layout(unit)
    _check_against_pythonfmu(rows, ref)

    ref_cs = ref.find("CoSimulation")
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": f"shockfmu.{unit.NAME}",
        "guid": guid,
        "description": unit.DESCRIPTION,
        "author": author,
        "version": version,
        "generationTool": generation_tool,
        "generationDateAndTime": ref.get("generationDateAndTime"),
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": ref_cs.get("modelIdentifier"),
        "needsExecutionTool": "true",  # a Python interpreter
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    })
    if ref_cs.get("modelIdentifier") != model_identifier:
        raise BuildError(f"pythonfmu wrote model identifier {ref_cs.get('modelIdentifier')!r}, "
                         f"expected {model_identifier!r}")
    symbols = sorted({r.unit for r in rows if r.type == "Real"})
    root.append(_unit_definitions(symbols, units))
    categories = ref.find("LogCategories")
    if categories is not None:
        root.append(categories)
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0.0",
        "stopTime": _num(getattr(unit, "DEFAULT_STOP_TIME", DEFAULT_STOP_TIME), "stopTime"),
        "stepSize": _num(getattr(unit, "DEFAULT_STEP_SIZE", DEFAULT_STEP_SIZE), "stepSize"),
    })
    # ScalarVariable indices are 1-based positions in ModelVariables (= vr + 1 here).
    index = {r.name: r.vr + 1 for r in rows}
    variables = ET.SubElement(root, "ModelVariables")
    for r in rows:
        variables.append(_scalar_variable(r, index))

    parameters = [index[r.name] for r in rows if r.kind == "parameter"]
    outputs = [r for r in rows if r.kind == "output"]
    structure = ET.SubElement(root, "ModelStructure")
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for r in outputs:
            deps = sorted(index[d] for d in r.depends_on)
            ET.SubElement(node, "Unknown", {
                "index": str(index[r.name]),
                "dependencies": " ".join(map(str, deps)),
                "dependenciesKind": " ".join(["dependent"] * len(deps)),
            })
        node = ET.SubElement(structure, "InitialUnknowns")
        for r in outputs:
            deps = sorted(parameters + [index[d] for d in r.depends_on])
            ET.SubElement(node, "Unknown", {
                "index": str(index[r.name]),
                "dependencies": " ".join(map(str, deps)),
                "dependenciesKind": " ".join(["dependent"] * len(deps)),
            })
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
