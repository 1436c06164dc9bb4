"""The pythonfmu units return fmi2Error where they refuse, as the C units do.

pythonfmu's library returns fmi2OK from the setters and from
fmi2ExitInitializationMode whatever the Python slave does; the slave can only
log its refusal. The FMU's C front returns the worst status logged during each
call (at most fmi2Error) where the call itself said OK, so a host that looks only
at statuses (most FMI tools) sees the refusal.
"""

import math

import pytest

from fmi_raw import ERROR, OK, Raw
from shockfmu.fmu.build import ensure_built


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(["mmr", "ball_screw_mmr", "viscous", "rack_pinion"])


@pytest.mark.parametrize("name", ["mmr", "ball_screw_mmr", "viscous", "rack_pinion"])
def test_bad_input_is_an_fmi_error_and_the_unit_goes_on(fmus, tmp_path, name):
    u = Raw(fmus[name], tmp_path / name)
    assert u.init() == OK
    for bad in (math.nan, -2.0):
        st = u.set(R_load=bad)
        assert st == ERROR, (bad, u.log)
        assert any("R_load" in m for m in u.messages(ERROR))
    assert u.set(R_load=10.0, v=0.02) == OK  # (slow enough for the rectifiers' ratings)
    assert u.step(0.0, 1e-3) == OK
    st, (F,) = u.get("F")
    assert st == OK and math.isfinite(F)


def test_invalid_parameters_fail_exit_initialization(fmus, tmp_path):
    u = Raw(fmus["mmr"], tmp_path / "mmr")
    assert u.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == OK
    assert u.call("fmi2EnterInitializationMode") == OK
    assert u.set(eta=1.0, K_c=0.0, d_clutch=1e-3) == OK  # each admissible on its own
    assert u.call("fmi2ExitInitializationMode") == ERROR
    assert any("d_clutch" in m for m in u.messages(ERROR)), u.log


def test_ball_screw_in_the_dead_zone_fails_exit_initialization(fmus, tmp_path):
    # ch. 5.2.2: tan(theta) <= (mu_t + mu_b) / (1 - mu_t mu_b) cannot be back-driven.
    # The thesis's sliding coefficient 0.2 for both puts the ch. 5.2.1 screw in it.
    u = Raw(fmus["ball_screw_mmr"], tmp_path / "bs")
    assert u.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == OK
    assert u.call("fmi2EnterInitializationMode") == OK
    assert u.set(mu_t=0.2, mu_b=0.2) == OK
    assert u.call("fmi2ExitInitializationMode") == ERROR
    text = " ".join(u.messages(ERROR))
    assert "dead zone" in text and "0.2" in text, u.log
