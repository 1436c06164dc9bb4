"""A travel excursion names a large rigid inertia at the input as its likely cause.

Found while checking the rigid-clutch motion rectifier under extrapolated holds:
``shockfmu cosim ssp/quarter_car_mmr.ssd --param absorber.K_c=0`` stops at t = 0.2 ms
with "x = 0.19231 m ... outside the travel of the absorber" and nothing more, at any step
and any extrapolation order (8 us and 0.1 ms, orders 0, 1, 2: within 7 to 9 steps). The
cause is the added-mass instability that ``physics/registry.py`` names for the shipped
systems' compliant clutch: a rigid clutch takes the 338 kg rotating side along, a
co-simulation hands its inertia force to the 37.5 kg wheel a step late, and each step
overshoots the last. A user who drops the default ``mmr.fmu`` (``K_c = 0``) into a vehicle
system met that message with no hint of the clutch.

The threshold is measured here on the viscous quarter car, whose only rigid inertia is
``m_rack``: 32 kg runs 0.25 s, 34 kg diverges, with 0.1 ms steps (at t = 38.8 ms) and with
10 us steps (at 5.6 ms).
"""

from pathlib import Path

import pytest

from shockfmu.cosim.master import Master
from shockfmu.errors import CouplingError
from shockfmu.fmu.build import ensure_built
from shockfmu.physics.absorber import INERTIA_HINT_MASS
from shockfmu.physics.mmr import MMRAbsorber
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.physics.viscous import ViscousAbsorber
from shockfmu.scenarios import cosim_cli as cli
from shockfmu.ssp.ssd import read_ssd

SSP = Path(__file__).resolve().parents[2] / "ssp"


@pytest.fixture(scope="module")
def built():
    ensure_built()


def _excursion(core):
    core.inputs[core.IN.x] = 2.0 * core.p["x_max"]
    return core.check_inputs(0.0)


def test_a_rigid_clutch_is_named_through_the_cli(built, tmp_path, capsys):
    argv = [str(SSP / "quarter_car_mmr.ssd"), "--param", "absorber.K_c=0", "--stop-time",
            "0.01", "--out", str(tmp_path / "o"), "--no-progress", "--no-plots"]
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    core = MMRAbsorber(m_rack=1.0)  # the shipped system's rack (mmr.py's vehicle defaults)
    assert "outside the travel of the absorber" in err
    assert f"drives {core.m_s + 1.0:.4g} kg rigidly with its input" in err, err
    assert "the clutch is rigid (K_c = 0): give it a stiffness K_c > 0" in err, err


@pytest.mark.parametrize("m_rack, diverges", [(32.0, False), (34.0, True)])
def test_the_measured_threshold_of_the_docstrings(built, m_rack, diverges):
    system = read_ssd(SSP / "quarter_car_viscous.ssd")
    system.component("absorber").parameters["m_rack"] = m_rack
    master = Master(system, "gauss-seidel", step=1e-4)
    if not diverges:
        r = master.run(0.25, progress=False)
        assert abs(r["vehicle.x"]).max() < 0.01  # the undisturbed car: 6.3 mm
        return
    with pytest.raises(CouplingError) as info:
        master.run(0.25, progress=False)
    text = str(info.value)
    assert f"drives {m_rack:g} kg rigidly with its input (the rack)" in text, text
    assert f"m_rack = {m_rack:g} kg" in text


def test_a_rigid_gear_train_is_named():
    core = RackPinionAbsorber(K_b=0.0, B=0.0)
    text = _excursion(core)
    assert f"drives {core.m1 + core.p['m_rack']:.4g} kg rigidly" in text, text
    assert "the rack and the reflected inertia" in text
    assert "give it a contact stiffness K_b > 0" in text


def test_a_compliant_drivetrain_or_a_light_rack_is_not_named():
    # The shipped systems' compliant clutch: only the 1 kg rack moves rigidly.
    assert "rigidly" not in _excursion(MMRAbsorber(K_c=5e6, C_c=2e3, m_rack=1.0))
    assert "rigidly" not in _excursion(ViscousAbsorber(m_rack=INERTIA_HINT_MASS * 0.99))
    assert "rigidly" in _excursion(ViscousAbsorber(m_rack=INERTIA_HINT_MASS))
    assert "outside the travel" in _excursion(ViscousAbsorber())
