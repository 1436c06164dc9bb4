"""Hidden effects: data from independent truth models, the tool must name the cause.

For every effect of the vocabulary that applies to the rack-pinion and the
motion-rectifier absorber, at two strengths, with seeded sensor noise
(truth models in ``identify_truth.py``, cases in ``identify_cases.py``):

* the hidden effect is ranked first;
* the held-out force NRMSE of the extended model is at most half the baseline's;
* the identified effect parameter is within 20 % of the truth.

Clean data (baseline physics only) must give ``none``.
"""

import pytest

import identify_cases as cases
from shockfmu.identify import identify

REL = 0.2
# Every case must pass. The weak viscous friction on the rectifier (150 N s/m) was a strict
# xfail while the rectifier core reported the take-up step's mean flywheel acceleration at
# each clutch engagement: 0.055 force NRMSE against the truth at 500 Hz with the truth's own
# parameters, 94 % of it at the engagement samples. The core now reports the input's
# acceleration there (0.014), and the case's core gain passes 0.5.
IDS = [f"{v}-{e}-{s}" for v, e, s in cases.CASES]


@pytest.mark.parametrize("variant,effect,strength", cases.CASES, ids=IDS)
def test_hidden_effect_is_found(tmp_path, variant, effect, strength):
    path, expect = cases.make(str(tmp_path), variant, effect, strength)
    rep = identify([path])
    top = rep.ranked[0]
    assert top.effect == effect, [(c.effect, round(c.score, 3)) for c in rep.ranked]
    assert rep.effects[0] == effect
    for name, value in expect.items():
        assert top.parameters[name] == pytest.approx(value, rel=REL), (name, top.parameters)
    assert rep.gain["force_nrmse_reduction"] >= 0.5, rep.to_dict()["gain"]


@pytest.mark.parametrize("variant", ["rack_pinion", "mmr"])
def test_clean_data_gives_none(tmp_path, variant):
    path, _ = cases.make(str(tmp_path), variant, None, "clean")
    rep = identify([path])
    assert rep.verdict == "none", [(c.effect, round(c.score, 4)) for c in rep.ranked]
    assert rep.effects == []
    assert rep.gain["force_nrmse_reduction"] == pytest.approx(0.0)


# Cause, measured: at 2 ms a core driven as a host drives the FMU (the sample's velocity held
# over the interval before it) leads the same core driven finely by about half a sample: the
# 40 mH core's voltage on uniform 2 ms samples differs from its run at 0.1 ms steps (velocity
# interpolated) by 1.6 % of its RMS, 0.09 % with the interval's midpoint velocity held; three
# times the 0.5 % voltage noise. The coil's one lag parameter does not take that up, the
# contact's two shape parameters do: held-out voltage NRMSE 0.0062 (coil) against 0.0050
# (compliance). Neither the jitter nor the screening's h_max is the cause: uniform 2 ms samples
# give 0.0058 against 0.0048, and h_max at a tenth of a sample gives the coil's 0.0062 again.
# Holding the midpoint velocity in identify brings the coil to 0.0053, compliance to 0.0051
# (still first, by 0.009 in score), so a fix needs more than the hold.
# Measured since (the 40 mH core with the inductance fit's parameters, true motion, k_e scaled
# by least squares, L free): the hold's error is first order in the substep, not in h_max:
# 0.42 %, 0.22 %, 0.15 % and 0.11 % of the voltage RMS with 1, 2, 3 and 4 substeps per sample
# (x and v interpolated linearly); L = 40 mH held at the midpoint velocity leaves 0.026 %. So
# substeps would need N >= 4 (N times the cost) to come under a fifth of the noise, where a
# second-order hold costs nothing extra: the cores integrating the input as a ramp over each
# step (a first-order hold) is the fix, not more substeps of the zero-order hold.
@pytest.mark.xfail(strict=True, reason=(
    "open: since the screening is the physics core, voltage-only jittered 500 Hz data of a "
    "40 mH coil is named compliance (the contact core's lagging driven speed) instead of "
    "inductance"))
def test_uneven_sampling_and_voltage_only(tmp_path):
    # jittered sample times (+-30 % of the step) and only the voltage recorded:
    # an inductance of 40 mH is still found from the lag of the voltage
    import numpy as np

    import identify_truth as tr

    rng = np.random.default_rng(11)
    mo, T = cases.motion("rack_pinion")
    t = np.arange(0.0, T, 2e-3)
    t = np.sort(t + rng.uniform(-0.3, 0.3, len(t)) * 2e-3)
    t[0] = 0.0
    F, V = tr.rack_pinion(t, mo, dict(cases.RP, L=0.04))
    meta = {k: cases.RP[k] for k in ("R_internal", "R_external")}
    meta["variant"] = "rack_pinion"
    path = tr.write_case(str(tmp_path), "uneven", t, mo, None, V, seed=4, meta=meta)
    rep = identify([path])
    assert rep.verdict == "inductance"
    assert rep.ranked[0].parameters["L"] == pytest.approx(0.04, rel=REL)
    assert rep.gain["force_nrmse_reduction"] is None
    assert rep.gain["voltage_nrmse_reduction"] >= 0.5


def test_measured_velocity_column(tmp_path):
    # a velocity column is used as given (no differentiation of displacement)
    path, expect = cases.make(str(tmp_path), "mmr", "force_offset", "strong")
    import numpy as np

    d = np.genfromtxt(path, delimiter=",", names=True)
    mo, _ = cases.motion("mmr")
    cols = np.column_stack([d["time"], d["displacement"], mo.v(d["time"]), d["force"],
                            d["voltage"]])
    np.savetxt(path, cols, delimiter=",", header="time,displacement,velocity,force,voltage",
               comments="", fmt="%.10g")
    rep = identify([path])
    assert not rep.records[0].velocity_derived
    assert rep.verdict == "force_offset"
    assert rep.ranked[0].parameters["F_offset"] == pytest.approx(25.0, rel=REL)


def test_several_files_fitted_jointly(tmp_path):
    # two records of one device (different noise): leave-one-file-out validation
    p1, expect = cases.make(str(tmp_path), "rack_pinion", "coulomb_friction", "strong", seed=1)
    sub = tmp_path / "second"
    sub.mkdir()
    p2, _ = cases.make(str(sub), "rack_pinion", "coulomb_friction", "strong", seed=2)
    rep = identify([p1, p2])
    assert len(rep.records) == 2
    assert rep.verdict == "coulomb_friction"
    assert rep.gain["force_nrmse_reduction"] >= 0.5
    assert rep.ranked[0].parameters["F_c"] == pytest.approx(expect["F_c"], rel=REL)
