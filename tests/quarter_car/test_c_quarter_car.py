"""The vehicle FMU written in C: valid FMI 2.0, and the same results as the Python QuarterCar."""

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from quarter_car.c_build import build_c_quarter_car
from quarter_car.quarter_car import PRESETS, QuarterCar
from quarter_car.road import KINDS, RoadProfile
from shockfmu.physics.unit import UNITS

# Both sides run the same algorithm on IEEE doubles (the C without fused
# multiply-add); they differ only where an operation is written differently
# (zero terms skipped in Python), i.e. by a few ulp, which the stable
# propagation does not amplify: 1e-9 of each signal's range leaves margin.
RTOL = 1e-9


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return build_c_quarter_car(tmp_path_factory.mktemp("c_fmu"))


@pytest.fixture(scope="module")
def md(fmu):
    return read_model_description(str(fmu))


@pytest.fixture
def slave_factory(fmu, md, tmp_path):
    unzipped = extract(str(fmu), unzipdir=str(tmp_path / "unzipped"))
    made = []

    def make(**params):
        vr = {v.name: v.valueReference for v in md.modelVariables}
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="qc")
        s.instantiate()
        made.append(s)
        if params:
            s.setReal([vr[k] for k in params], list(params.values()))
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.vr = vr
        return s

    yield make
    for s in made:
        s.terminate()
        s.freeInstance()


def test_validate_fmu_finds_no_problem(fmu):
    assert validate_fmu(str(fmu)) == []


def test_model_description_declares_the_python_unit(md):
    variables = md.modelVariables
    declared = ([(v, "parameter") for v in QuarterCar.PARAMETERS]
                + [(v, "input") for v in QuarterCar.INPUTS]
                + [(v, "output") for v in QuarterCar.OUTPUTS])
    assert [v.name for v in variables] == [v.name for v, _ in declared]
    for sv, (var, causality) in zip(variables, declared):
        assert sv.causality == causality
        assert sv.unit == var.unit
        assert sv.type == "Real"
        if causality != "output":
            assert float(sv.start) == var.start
        rate_of = sv.derivative.name if sv.derivative is not None else None
        assert rate_of == var.derivative_of, sv.name  # dz_r: the rate of z_r
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    for name, exponents in UNITS.items():
        if name in units:
            for base in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                assert (getattr(units[name], base) or 0) == exponents.get(base, 0)
    index = {v.name: k + 1 for k, v in enumerate(variables)}
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    for var in QuarterCar.OUTPUTS:
        assert deps[var.name] == list(var.depends_on)
    assert {u.variable.name for u in md.initialUnknowns} == {v.name for v in QuarterCar.OUTPUTS}
    assert md.coSimulation.canGetAndSetFMUstate
    assert index["x"] == len(QuarterCar.PARAMETERS) + len(QuarterCar.INPUTS) + 1


def test_c_defaults_equal_the_python_defaults(slave_factory):
    s = slave_factory()
    names = [v.name for v in QuarterCar.PARAMETERS]
    assert s.getReal([s.vr[n] for n in names]) == [v.start for v in QuarterCar.PARAMETERS]


def drive_both(slave, car, road, steps, c, t0=0.0):
    """Step the C slave and the Python core on the same road with their own dampers, from ``t0``."""
    out_names = [v.name for v in QuarterCar.OUTPUTS]
    out_vr = [slave.vr[n] for n in out_names]
    in_vr = [slave.vr[n] for n in ("z_r", "dz_r", "F")]
    t = t0
    rows_c, rows_py = [], []
    y_c = slave.getReal(out_vr)
    for h in steps:
        z, dz = road.at(t)
        slave.setReal(in_vr, [z, dz, c * y_c[1]])
        car.inputs[:] = [z, dz, c * car.outputs[car.OUT.v]]
        slave.doStep(t, h)
        assert car.step(t, h) is None
        t += h
        y_c = slave.getReal(out_vr)
        rows_c.append(y_c)
        rows_py.append(list(car.outputs))
    return np.array(rows_c), np.array(rows_py)


def assert_same(rows_c, rows_py):
    scale = np.abs(rows_py).max(axis=0)
    assert np.all(np.abs(rows_c - rows_py) <= RTOL * scale)


@pytest.mark.parametrize("steps", [
    [1e-3] * 3000,
    [2.5e-3] * 1200,  # longer than h_max: substeps
    list(np.random.default_rng(3).uniform(2e-4, 1.8e-3, 2500)),  # variable step
], ids=["h=1ms", "h=2.5ms", "variable"])
def test_c_equals_python_on_a_rough_road_with_lift_off(slave_factory, steps):
    params = dict(PRESETS["golden_car"], c_t=150.0)
    slave = slave_factory(**params)
    car = QuarterCar(**params)
    road = RoadProfile(kind=KINDS["iso8608"], V=26.82, road_class=4, seed=5,
                       road_length=500.0)  # class E: the wheel leaves the road now and then
    rows_c, rows_py = drive_both(slave, car, road, steps, c=1500.0)
    assert car.switches > 4
    assert_same(rows_c, rows_py)


def test_c_state_roll_back_and_serialization(slave_factory):
    params = PRESETS["suv_suburban_rear"]
    slave = slave_factory(**params)
    car = QuarterCar(**params)
    road = RoadProfile(kind=KINDS["bump"], V=20.0, bump_height=0.12, bump_length=0.4,
                       bump_position=1.0)
    drive_both(slave, car, road, [1e-3] * 50, c=3000.0)
    state = slave.getFMUstate()
    blob = slave.serializeFMUstate(state)
    t0 = 50 * 1e-3  # the unit refuses a step that does not start at its own time
    first, _ = drive_both(slave, car, road, [1e-3] * 100, c=3000.0, t0=t0)
    slave.setFMUstate(state)
    again, _ = drive_both(slave, car, road, [1e-3] * 100, c=3000.0, t0=t0)
    restored = slave.deSerializeFMUstate(blob)
    slave.setFMUstate(restored)
    third, _ = drive_both(slave, car, road, [1e-3] * 100, c=3000.0, t0=t0)
    slave.freeFMUstate(state)
    slave.freeFMUstate(restored)
    assert np.array_equal(first, again)
    assert np.array_equal(first, third)


def test_inadmissible_parameter_fails_initialization(fmu, md, tmp_path):
    unzipped = extract(str(fmu), unzipdir=str(tmp_path / "u"))
    from shockfmu.fmu.callbacks import logging_callbacks

    log = []
    cb = logging_callbacks(lambda status, category, message: log.append(message))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    s.instantiate(callbacks=cb)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.setReal([vr["m_s"]], [0.0])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    s.freeInstance()
    assert any("m_s = 0" in m for m in log), log  # the FMU says which parameter and value


def test_simulate_fmu_runs_and_matches_python(fmu):
    start = {"z_s0": 0.005, "c_s": 1500.0}
    res = simulate_fmu(str(fmu), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                       start_values=start, output=["x", "z_s", "z_u"])
    car = QuarterCar(**start)
    for k in range(1000):
        car.step(k * 1e-3, 1e-3)
    assert res["time"][-1] == pytest.approx(1.0)
    assert res["z_s"][-1] == pytest.approx(car.outputs[car.OUT.z_s], rel=RTOL)
    assert res["x"][-1] == pytest.approx(car.outputs[car.OUT.x], rel=RTOL)


def test_ensure_builds_once_and_rebuilds_a_stale_fmu(tmp_path):
    import zipfile

    from quarter_car.c_build import STAMP_PATH, ensure_c_quarter_car

    path, built = ensure_c_quarter_car(tmp_path)
    assert built and path.is_file()
    assert ensure_c_quarter_car(tmp_path) == (path, False)
    # An FMU built from other sources (here: its stamp edited) is built again.
    stale = tmp_path / "stale.fmu"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(stale, "w") as dst:
        for info in src.infolist():
            dst.writestr(info, b"other\n" if info.filename == STAMP_PATH else src.read(info))
    stale.replace(path)
    assert ensure_c_quarter_car(tmp_path)[1] is True
    assert validate_fmu(str(path)) == []


def test_built_in_system_takes_the_c_car_and_gives_the_pythonfmu_results():
    from shockfmu.cosim import Master
    from shockfmu.scenarios.builtin import default_system

    results = {}
    for vehicle in ("c", "python"):
        system = default_system(duration=1.0, vehicle=vehicle)
        assert ("(C)" if vehicle == "c" else "(pythonfmu)") in system.name
        results[vehicle] = Master(system).run(1.0, progress=False)
    for name in ("car.a_s", "car.x", "absorber.F", "absorber.E_harvested"):
        a, b = np.asarray(results["c"][name]), np.asarray(results["python"][name])
        assert np.max(np.abs(a - b)) <= RTOL * max(np.ptp(b), 1e-12), name
