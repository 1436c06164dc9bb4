"""Tiny FMI 2.0 test units for the master's tests and benchmarks.

Each kind is a standard-library-only pythonfmu slave, built into a directory
of the caller's choosing by :func:`build_test_fmus`.  pythonfmu writes no
units and no ``dependencies`` into the modelDescription (FMI 2.0 then means
"every output depends on every input"), so the builder completes the
modelDescription with the units and the direct dependencies declared here.

==================  ==========================  ======================  ===================
kind                inputs                      outputs                 direct feed-through
==================  ==========================  ======================  ===================
``mass_spring``     ``F``, ``F_ext`` [N]        ``x``, ``v``, ``a``,    ``a`` on ``F``,
                                                ``E``                   ``F_ext``
``compliant_mass``  ``F``, ``F_ext``            same, ``v`` includes    ``v``, ``a`` on ``F``
                                                ``-tau F / m``
``integrator``      ``u``                       ``y`` (``y' = gain u``) none
``gain``            ``u``                       ``y = k u + b``         ``y`` on ``u``
``square``          ``u``                       ``y = u^2 + b``         ``y`` on ``u``
``passthrough``     ``u``                       ``y`` (``u`` at the     none
                                                last step)
``step_source``     none                        ``y`` (0, then          none
                                                ``amplitude``)
``failing``         ``u``                       ``y``                   none; discards the
                                                                        step that reaches
                                                                        ``t_fail``
==================  ==========================  ======================  ===================

``mass_spring`` (``m a = -k x - F + F_ext``, absorber between the mass and
the ground, port contract: ``F v > 0`` is power into the absorber) is stepped
exactly for inputs held over the step, so its energy ``E = k x^2/2 + m
v^2/2`` changes by exactly ``(F_ext - F) (x(t+h) - x(t))``.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["KINDS", "build_test_fmus"]

_HEADER = '''\
"""shockfmu master test unit {kind!r} (generated; standard library only)."""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

_P = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
_IN = dict(causality=Fmi2Causality.input)
_OUT = dict(causality=Fmi2Causality.output)
'''

_FOOTER = '''

# pythonfmu 0.7 executes this script again for every instance and releases one
# reference to its globals too many; keep one more so the next instance works.
_G = globals()
_G.setdefault("_globals_refs", []).append(_G)
'''

_MASS = '''
class {cls}(Fmi2Slave):
    description = "Mass on a spring, absorber force F and external force F_ext as inputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m, self.k, self.tau, self.x0, self.v0 = 250.0, 15825.0, {tau}, 0.0, 0.0
        self.F = self.F_ext = 0.0
        self.xs = self.vs = 0.0
        for name in ("m", "k", "tau", "x0", "v0"):
            self.register_variable(Real(name, **_P))
        self.register_variable(Real("F", **_IN))
        self.register_variable(Real("F_ext", **_IN))
        self.register_variable(Real("x", getter=lambda: self.xs, **_OUT))
        self.register_variable(Real("v", getter=lambda: self.vs - self.tau * self.F / self.m,
                                    **_OUT))
        self.register_variable(Real("a", getter=lambda: (-self.k * self.xs - self.F
                                                         + self.F_ext) / self.m, **_OUT))
        self.register_variable(Real("E", getter=lambda: 0.5 * self.k * self.xs ** 2
                                    + 0.5 * self.m * self.vs ** 2, **_OUT))

    def exit_initialization_mode(self):
        self.xs, self.vs = self.x0, self.v0

    def do_step(self, t, h):
        w = math.sqrt(self.k / self.m)
        xp = (self.F_ext - self.F) / self.k
        c, s = math.cos(w * h), math.sin(w * h)
        d = self.xs - xp
        self.xs, self.vs = xp + d * c + self.vs / w * s, -d * w * s + self.vs * c
        return True

    def _get_fmu_state(self):
        return {{"xs": self.xs, "vs": self.vs, "F": self.F, "F_ext": self.F_ext}}

    def _set_fmu_state(self, s):
        self.xs, self.vs, self.F, self.F_ext = s["xs"], s["vs"], s["F"], s["F_ext"]
'''

_INTEGRATOR = '''
class {cls}(Fmi2Slave):
    description = "Integrator y' = gain u"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain, self.y0, self.u, self.y = 1.0, 0.0, 0.0, 0.0
        self.register_variable(Real("gain", **_P))
        self.register_variable(Real("y0", **_P))
        self.register_variable(Real("u", **_IN))
        self.register_variable(Real("y", **_OUT))

    def exit_initialization_mode(self):
        self.y = self.y0

    def do_step(self, t, h):
        self.y += self.gain * self.u * h
        return True

    def _get_fmu_state(self):
        return {{"u": self.u, "y": self.y}}

    def _set_fmu_state(self, s):
        self.u, self.y = s["u"], s["y"]
'''

_GAIN = '''
class {cls}(Fmi2Slave):
    description = "Static map y = {expr}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k, self.b, self.u = 1.0, 0.0, 0.0
        self.register_variable(Real("k", **_P))
        self.register_variable(Real("b", **_P))
        self.register_variable(Real("u", **_IN))
        self.register_variable(Real("y", getter=lambda: {expr}, **_OUT))

    def do_step(self, t, h):
        return True

    def _get_fmu_state(self):
        return {{"u": self.u}}

    def _set_fmu_state(self, s):
        self.u = s["u"]
'''

_PASSTHROUGH = '''
class {cls}(Fmi2Slave):
    description = "Does nothing: y takes the value of u at each step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = self.y = 0.0
        self.register_variable(Real("u", **_IN))
        self.register_variable(Real("y", **_OUT))

    def do_step(self, t, h):
        self.y = self.u
        return True

    def _get_fmu_state(self):
        return {{"u": self.u, "y": self.y}}

    def _set_fmu_state(self, s):
        self.u, self.y = s["u"], s["y"]
'''

_STEP = '''
class {cls}(Fmi2Slave):
    description = "Step source: y = 0 before t_event, amplitude from t_event on"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t_event, self.amplitude, self.y = 0.5, 1.0, 0.0
        self.register_variable(Real("t_event", **_P))
        self.register_variable(Real("amplitude", **_P))
        self.register_variable(Real("y", **_OUT))

    def do_step(self, t, h):
        self.y = self.amplitude if t + h >= self.t_event - 1e-12 else 0.0
        return True

    def _get_fmu_state(self):
        return {{"y": self.y}}

    def _set_fmu_state(self, s):
        self.y = s["y"]
'''

_FAILING = '''
class {cls}(Fmi2Slave):
    description = "Refuses (fmi2Discard) the step that reaches t_fail"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t_fail, self.u, self.y, self.marker = 0.5, 0.0, 0.0, ""
        self.register_variable(Real("t_fail", **_P))
        self.register_variable(String("marker", **_P))
        self.register_variable(Real("u", **_IN))
        self.register_variable(Real("y", **_OUT))

    def do_step(self, t, h):
        if t + h > self.t_fail + 1e-12:
            self.log(f"deliberate failure: t + h = {{t + h:.6g}} s passes t_fail = "
                     f"{{self.t_fail:g}} s", Fmi2Status.discard)
            return False
        self.y = self.u
        return True

    def terminate(self):
        if self.marker:
            with open(self.marker, "a", encoding="utf-8") as f:
                f.write(f"terminated {{self.instance_name}}\\n")

    def _get_fmu_state(self):
        return {{"u": self.u, "y": self.y}}

    def _set_fmu_state(self, s):
        self.u, self.y = s["u"], s["y"]
'''

_MASS_UNITS = {"m": "kg", "k": "N/m", "tau": "s", "x0": "m", "v0": "m/s", "F": "N",
               "F_ext": "N", "x": "m", "v": "m/s", "a": "m/s2", "E": "J"}

#: kind -> (template, format fields, {output: [inputs it depends on directly]}, units)
KINDS = {
    "mass_spring": (_MASS, {"tau": "0.0"}, {"x": [], "v": [], "a": ["F", "F_ext"], "E": []},
                    _MASS_UNITS),
    "compliant_mass": (_MASS, {"tau": "0.2"}, {"x": [], "v": ["F"], "a": ["F", "F_ext"],
                                               "E": []}, _MASS_UNITS),
    "integrator": (_INTEGRATOR, {}, {"y": []}, {}),
    "gain": (_GAIN, {"expr": "self.k * self.u + self.b"}, {"y": ["u"]}, {}),
    "square": (_GAIN, {"expr": "self.u * self.u + self.b"}, {"y": ["u"]}, {}),
    "passthrough": (_PASSTHROUGH, {}, {"y": []}, {}),
    "step_source": (_STEP, {}, {"y": []}, {"t_event": "s", "y": "N"}),
    "failing": (_FAILING, {}, {"y": []}, {"t_fail": "s"}),
}


def _class_name(kind):
    return "CosimTest" + "".join(p.capitalize() for p in kind.split("_"))


def _source(kind):
    template, fields, _deps, _units = KINDS[kind]
    body = template.format(cls=_class_name(kind), **fields)
    return _HEADER.format(kind=kind) + body + _FOOTER


def _complete_model_description(xml, deps, units):
    """Add units and output dependencies to pythonfmu's modelDescription."""
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables").findall("ScalarVariable")
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
    used = sorted(set(units.values()))
    if used:
        ud = ET.Element("UnitDefinitions")
        for u in used:
            ET.SubElement(ud, "Unit", name=u)
        pos = list(root).index(root.find("CoSimulation")) + 1
        root.insert(pos, ud)
    for v in variables:
        real = v.find("Real")
        if real is not None and v.get("name") in units:
            real.set("unit", units[v.get("name")])
    outputs = root.find("ModelStructure/Outputs")
    if outputs is not None:
        for unknown in outputs.findall("Unknown"):
            name = variables[int(unknown.get("index")) - 1].get("name")
            d = [str(index[i]) for i in deps.get(name, [])]
            unknown.set("dependencies", " ".join(d))
            unknown.set("dependenciesKind", " ".join(["dependent"] * len(d)))
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_test_fmus(dest, kinds=None):
    """Build the test units into ``dest`` (reusing files built from the same source).

    Parameters
    ----------
    dest : path-like
        Output directory (created).
    kinds : iterable of str, optional
        Keys of :data:`KINDS`; default all.

    Returns
    -------
    dict
        kind -> Path of the ``.fmu`` file.
    """
    from pythonfmu.builder import FmuBuilder

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = {}
    for kind in (list(KINDS) if kinds is None else list(kinds)):
        if kind not in KINDS:
            raise KeyError(f"unknown test unit {kind!r}; known: {', '.join(KINDS)}")
        source = _source(kind)
        digest = hashlib.sha256(source.encode()).hexdigest()[:8]
        module = f"cosimtest_{kind}_{digest}"
        final = dest / f"{kind}.fmu"
        stamp = json.dumps({"module": module})
        if final.is_file():
            try:
                with zipfile.ZipFile(final) as z:
                    if z.read("resources/cosimtest.json").decode() == stamp:
                        out[kind] = final
                        continue
            except (KeyError, zipfile.BadZipFile, OSError):
                pass
        with tempfile.TemporaryDirectory(prefix="shockfmu-testunit-") as tmp:
            script = Path(tmp) / "src" / f"{module}.py"
            script.parent.mkdir()
            script.write_text(source, encoding="utf-8")
            path_before = list(sys.path)
            try:
                raw = FmuBuilder.build_FMU(script, dest=Path(tmp) / "out",
                                           canGetAndSetFMUstate=True)
            finally:
                sys.path[:] = path_before
                sys.modules.pop(module, None)
            _template, _fields, deps, units = KINDS[kind]
            tmp_fmu = Path(tmp) / "final.fmu"
            with zipfile.ZipFile(raw) as src, zipfile.ZipFile(tmp_fmu, "w",
                                                              zipfile.ZIP_DEFLATED) as dst:
                for info in src.infolist():
                    data = src.read(info)
                    if info.filename == "modelDescription.xml":
                        data = _complete_model_description(data, deps, units)
                    dst.writestr(info.filename, data)
                dst.writestr("resources/cosimtest.json", stamp)
            final.write_bytes(tmp_fmu.read_bytes())
        out[kind] = final
    return out
