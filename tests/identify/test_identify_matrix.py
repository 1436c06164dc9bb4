"""Hidden effects across rig conditions (issue 9 item 6), truth from ``identify_truth``.

Each case varies the rig: displacement noise 1-10 um RMS, force noise 0.5-1 %
of RMS, sampling 500 Hz to 5 kHz, sine, multisine or band-limited random
motion, reflected inertia 3-253 kg (rack-pinion: ``m_rack = 3 kg`` plus the
driven mass; thesis Table 2.1 gives 253 kg) and 3-300 kg (rectifier
flywheel, ``m_s``), every rack-pinion effect at a weak or strong size, clean data,
and two effects at once. The truth generator (``identify_truth.py``) is
integrated with ``solve_ivp`` from the thesis equations and shares no code
with ``shockfmu``.

Asserted for every case: identify names the hidden effect (``none`` on clean
data; either effect first and both in the extended model for two at once),
and the held-out force gain measured with the FMU's core is at least half
the gain of the truth model, whose error is the force noise floor:
``1 - e/b >= (1 - f/b) / 2``, i.e. ``e <= (b + f) / 2``.
"""

import math

import numpy as np
import pytest

import identify_cases as cases
import identify_truth as tr
from shockfmu.identify import identify

RP_META = ("k_e", "k_t", "R_internal", "k_h", "r_pinion", "R_external", "eta", "m_rack")


def motion(kind, T):
    if kind == "sine":
        return tr.Motion(1.5, 0.010, t_ramp=0.4)
    if kind == "multisine":
        return tr.Tones.multisine(1.0, 0.012, n=3, seed=2)
    return tr.Tones.random(0.5, 3.0, 0.010, seed=3)


# id: (variant, motion, fs [Hz], sigma_x [m], force noise [of RMS], reflected mass [kg],
#      truth extras, expected effects)
CASES = {
    "clean-sine-1k-5um-253kg": ("rack_pinion", "sine", 1000, 5e-6, 0.005, None, {}, ()),
    "clean-multisine-5k-10um-3kg": ("rack_pinion", "multisine", 5000, 10e-6, 0.01, 0.0, {},
                                    ()),
    "clean-random-500-1um-100kg": ("rack_pinion", "random", 500, 1e-6, 0.005, 97.0, {}, ()),
    "coulomb-weak-multisine-1k": ("rack_pinion", "multisine", 1000, 5e-6, 0.005, None,
                                  {"F_c": 30.0}, ("coulomb_friction",)),
    "coulomb-strong-random-500-10um-50kg": ("rack_pinion", "random", 500, 10e-6, 0.01, 47.0,
                                            {"F_c": 100.0}, ("coulomb_friction",)),
    "hysteresis-strong-sine-2k": ("rack_pinion", "sine", 2000, 2e-6, 0.005, None,
                                  {"F_hyst": 150.0, "x_hyst": 1e-3}, ("hysteresis",)),
    "backlash-weak-0.6mm-sine-1k": ("rack_pinion", "sine", 1000, 5e-6, 0.005, None,
                                    {"B": 0.6e-3, "K_b": 1e7, "C_b": 2e4}, ("backlash",)),
    "inductance-45mH-multisine-1k": ("rack_pinion", "multisine", 1000, 5e-6, 0.005, None,
                                     {"L": 0.045}, ("inductance",)),
    "asymmetric-strong-random-1k": ("rack_pinion", "random", 1000, 3e-6, 0.01, None,
                                    {"R_rebound": 1.0, "R_jounce": 3.0},
                                    ("asymmetric_damping",)),
    "offset+coulomb-multisine-1k": ("rack_pinion", "multisine", 1000, 5e-6, 0.005, None,
                                    {"F_offset": 60.0, "F_c": 60.0},
                                    ("force_offset", "coulomb_friction")),
    # motion rectifier: flywheel m_s with generator damping c_g (tau = m_s / c_g = 50 ms)
    "mmr-clean-multisine-2k-300kg": ("mmr", "multisine", 2000, 3e-6, 0.01, 300.0,
                                     {"c_g": 6000.0}, ()),
    "mmr-clean-random-1k-3kg": ("mmr", "random", 1000, 5e-6, 0.005, 3.0, {"c_g": 100.0}, ()),
    # the clean rectifier case (3 Hz), and the same bench read as a ball screw
    "mmr-clean-sine-3Hz-1k": ("mmr", "sine", 1000, 5e-6, 0.005, 50.0, {}, ()),
    "ball_screw-coulomb-sine-3Hz-1k": ("ball_screw_mmr", "sine", 1000, 5e-6, 0.005, 50.0,
                                       {"F_c": 20.0}, ("coulomb_friction",)),
    "mmr-clutch-lag-sine-1k": ("mmr", "sine", 1000, 5e-6, 0.005, 50.0,
                               {"d_clutch": 0.5e-3, "K_c": 1e6}, ("clutch_engagement_lag",)),
    "mmr-inductance-45mH-multisine-1k": ("mmr", "multisine", 1000, 5e-6, 0.005, 50.0,
                                         {"L": 0.045}, ("inductance",)),
}


def make(folder, variant, kind, fs, sx, sF, m1, extra):
    if variant in ("mmr", "ball_screw_mmr"):
        T = 4.0
        mo = {"sine": lambda: tr.Motion(3.0, 0.005, t_ramp=0.3),
              "multisine": lambda: tr.Tones.multisine(1.5, 0.008, n=3, seed=4),
              "random": lambda: tr.Tones.random(1.0, 5.0, 0.006, seed=5)}[kind]()
        t = np.arange(0.0, T, 1.0 / fs)
        F, V = tr.mmr(t, mo, dict(cases.MMR, m_s=m1, **extra))
        meta = {"variant": variant, "R_internal": 0.8, "R_external": 1.0}
        return tr.write_case(folder, "case", t, mo, F, V, seed=3, noise_x=sx, noise_F=sF,
                             meta=meta)
    T = 6.0 if kind != "random" else 8.0
    mo = motion(kind, T)
    t = np.arange(0.0, T, 1.0 / fs)
    p = dict(cases.RP, **extra)
    if m1 is not None:
        p["m_1"] = m1
    F, V = tr.rack_pinion(t, mo, p)
    meta = {k: cases.RP[k] for k in RP_META}
    meta["variant"] = variant
    return tr.write_case(folder, "case", t, mo, F, V, seed=int(fs) + len(extra), noise_x=sx,
                         noise_F=sF, meta=meta)


@pytest.mark.parametrize("case", list(CASES))
def test_matrix(tmp_path, case):
    variant, kind, fs, sx, sF, m1, extra, expect = CASES[case]
    rep = identify([make(str(tmp_path), variant, kind, fs, sx, sF, m1, extra)])
    ranked = [(c.effect, round(c.score, 3)) for c in rep.ranked]
    d = rep.to_dict()
    if not expect:
        assert rep.verdict == "none", ranked
        return
    assert rep.verdict in expect, ranked
    assert set(expect) <= set(rep.effects), (rep.effects, ranked)
    b = d["baseline"]["metrics"]["force_nrmse"]
    e = d["extended"]["metrics"]["force_nrmse"]
    f = d["noise"]["force_nrmse_floor"]
    assert e <= 0.5 * (b + f), (b, e, f)
