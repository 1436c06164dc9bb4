"""report.json schema, the .ssv parameter set and the command line."""

import json
import os

import pytest

import identify_cases as cases
from shockfmu.identify.cli import main
from shockfmu.identify.ssv import NS, read_ssv


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = str(tmp_path_factory.mktemp("report"))
    path, _ = cases.make(folder, "rack_pinion", "coulomb_friction", "strong")
    out = os.path.join(folder, "out")
    rc = main([path, "--out", out])
    return rc, out


def test_cli_exit_status(run):
    assert run[0] == 0


def test_report_json_schema(run):
    with open(os.path.join(run[1], "report.json")) as fh:
        d = json.load(fh)
    assert set(d) == {"variant", "noise", "default_fmu", "baseline", "findings", "verdict",
                      "extended", "gain"}
    assert d["verdict"] == "coulomb_friction"
    assert d["variant"] == "rack_pinion"
    assert set(d["noise"]) == {"displacement_std", "force_std", "voltage_std", "current_std",
                               "force_nrmse_floor", "voltage_nrmse_floor"}
    assert 0 < d["noise"]["force_nrmse_floor"] < 0.02  # 0.5 % of RMS force noise (cases)
    assert set(d["default_fmu"]) == {"parameters", "inputs", "metrics", "residual"}
    # the shipped FMU (Table 2.1 friction defaults) is far from this bench
    assert d["default_fmu"]["metrics"]["force_nrmse"] > 0.3
    assert set(d["baseline"]) == {"parameters", "inputs", "metrics", "screening"}
    assert set(d["baseline"]["metrics"]) == {"force_nrmse", "voltage_nrmse"}
    assert set(d["extended"]) == {"effects", "parameters", "inputs", "metrics", "screening",
                                  "rejected_by_core"}
    assert d["extended"]["rejected_by_core"] == []
    assert set(d["gain"]) == {"force_nrmse_reduction", "voltage_nrmse_reduction"}
    for f in d["findings"]:
        assert set(f) == {"effect", "score", "evidence", "parameters", "metrics", "gain"}
        assert set(f["gain"]) == {"force", "voltage"}
    scores = [f["score"] for f in d["findings"]]
    assert scores == sorted(scores, reverse=True)
    assert d["findings"][0]["effect"] == "coulomb_friction"
    assert "none" in [f["effect"] for f in d["findings"]]
    assert d["extended"]["effects"][0] == "coulomb_friction"


def test_html_and_plots_written(run):
    with open(os.path.join(run[1], "report.html")) as fh:
        page = fh.read()
    pngs = [f for f in os.listdir(run[1]) if f.endswith(".png")]
    assert len(pngs) == 2  # force and voltage
    for p in pngs:
        assert p in page


def test_ssv_parameter_set(run):
    path = os.path.join(run[1], "rack_pinion.ssv")
    with open(path) as fh:
        text = fh.read()
    assert NS in text and 'version="1.0"' in text
    vals = read_ssv(path)
    assert vals["rack_pinion.F_c"][1] == "N"
    assert vals["rack_pinion.F_c"][0] == pytest.approx(100.0, rel=0.2)
    # C_eq maps to k_v through the known generator constants (ch. 2.2.5): ~0 here
    assert abs(vals["rack_pinion.k_v"][0]) < 100.0


def test_cli_bad_data_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("time,displacement\n0,0\n1,1\n")
    assert main([str(p), "--out", str(tmp_path / "out")]) == 2
    assert "force" in capsys.readouterr().err


def test_calibrated_ssv_runs_in_the_fmu_through_the_master(run):
    # The .ssv names parameters of the variant's FMU: bound to a bench system it runs
    # in shockfmu's master, and the calibrated friction changes the force.
    import numpy as np

    from shockfmu.cosim.master import Master
    from shockfmu.fmu.build import ensure_built
    from shockfmu.ssp.model import Component, Connection, System

    vals = read_ssv(os.path.join(run[1], "rack_pinion.ssv"))
    params = {k.split(".", 1)[1]: v for k, (v, _) in vals.items()}
    f = ensure_built(["bench_rig", "rack_pinion"])

    def bench(absorber_params):
        system = System("bench", [
            Component("rig", str(f["bench_rig"]),
                      parameters={"frequency": 0.25, "amplitude": 0.05}),
            Component("absorber", str(f["rack_pinion"]), parameters=absorber_params),
        ], [Connection("rig", "x", "absorber", "x"), Connection("rig", "v", "absorber", "v")])
        r = Master(system, "gauss-seidel", step=1e-3).run(1.0, progress=False)
        return float(np.asarray(r["absorber.E_mech"])[-1])

    calibrated, default = bench(params), bench({})
    assert calibrated > 0 and default > 0
    assert calibrated != pytest.approx(default, rel=1e-3)
