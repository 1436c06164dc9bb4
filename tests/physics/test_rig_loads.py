"""Bench rig waveforms and the electrical load/controller units."""

import math

import pytest

from shockfmu.errors import ParameterError
from shockfmu.physics.loads import AsymmetricLoad, ConstantLoad, SkyhookController
from shockfmu.physics.rig import BenchRig
from shockfmu.physics.transmission import equivalent_damping


def test_sine_is_the_formula():
    rig = BenchRig(frequency=3.0, amplitude=0.005)
    rig.step(0.0, 0.01)
    w = 2 * math.pi * 3.0
    assert rig.outputs == pytest.approx([0.005 * math.sin(w * 0.01), 0.005 * w * math.cos(w * 0.01)],
                                        rel=1e-12)


@pytest.mark.parametrize("waveform", [1, 2], ids=["chirp", "multisine"])
def test_velocity_is_the_derivative_of_displacement(waveform):
    # Central difference of x against the analytic v (truncation error O(dt^2) ~ 1e-8 relative).
    rig = BenchRig(waveform=waveform, frequency=0.5, f_end=8.0, duration=4.0, amplitude=0.01)
    dt = 1e-5
    for t in (0.3, 1.7, 3.9, 5.0):
        (x1, _), (x0, _), (_, v) = rig.motion(t + dt), rig.motion(t - dt), rig.motion(t)
        assert (x1 - x0) / (2 * dt) == pytest.approx(v, rel=1e-6, abs=1e-9)


def test_multisine_peak_within_amplitude():
    rig = BenchRig(waveform=2, frequency=0.5, f_end=10.0, n_tones=12, amplitude=0.01)
    peak = max(abs(rig.motion(k * 1e-3)[0]) for k in range(4000))
    assert 0.009 < peak <= 0.01 * (1 + 1e-3)


def test_csv_replay_interpolates(tmp_path):
    f = tmp_path / "stroke.csv"
    f.write_text("time,displacement\n0,0\n1,0.01\n2,-0.01\n")
    rig = BenchRig(waveform=3, profile_file=str(f))
    assert rig.motion(0.5) == pytest.approx((0.005, 0.01))
    assert rig.motion(1.5) == pytest.approx((0.0, -0.02))


@pytest.mark.parametrize("text, match", [
    ("time,x\n0,0\n1,1\n", "missing column 'displacement'"),
    ("time,displacement\n0,0\n1,abc\n", "row 3"),
    ("time,displacement\n0,0\n0,1\n", "row 3: time"),
    ("time,displacement\n0,0\n1,nan\n", "row 3: NaN"),
], ids=["missing_column", "non_numeric", "time_not_increasing", "nan"])
def test_csv_replay_bad_file_names_the_problem(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ParameterError, match=match):
        BenchRig(waveform=3, profile_file=str(f))


def test_constant_and_asymmetric_loads():
    assert ConstantLoad(R=23.4).outputs == [23.4]
    assert AsymmetricLoad(R_1=10.0, R_2=100.0).outputs == [10.0, 100.0]
    with pytest.raises(ParameterError, match="R = -1"):
        ConstantLoad(R=-1.0)


def test_skyhook_sets_the_resistance_that_gives_the_skyhook_force():
    # c(R) = k_g / (R_internal + R) + c_0 (ch. 2 eq. 10); with the Table 2.1 rack-pinion constants.
    k_g = equivalent_damping(9, 0.055, 0.07, 0.0075, 0.85, 1.0)  # k_h^2 k_t k_e / (r^2 eta)
    sky = SkyhookController(c_sky=2000.0, k_g=k_g, c_0=0.0, R_internal=0.8, R_min=0.1,
                            R_max=1000.0)
    sky.inputs[:] = [0.2, 0.4]  # body moving up while the absorber extends: damping helps
    sky.evaluate()
    R = sky.outputs[sky.OUT.R_load]
    c = k_g / (0.8 + R)
    assert c * 0.4 == pytest.approx(2000.0 * 0.2, rel=1e-12)
    sky.inputs[:] = [0.2, -0.4]  # a passive damper would push the wrong way: softest setting
    sky.evaluate()
    assert sky.outputs[sky.OUT.R_load] == 1000.0
