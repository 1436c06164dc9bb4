"""Failures: which unit, when, why; every FMU terminated and freed."""

import pytest

from unit_fmus import build_test_fmus

from shockfmu.cosim import Master
from shockfmu.cosim.fmi import FMIStatusError
from shockfmu.errors import CouplingError, ParameterError
from shockfmu.ssp.model import Component, Connection, System


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")


def failing_system(fmus, marker):
    """A pass-through unit and a unit that refuses the step reaching t = 0.5 s."""
    return System("failing", [
        Component("src", str(fmus["passthrough"])),
        Component("bad", str(fmus["failing"]), parameters={"t_fail": 0.5, "marker": str(marker)}),
    ], [Connection("src", "y", "bad", "u", offset=1.0), Connection("bad", "y", "src", "u")])


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_failing_unit_is_named_with_time_and_message(fmus, tmp_path, algorithm):
    marker = tmp_path / "terminated.txt"
    master = Master(failing_system(fmus, marker), algorithm=algorithm, step=0.01)
    with pytest.raises(CouplingError) as info:
        master.run(1.0, progress=False)
    err = info.value
    assert isinstance(err, FMIStatusError)
    assert (err.unit, err.call, err.time) == ("bad", "fmi2DoStep", pytest.approx(0.5))
    assert "deliberate failure" in err.messages[-1]
    text = str(err)
    assert "'bad'" in text and "t = 0.5 s" in text and "fmi2Discard" in text
    assert "deliberate failure" in text
    # Every instance freed; the refusing one was terminated (its terminate wrote the file).
    assert {n: i.phase for n, i in master.instances.items()} == {"src": "freed", "bad": "freed"}
    assert marker.read_text() == "terminated bad\n"


def test_adaptive_gives_up_at_the_smallest_step(fmus, tmp_path):
    # An integrator (y' = 1, exact for any step) feeds the refusing unit: the
    # steps grow until the discard, then shrink to min_step and the run stops.
    system = System("failing, adaptive", [
        Component("ramp", str(fmus["integrator"]), parameters={"u": 1.0}),
        Component("bad", str(fmus["failing"]), parameters={"t_fail": 0.5}),
    ], [Connection("ramp", "y", "bad", "u")])
    master = Master(system, algorithm="adaptive", step=0.01, min_step=1e-4)
    with pytest.raises(CouplingError, match=r"smallest step") as info:
        master.run(1.0, progress=False)
    assert "'bad'" in str(info.value) and "deliberate failure" in str(info.value)
    assert all(i.phase == "freed" for i in master.instances.values())


def test_unknown_start_values_are_all_listed(fmus):
    system = System("typos", [
        Component("m", str(fmus["mass_spring"]), parameters={"mass": 1.0, "x": 2.0}),
    ], [])
    master = Master(system)
    with pytest.raises(CouplingError) as info:
        master.run(0.1, progress=False)
    assert "m.mass: no such variable" in str(info.value)
    assert "m.x = 2.0: an output cannot be set" in str(info.value)
    assert all(i.phase == "freed" for i in master.instances.values())


def test_invalid_settings_are_refused_before_loading(fmus):
    system = failing_system(fmus, "unused")
    with pytest.raises(ParameterError, match="algorithm = 'rk4'"):
        Master(system, algorithm="rk4")
    with pytest.raises(ParameterError, match="extrapolation = 3"):
        Master(system, extrapolation=3)
    with pytest.raises(ParameterError, match="stop_time"):
        Master(system).run(None, progress=False)
