"""The built FMUs through FMI (fmpy): validity, physics, state, isolation, error statuses.

Every test is parametrized over :data:`shockfmu.fmu.registry.UNITS`, so a new
unit is covered when it is registered. FMUs are built once per session into
the pytest base temp directory (later modules find them up to date).
"""

import importlib
import math
import subprocess
import sys
import textwrap
from contextlib import contextmanager

import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from shockfmu.fmu import build, registry
from shockfmu.fmu.callbacks import logging_callbacks

NAMES = list(registry.UNITS)
H = 1e-3  # communication step [s]
OK, DISCARD, ERROR = 0, 2, 3


def unit_class(name):
    module, cls = registry.UNITS[name].split(":")
    return getattr(importlib.import_module(module), cls)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """FMU name -> path, built (or found up to date) once per session."""
    return build.ensure_built(dest_dir=tmp_path_factory.getbasetemp() / "fmus")


@pytest.fixture(scope="session")
def extracted(fmus, tmp_path_factory):
    """FMU name -> (unzip directory, model description)."""
    out = {}
    for name, path in fmus.items():
        d = extract(path, unzipdir=tmp_path_factory.mktemp(f"unzip_{name}"))
        out[name] = (d, read_model_description(path))
    return out


class Instance:
    """One co-simulation instance in fmpy, with its log messages captured.

    pythonfmu passes log messages to the host only when logging is on, so
    every instance is created with ``loggingOn=True``.
    """

    def __init__(self, unzipdir, md, name="inst"):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.logs = []  # (status, message)
        cb = logging_callbacks(self._log, format_messages=True)
        self._callbacks = cb  # keep alive while the FMU may call it
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def _log(self, status, category, message):
        self.logs.append((status, message))

    def set(self, **values):
        """``fmi2SetReal``; returns the FMI status instead of raising."""
        names = list(values)
        try:
            self.fmu.setReal([self.vr[n] for n in names], [float(values[n]) for n in names])
        except FMICallException as exc:
            return exc.status
        return OK

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def init(self, **parameters):
        """Set up and initialise; returns the worst FMI status instead of raising."""
        self.fmu.setupExperiment(startTime=0.0)
        st = self.set(**parameters)
        self.fmu.enterInitializationMode()
        try:
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            return max(st, exc.status)
        return st

    def step(self, h=H):
        """``do_step``; returns the FMI status instead of raising."""
        try:
            self.fmu.doStep(self.t, h)
        except FMICallException as exc:
            return exc.status
        self.t += h
        return OK

    def messages(self, min_status=DISCARD):
        return [m for s, m in self.logs if s >= min_status]

    def close(self):
        self.fmu.freeInstance()


@contextmanager
def instance(extracted, name, label="inst"):
    inst = Instance(*extracted[name], name=label)
    try:
        yield inst
    finally:
        inst.close()


def outputs(unit):
    return [v.name for v in unit.OUTPUTS]


def perturbed(var):
    """An admissible input value other than the start (to drive the unit)."""
    value = var.start * 1.5 if var.start else 0.01
    if var.max is not None:
        value = min(value, var.max)
    return value


def inadmissible(var):
    """``(value, text in the message)`` just outside a declared lower bound."""
    value = var.min if var.strict_min else var.min - 1.0
    return value, f"{value:g}"


def direct_run(unit, params, inputs, n):
    """Outputs of the core called directly after each of ``n`` steps (the reference)."""
    core = unit(**params)
    for k, var in enumerate(unit.INPUTS):
        if var.name in inputs:
            core.inputs[k] = inputs[var.name]
    rows = []
    for i in range(n):
        assert core.step(i * H, H) is None
        rows.append(list(core.outputs))
    return rows


# ------------------------------------------------------------- the container
@pytest.mark.parametrize("name", NAMES)
def test_validate_fmu_reports_no_problem(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_simulate_fmu_runs_with_the_defaults(fmus, name):
    result = simulate_fmu(str(fmus[name]), stop_time=0.05)
    assert result["time"][-1] == pytest.approx(0.05)
    for out in outputs(unit_class(name)):
        assert all(math.isfinite(x) for x in result[out]), out


@pytest.mark.parametrize("name", NAMES)
def test_every_real_has_a_defined_unit(extracted, name):
    md = extracted[name][1]
    defined = {u.name: u for u in md.unitDefinitions}
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert reals
    for v in reals:
        assert v.unit in defined, v.name
        assert defined[v.unit].baseUnit is not None, v.unit


@pytest.mark.parametrize("name", NAMES)
def test_outputs_declare_the_unit_dependencies(extracted, name):
    md = extracted[name][1]
    unit = unit_class(name)
    declared = {v.name: set(v.depends_on) for v in unit.OUTPUTS}
    seen = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert seen == declared
    initial = {u.variable.name for u in md.initialUnknowns}
    assert initial == set(declared)


def test_viscous_force_depends_on_v(extracted):
    md = extracted["viscous"][1]
    (F,) = [u for u in md.outputs if u.variable.name == "F"]
    assert "v" in {d.name for d in F.dependencies}
    assert set(F.dependenciesKind) == {"dependent"}


# ------------------------------------------------------------------ physics
@pytest.mark.parametrize("c, v", [(4000.0, 0.2), (3000.0, -0.1)], ids=["rebound", "jounce"])
def test_viscous_force_is_c_times_v_through_fmi(extracted, c, v):
    # Analytic: F = c v with every housing term zero (the defaults), v held.
    from shockfmu.physics.viscous import ViscousAbsorber

    params = {"c_rebound": c, "c_jounce": c}
    ref = direct_run(ViscousAbsorber, params, {"v": v}, 20)
    with instance(extracted, "viscous") as fmu:
        fmu.init(**params)
        fmu.set(v=v)
        assert fmu.get("F")[0] == pytest.approx(c * v, rel=1e-12)  # feed-through, before a step
        for row in ref:
            assert fmu.step() == OK
            assert fmu.get("F")[0] == pytest.approx(c * v, rel=1e-12)
            assert fmu.get(*outputs(ViscousAbsorber)) == row  # same core, same floats


@pytest.mark.parametrize("name", NAMES)
def test_outputs_follow_an_input_set_before_the_step(extracted, name):
    """Lazy feed-through: a get after a set sees the new input (what depends_on promises)."""
    unit = unit_class(name)
    core = unit()
    new = {var.name: perturbed(var) for var in unit.INPUTS}
    for k, var in enumerate(unit.INPUTS):
        core.inputs[k] = new[var.name]
    if hasattr(core, "evaluate"):
        core.evaluate()
    with instance(extracted, name) as fmu:
        fmu.init()
        fmu.set(**new)
        assert fmu.get(*outputs(unit)) == list(core.outputs)


@pytest.mark.parametrize("name", NAMES)
def test_fmu_steps_like_the_core_called_directly(extracted, name):
    unit = unit_class(name)
    new = {var.name: perturbed(var) for var in unit.INPUTS}
    ref = direct_run(unit, {}, new, 10)
    with instance(extracted, name) as fmu:
        fmu.init()
        fmu.set(**new)
        for row in ref:
            assert fmu.step() == OK
            assert fmu.get(*outputs(unit)) == row


# -------------------------------------------------------------------- state
def _drive(fmu, unit, n):
    rows = []
    for _ in range(n):
        assert fmu.step() == OK
        rows.append(fmu.get(*outputs(unit)))
    return rows


@pytest.mark.parametrize("name", NAMES)
def test_rollback_restores_the_state_exactly(extracted, name):
    unit = unit_class(name)
    with instance(extracted, name) as fmu:
        fmu.init()
        fmu.set(**{var.name: perturbed(var) for var in unit.INPUTS})
        _drive(fmu, unit, 5)
        saved_at = fmu.get(*outputs(unit))
        state = fmu.fmu.getFMUstate()
        t = fmu.t
        first = _drive(fmu, unit, 5)
        fmu.fmu.setFMUstate(state)
        fmu.t = t
        assert fmu.get(*outputs(unit)) == saved_at
        again = _drive(fmu, unit, 5)
        fmu.fmu.freeFMUstate(state)
    assert again == first  # bit-identical


@pytest.mark.parametrize("name", NAMES)
def test_serialized_state_round_trips_into_another_instance(extracted, name):
    unit = unit_class(name)
    new = {var.name: perturbed(var) for var in unit.INPUTS}
    with instance(extracted, name, "a") as a, instance(extracted, name, "b") as b:
        a.init()
        a.set(**new)
        _drive(a, unit, 5)
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        a.fmu.freeFMUstate(state)
        t = a.t
        first = _drive(a, unit, 5)
        b.init()
        restored = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(restored)
        b.fmu.freeFMUstate(restored)
        b.t = t
        assert _drive(b, unit, 5) == first


@pytest.mark.parametrize("name", NAMES)
def test_two_instances_in_one_process_are_independent(extracted, name):
    unit = unit_class(name)
    in_a = {var.name: perturbed(var) for var in unit.INPUTS}
    in_b = {var.name: var.start for var in unit.INPUTS}
    ref_a = direct_run(unit, {}, in_a, 8)
    ref_b = direct_run(unit, {}, in_b, 8)
    with instance(extracted, name, "a") as a, instance(extracted, name, "b") as b:
        a.init()
        b.init()
        a.set(**in_a)
        b.set(**in_b)
        for ra, rb in zip(ref_a, ref_b):  # interleaved stepping
            assert a.step() == OK
            assert b.step() == OK
            assert a.get(*outputs(unit)) == ra
            assert b.get(*outputs(unit)) == rb


def test_two_viscous_instances_give_different_forces(extracted):
    with instance(extracted, "viscous", "a") as a, instance(extracted, "viscous", "b") as b:
        a.init()
        b.init(c_rebound=2000.0)
        a.set(v=0.1)
        b.set(v=0.3)
        assert a.step() == OK and b.step() == OK
        assert a.get("F") == [pytest.approx(500.0, rel=1e-12)]
        assert b.get("F") == [pytest.approx(600.0, rel=1e-12)]


def test_many_instantiations_in_one_process_do_not_crash(fmus, tmp_path):
    # pythonfmu 0.7's loader over-releases the slave module's globals at every
    # instantiation; the slave compensates. A regression would segfault, so run it aside.
    script = textwrap.dedent(f"""
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        path = {str(fmus['viscous'])!r}
        md, d = read_model_description(path), extract(path, unzipdir={str(tmp_path)!r})
        for i in range(6):
            f = FMU2Slave(guid=md.guid, unzipDirectory=d, instanceName=f"i{{i}}",
                          modelIdentifier=md.coSimulation.modelIdentifier)
            f.instantiate(); f.setupExperiment(startTime=0.0)
            f.enterInitializationMode(); f.exitInitializationMode()
            f.doStep(0.0, 1e-3); f.terminate(); f.freeInstance()
        print("done")
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip() == "done"


# ------------------------------------------------------------------- errors
def _input_cases():
    cases = [("viscous", "R_load", -2.0, "-2"), ("viscous", "R_load", 0.0, "0"),
             ("viscous", "v", math.nan, "nan")]
    for name in NAMES:
        unit = unit_class(name)
        if not unit.INPUTS:  # a source unit (rig, constant load): nothing to get wrong
            continue
        cases.append((name, unit.INPUTS[0].name, math.nan, "nan"))
        for var in unit.INPUTS:
            if var.min is not None:
                cases.append((name, var.name, *inadmissible(var)))
    return sorted(set(cases), key=str)


@pytest.mark.parametrize("name, var, value, text", _input_cases(),
                         ids=lambda x: str(x) if not isinstance(x, float) else f"{x:g}")
def test_inadmissible_input_is_refused_where_it_is_set_and_named(extracted, name, var, value,
                                                                  text):
    # Refused at fmi2SetReal with fmi2Error, logged naming the variable and the value (the
    # FMU's front returns the status pythonfmu's library leaves at OK): the input keeps its value, so
    # the feed-through outputs read next are not computed from NaN; the next step is
    # refused (the host learns of it) until the input is set again to a valid value.
    unit = unit_class(name)
    with instance(extracted, name) as fmu:
        fmu.init()
        assert fmu.step() == OK
        before = fmu.get(*outputs(unit))
        start = next(v.start for v in unit.INPUTS if v.name == var)
        assert fmu.set(**{var: value}) == ERROR
        (msg,) = fmu.messages(ERROR)
        assert var in msg and text in msg and "refused" in msg
        assert fmu.get(var) == [start]
        after = fmu.get(*outputs(unit))
        assert after == before and all(math.isfinite(y) for y in after)
        assert fmu.step() == DISCARD
        assert var in fmu.messages(DISCARD)[-1]
        fmu.set(**{var: start})
        assert fmu.step() == OK


def _parameter_cases():
    cases = [("viscous", "c_rebound", -1.0, "-1"), ("viscous", "x_max", 0.0, "0")]
    for name in NAMES:
        for var in unit_class(name).PARAMETERS:
            if var.min is not None:
                cases.append((name, var.name, *inadmissible(var)))
    return sorted(set(cases), key=str)


@pytest.mark.parametrize("name, par, value, text", _parameter_cases(),
                         ids=lambda x: str(x) if not isinstance(x, float) else f"{x:g}")
def test_inadmissible_parameter_is_an_error_that_names_it(extracted, name, par, value, text):
    with instance(extracted, name) as fmu:
        # Parameters are checked where the core is built: fmi2ExitInitializationMode.
        assert fmu.init(**{par: value}) == ERROR
        errors = fmu.messages(ERROR)
        assert len(errors) == 1 and par in errors[0] and text in errors[0]
        for _ in range(2):  # refused every time, with the same message
            assert fmu.step() in (DISCARD, ERROR)
        assert all(m == errors[0] for m in fmu.messages(ERROR))


def test_fixed_parameter_cannot_change_after_initialisation(extracted):
    with instance(extracted, "viscous") as fmu:
        fmu.init()
        fmu.set(c_rebound=5000.0)  # the same value: accepted silently
        assert fmu.step() == OK and not fmu.messages()
        assert fmu.set(c_rebound=1.0) == ERROR  # refused; the instance goes on
        assert fmu.get("c_rebound") == [5000.0]
        assert any("c_rebound = 1.0" in m and "refused" in m for m in fmu.messages(ERROR))
        assert fmu.step() == OK


def test_a_non_positive_step_is_discarded(extracted):
    with instance(extracted, "viscous") as fmu:
        fmu.init()
        assert fmu.step(0.0) == DISCARD
        assert "step size" in fmu.messages()[0]


# ------------------------------------------------------- version isolation
def test_two_builds_from_different_sources_run_their_own_code(extracted, tmp_path):
    original = build.copy_sources(tmp_path / "original")
    doubled = build.copy_sources(tmp_path / "doubled")
    viscous = doubled / "shockfmu" / "physics" / "viscous.py"
    text = viscous.read_text()
    coefficient = 'c = self.p["c_rebound"] if v > 0.0 else self.p["c_jounce"]'
    assert text.count(coefficient) == 2  # the force and the step
    viscous.write_text(text.replace(coefficient, f"c = 2.0 * ({coefficient[4:]})"))
    unit = registry.UNITS["viscous"]
    paths = [build.build_unit(unit, tmp_path / d, source_root=src)
             for d, src in (("a", original), ("b", doubled))]
    stamps = [build.read_stamp(p) for p in paths]
    assert stamps[0]["package"] != stamps[1]["package"]
    assert stamps[0]["slave_module"] != stamps[1]["slave_module"]
    loaded = {k: (extract(p, unzipdir=tmp_path / f"unzip_{k}"), read_model_description(p))
              for k, p in zip("ab", paths)}
    # Both variants and the session's FMU, alive and stepped in one process.
    with instance(loaded, "a") as a, instance(loaded, "b") as b, \
            instance(extracted, "viscous") as c:
        for fmu in (a, b, c):
            fmu.init()
            fmu.set(v=0.1)
        for _ in range(3):
            assert a.step() == OK and b.step() == OK and c.step() == OK
            assert a.get("F") == [pytest.approx(500.0, rel=1e-12)]
            assert b.get("F") == [pytest.approx(1000.0, rel=1e-12)]
            assert c.get("F") == [pytest.approx(500.0, rel=1e-12)]
