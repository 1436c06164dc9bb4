"""The written ``.ssv`` closes the loop: the FMU in fmpy reproduces identify's prediction.

For every variant: identify a record with a hidden effect, load the variant's
built FMU in fmpy, apply every parameter and input start value of the
``.ssv`` identify wrote (``sampled = 1`` among them), set the first sample as
the inputs at the start time, drive it with the measured displacement (and the
velocity identify derived from it), and compare the force with identify's
extended prediction. The issue asks for 1 % of the force range; the FMU
runs the same core code, so the agreement is at rounding level and 1e-6 of
range is asserted (a wrong or missing parameter in the ``.ssv`` shows as
percent-level differences, see ``test_ssv_without_the_baseline_does_not_reproduce``).
"""

import json
import os

import numpy as np
import pytest

import identify_cases as cases
import identify_truth as tr
from shockfmu.fmu import hosts
from shockfmu.fmu.build import ensure_built
from shockfmu.identify import identify
from shockfmu.identify.ssv import read_ssv

INPUTS = ("R_load", "R_jounce", "R_rebound")
TOL = 1e-6  # of the force range


def viscous_case(folder):
    # a linear damper with Coulomb friction (the test's own formula, no shared code)
    mo = tr.Motion(1.5, 0.02, 4.0, 0.004)
    t = np.arange(0.0, 4.0, 2e-3)
    v = mo.v(t)
    F = 2500.0 * v + 40.0 * np.sign(v)
    return tr.write_case(folder, "viscous_coulomb", t, mo, F, None, seed=3,
                         meta={"variant": "viscous"})


def ball_screw_case(folder):
    mo, T = cases.motion("mmr")
    t = np.arange(0.0, T, 2e-3)
    F, V = tr.mmr(t, mo, dict(cases.MMR, k_v=300.0))
    meta = {"variant": "ball_screw_mmr", "R_internal": 0.8, "R_external": 1.0}
    return tr.write_case(folder, "bs_viscous", t, mo, F, V, seed=5, meta=meta)


CASES = {
    "rack_pinion": lambda d: cases.make(d, "rack_pinion", "coulomb_friction", "strong")[0],
    "mmr": lambda d: cases.make(d, "mmr", "inertia", "strong")[0],
    "ball_screw_mmr": ball_screw_case,
    "viscous": viscous_case,
}


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(list(CASES))


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """``identified(variant)``: identify run on the variant's case with ``out``, once per module.

    Two tests use the rack-pinion identification (the same record, the same call);
    they read its report and ``.ssv`` (a test that edits the ``.ssv`` edits a copy).
    """
    done = {}

    def get(variant):
        if variant not in done:
            folder = tmp_path_factory.mktemp(f"closed_loop_{variant}")
            path = CASES[variant](str(folder))
            out = str(folder / "out")
            done[variant] = (identify([path], variant=variant, out=out), out)
        return done[variant]
    return get


def run_fmu(fmu, rec, ssv_path):
    vals = {k.split(".", 1)[1]: v for k, (v, _) in read_ssv(ssv_path).items()}
    inputs = {k: vals.pop(k) for k in INPUTS if k in vals}
    n = len(rec) - 1
    series = {"x": rec.x[1:].tolist(), "v": rec.v[1:].tolist()}
    for k, val in inputs.items():
        series[k] = [val] * n
    h = float(rec.t[1] - rec.t[0])
    initial = dict(inputs, x=float(rec.x[0]), v=float(rec.v[0]))  # sample 0 at t_0
    out = hosts.run_fmpy(fmu, series, ["F"], h, parameters=vals, initial=initial)
    return np.asarray(out["F"])


@pytest.mark.parametrize("variant", list(CASES))
def test_fmu_with_ssv_reproduces_identify(fmus, identified, variant):
    rep, out = identified(variant)
    rec = rep.records[0]
    F_fmu = run_fmu(fmus[variant], rec, os.path.join(out, f"{variant}.ssv"))
    F_id = rep.calib["extended"]["preds"][0]["F"][1:]
    span = float(np.ptp(rec.force))
    assert np.max(np.abs(F_fmu - F_id)) <= TOL * span
    # and the report's claim is what the FMU does on the held-out part
    with open(os.path.join(out, "report.json")) as fh:
        claimed = json.load(fh)["extended"]["metrics"]["force_nrmse"]
    held = ~rep.calib["masks"][0][1:]
    y = rec.force[1:][held]
    got = float(np.sqrt(np.mean((F_fmu[held] - y) ** 2) / np.mean(y ** 2)))
    assert got == pytest.approx(claimed, rel=0.02, abs=1e-3)


def test_ssv_without_the_baseline_does_not_reproduce(tmp_path, fmus, identified):
    # the check above can fail: the effect parameters alone (what the .ssv held
    # before) leave the FMU far from the prediction
    rep, out = identified("rack_pinion")
    from shockfmu.identify.ssv import write_ssv

    vals = {k.split(".", 1)[1]: v for k, (v, _) in
            read_ssv(os.path.join(out, "rack_pinion.ssv")).items()}
    ssv = str(tmp_path / "rack_pinion.ssv")  # a copy with F_c alone (the shared one stays)
    write_ssv(ssv, {k: vals[k] for k in ("F_c",)}, "rack_pinion")
    rec = rep.records[0]
    F_fmu = run_fmu(fmus["rack_pinion"], rec, ssv)
    F_id = rep.calib["extended"]["preds"][0]["F"][1:]
    assert np.max(np.abs(F_fmu - F_id)) > 0.05 * float(np.ptp(rec.force))
