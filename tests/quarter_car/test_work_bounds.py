"""Bounded work per step in both quarter cars (pythonfmu and C), through fmpy and the CLI.

Before the bounds, the pythonfmu car never returned from ``fmi2DoStep`` with
``m_s = 1e-300`` (the exact flow split a substep into ~1e152 Taylor pieces, one
``while`` increment at a time), with ``h_max = 1e-12`` (1e9 substeps per 1 ms step)
or with ``h = 1e9`` (1e12 substeps); the C car cast ``ceil(h / h_max)`` to ``int``,
which overflowed for ``h_max = 1e-13`` and returned fmi2OK without moving. The bounds
(``quarter_car.switched.MAX_SUBSTEPS`` and ``MAX_PIECES``, the same in C) refuse such a
step or parameter set at once with a logged message.
"""

import sys
import time

import pytest

from quarter_car.c_build import build_c_quarter_car
from quarter_car.switched import MAX_SUBSTEPS
from shockfmu.scenarios import cosim_cli as cli
from shockfmu.fmu.build import ensure_built

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "fmu"))
from fmi_raw import DISCARD, ERROR, OK, Raw  # noqa: E402


@pytest.fixture(scope="module")
def cars(tmp_path_factory):
    return {"python": ensure_built(["quarter_car"])["quarter_car"],
            "c": build_c_quarter_car(tmp_path_factory.mktemp("c_car"))}


@pytest.fixture(params=["python", "c"])
def car(request, cars, tmp_path):
    made = []

    def make():
        r = Raw(cars[request.param], tmp_path / f"u{len(made)}", "car")
        made.append(r)
        return r

    make.kind = request.param
    yield make
    for r in made:
        r.free()


def refused(status, kind):
    # pythonfmu's export library returns fmi2Discard for a refused step (its
    # do_step gives only True or False); the C unit returns fmi2Error.
    return status == (ERROR if kind == "c" else DISCARD)


def test_tiny_mass_is_refused_at_initialisation(car):
    u = car()
    t = time.perf_counter()
    st = u.init(m_s=1e-300)
    if car.kind == "c":
        assert st == ERROR
    else:  # the Python unit can only refuse the steps (see the slave's docstring)
        assert refused(u.step(0.0, 1e-3), car.kind)
    assert time.perf_counter() - t < 5.0
    text = " ".join(u.messages())
    assert "Taylor pieces" in text and "1e-300" in text, text


@pytest.mark.parametrize("h_max,h", [(1e-12, 1e-3), (1e-13, 1e-3), (1e-3, 1e9)],
                         ids=["h_max=1e-12", "h_max=1e-13", "h=1e9"])
def test_step_beyond_the_substep_bound_is_refused_and_leaves_the_state(car, h_max, h):
    u = car()
    assert u.init(h_max=h_max) == OK
    assert u.set(F=500.0) == OK
    before = u.get("x", "v", "z_s")
    t = time.perf_counter()
    assert refused(u.step(0.0, h), car.kind)
    assert time.perf_counter() - t < 5.0
    assert f"at most {MAX_SUBSTEPS} per step" in " ".join(u.messages())
    assert u.get("x", "v", "z_s") == before
    # A step within the bound still works and moves the body.
    assert u.step(0.0, h_max * 1000 if h_max < 1e-6 else 1e-3) == OK
    assert u.get("x")[1][0] != 0.0


def test_cli_with_the_c_car_and_h_max_1e_13_fails_with_the_message(tmp_path, capsys):
    rc = cli.main(["--vehicle", "c", "--param", "car.h_max=1e-13", "--stop-time", "0.01",
                   "--out", str(tmp_path), "--no-progress"])
    assert rc != 0
    assert "substeps of h_max = 1e-13 s" in capsys.readouterr().err
