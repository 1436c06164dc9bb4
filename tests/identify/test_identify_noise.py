"""Sensor noise: estimated from the data, and the calibrated baseline reaches its floor.

The issue's case: the rack-pinion absorber at the thesis's reflected inertia
(Table 2.1, m_eq = 253 kg from K_eq of ch. 2.3.3), +-10 mm at 1.5 Hz, sampled
at 1 kHz with 5 um RMS displacement noise and 2 N force noise, no hidden
effect. A perfect model leaves the force noise, 2 N over the force RMS
(the floor); the calibrated baseline must come within 1.5x of it on
held-out data, and no effect may be reported.
"""

import numpy as np
import pytest

import identify_cases as cases
import identify_truth as tr
from shockfmu.identify import identify
from shockfmu.identify.noise import noise_std

SIGMA_X, SIGMA_F = 5e-6, 2.0


def table_2_1_case(folder, seed=7):
    mo = tr.Motion(1.5, 0.010)
    t = np.arange(0.0, 8.0, 1e-3)
    F, V = tr.rack_pinion(t, mo, dict(cases.RP))
    rms = float(np.sqrt(np.mean(F ** 2)))
    meta = {k: cases.RP[k] for k in ("k_e", "k_t", "R_internal", "k_h", "r_pinion",
                                      "R_external", "eta", "m_rack")}
    meta["variant"] = "rack_pinion"
    return tr.write_case(folder, "table_2_1", t, mo, F, V, seed=seed, noise_x=SIGMA_X,
                         noise_F=SIGMA_F / rms, meta=meta), rms


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path, rms = table_2_1_case(str(tmp_path_factory.mktemp("noise")))
    return identify([path]), rms


def test_noise_is_estimated_from_the_data(report):
    rep, rms = report
    nz = rep.to_dict()["noise"]
    assert nz["displacement_std"] == pytest.approx(SIGMA_X, rel=0.1)
    assert nz["force_std"] == pytest.approx(SIGMA_F, rel=0.1)
    assert nz["force_nrmse_floor"] == pytest.approx(SIGMA_F / rms, rel=0.1)


def test_baseline_reaches_the_noise_floor(report):
    rep, _ = report
    d = rep.to_dict()
    floor = d["noise"]["force_nrmse_floor"]
    assert d["baseline"]["metrics"]["force_nrmse"] <= 1.5 * floor
    assert rep.verdict == "none", [(c.effect, round(c.score, 3)) for c in rep.ranked]


def test_noise_std_of_white_noise():
    # fourth differences of a slow sine plus N(0, s^2): the estimate recovers s
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 20.0, 1e-3)
    for s in (1e-6, 1e-3):
        y = 0.01 * np.sin(2 * np.pi * 1.5 * t) + rng.normal(0.0, s, len(t))
        assert noise_std(y) == pytest.approx(s, rel=0.05)
