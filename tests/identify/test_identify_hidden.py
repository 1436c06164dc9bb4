"""Hidden effects: data from independent truth models, the tool must name the cause.

For every effect of the vocabulary that applies to the rack-pinion and the
motion-rectifier absorber, at two strengths, with seeded sensor noise
(truth models in ``identify_truth.py``, cases in ``identify_cases.py``):

* the hidden effect is ranked first;
* the held-out force NRMSE of the extended model is at most half the baseline's;
* the identified effect parameter is within 20 % of the truth (25 % for the one case in
  ``REL_CASE``, where the model's own minimum lies 20 % off).

Clean data (baseline physics only) must give ``none``.
"""

import pytest

import identify_cases as cases
from shockfmu.identify import identify

REL = 0.2
#: Cases whose model, fitted to its loss's minimum, holds a parameter farther from the truth.
#: The rectifier's strong clutch lag (1.0 mm dead travel behind the truth's 1e6 N/m clutch
#: spring): the model's clutch (an engagement frequency and a fixed damping ratio) has its
#: loss's minimum at 0.80 mm. Its profile, d_clutch held and the rest refitted, gives raw
#: training losses 0.219, 0.215, 0.234, 0.273 at 0.7, 0.8, 0.9, 1.0 mm. The 0.91 mm it gave
#: before was a search stopped on its budget at loss 0.252 (``test_identify_search.py``);
#: the weak case (0.3 mm) comes out at 0.283 mm.
REL_CASE = {("mmr", "clutch_engagement_lag", "strong"): 0.25}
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
        rel = REL_CASE.get((variant, effect, strength), REL)
        assert top.parameters[name] == pytest.approx(value, rel=rel), (name, top.parameters)
    assert rep.gain["force_nrmse_reduction"] >= 0.5, rep.to_dict()["gain"]


@pytest.mark.parametrize("variant", ["rack_pinion", "mmr"])
def test_clean_data_gives_none(tmp_path, variant):
    path, _ = cases.make(str(tmp_path), variant, None, "clean")
    rep = identify([path])
    assert rep.verdict == "none", [(c.effect, round(c.score, 4)) for c in rep.ranked]
    assert rep.effects == []
    assert rep.gain["force_nrmse_reduction"] == pytest.approx(0.0)


# Was a strict expected failure (named compliance). Cause, measured: a core driven as a host
# drives the FMU (the sample's velocity held over the interval before it) leads the same core
# driven finely by about half a sample, an error first order in the interval: 1.5 % of the
# 40 mH coil's voltage RMS at 2 ms (0.42 % with k_e and L refitted; 0.028 % with the ramp
# below, benchmarks/bench_input_hold.py), against 0.5 % voltage noise, which the contact core's two
# shape parameters took up better than the coil's one lag parameter (held-out voltage NRMSE
# 0.0050 against 0.0062). Identify now drives the cores with ``sampled = 1`` (the velocity
# ramps between samples, the states advance with the ramp's mean: second order,
# tests/physics/test_sampled_ramp.py): inductance 0.00499 (L 39.9 mH) against compliance
# 0.00508.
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
