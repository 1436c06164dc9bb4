"""The FMI 2.0 co-simulation state machine, run through every unit the project ships.

For each FMU (the four absorbers, the bench rig, the two loads, the skyhook
controller, the pythonfmu and the C quarter car, the full car and the road):
instantiate, set up at t0 = 0.5 s, initialise, step, and then what the standard
says a unit must refuse:

* ``fmi2DoStep`` whose current time is not where the last step ended (going back,
  jumping ahead), also after ``fmi2SetFMUstate`` (the restored time counts);
* a fixed parameter set after initialisation (the instance goes on unchanged);
* an input set to NaN (the feed-through outputs read next stay finite);
* a parameter outside its declared range, found at ``fmi2ExitInitializationMode``.

The C unit returns fmi2Error for each refusal. pythonfmu's export library can
return only fmi2OK from setters and ExitInitializationMode, fmi2Discard from a
DoStep that the slave refuses and fmi2Fatal for a Python exception (see
``shockfmu.fmu.slave``); so for the pythonfmu units a refusal is that status with
the refusal logged at fmi2Error during the same call, naming the variable.
"""

import math
import sys
from pathlib import Path

import pytest

from quarter_car.c_build import build_c_quarter_car
from shockfmu.fmu.build import ensure_built

sys.path.insert(0, str(Path(__file__).parent))
from fmi_raw import DISCARD, ERROR, OK, Raw  # noqa: E402

T0, H = 0.5, 1e-3


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    paths = dict(ensure_built())
    paths["quarter_car_c"] = build_c_quarter_car(tmp_path_factory.mktemp("c_car"))
    return paths


UNITS = ["ball_screw_mmr", "bench_rig", "full_car", "load_asymmetric", "load_constant", "mmr",
         "quarter_car", "quarter_car_c", "rack_pinion", "road_profile", "skyhook", "viscous"]


@pytest.fixture(params=UNITS)
def unit(request, fmus, tmp_path):
    made = []

    def make():
        r = Raw(fmus[request.param], tmp_path / f"u{len(made)}", request.param)
        made.append(r)
        return r

    make.c = request.param == "quarter_car_c"
    yield make
    for r in made:
        r.free()


def refused(u, c_unit, status, mark, words):
    """The call refused: fmi2Error (a refused step of a pythonfmu unit: fmi2Discard), logged.

    pythonfmu's library returns fmi2OK from setters and initialisation and fmi2Discard
    from a refused step whatever the slave does; the FMU's C front returns the worst
    status the call logged, so the Python units refuse as the C units do.
    """
    new = [m for m in u.messages(ERROR)[mark:]]
    assert any(all(w in m for w in words) for m in new), (words, u.log)
    if c_unit:
        return status == ERROR
    return status in (DISCARD, ERROR)


def first_parameter(u):
    """A Real parameter with a declared minimum (every unit has one)."""
    return next(v for v in u.md.modelVariables
                if v.causality == "parameter" and v.type == "Real" and v.min is not None)


def test_steps_must_start_where_the_last_ended(unit):
    u = unit()
    assert u.init(T0) == OK
    assert u.step(T0, H) == OK
    assert u.step(T0 + H, H) == OK
    for t in (T0, T0 + 10 * H):  # back, ahead
        mark = len(u.messages())
        st = u.step(t, H)
        assert st != OK and refused(u, unit.c, st, mark, ["step", f"{T0 + 2 * H!r}"[:6]])
    assert u.step(T0 + 2 * H, H) == OK  # the unit is still where it was
    # After a roll-back the restored time is the one that counts.
    import ctypes

    state = ctypes.c_void_p()
    assert u.call("fmi2GetFMUstate", ctypes.byref(state)) == OK
    assert u.step(T0 + 3 * H, H) == OK
    assert u.call("fmi2SetFMUstate", state) == OK
    assert u.step(T0 + 4 * H, H) != OK
    assert u.step(T0 + 3 * H, H) == OK
    assert u.call("fmi2FreeFMUstate", ctypes.byref(state)) == OK


def test_fixed_parameter_after_initialisation_is_refused_and_changes_nothing(unit):
    u = unit()
    assert u.init(T0) == OK
    p = first_parameter(u)
    before = u.get(p.name)[1]
    mark = len(u.messages())
    st = u.set(**{p.name: before[0] * 2.0 + 1.0})
    assert refused(u, unit.c, st, mark, [p.name])
    assert u.get(p.name) == (OK, before)
    assert u.step(T0, H) == OK  # the instance goes on


def test_nan_input_is_refused_and_outputs_stay_finite(unit):
    u = unit()
    ins = [v.name for v in u.md.modelVariables if v.causality == "input"]
    outs = [v.name for v in u.md.modelVariables if v.causality == "output"]
    if not ins:
        pytest.skip("a source unit: no input to get wrong")
    assert u.init(T0) == OK
    assert u.step(T0, H) == OK
    st0, before = u.get(*outs)
    mark = len(u.messages())
    st = u.set(**{ins[0]: math.nan})
    assert refused(u, unit.c, st, mark, [ins[0], "nan"])
    st1, after = u.get(*outs)  # refused and kept: the outputs are those of the old value
    assert st1 == OK and after == before and all(math.isfinite(y) for y in after)
    # The C unit said fmi2Error at the set; a pythonfmu unit refuses the next step.
    assert u.step(T0 + H, H) == (OK if unit.c else DISCARD)


def test_parameter_outside_its_range_fails_initialisation(unit):
    u = unit()
    p = first_parameter(u)
    bad = float(p.min) - 1.0
    mark = len(u.messages())
    st = u.init(T0, **{p.name: bad})
    assert refused(u, unit.c, st, mark, [p.name])
    if not unit.c:  # pythonfmu returned fmi2OK: every step is refused after it
        assert u.step(T0, H) == DISCARD
