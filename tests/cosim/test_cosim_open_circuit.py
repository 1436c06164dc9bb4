"""A light load up to an open circuit through the CLI: the harvested energy stays physical.

Found by fault injection: ``shockfmu cosim ssp/bench_ch4_100ohm.ssd --param
load.R=1e12`` printed P_avg = 335 W where the load takes nanowatts (the overrun
solution of the motion rectifier cancelled catastrophically as the generator
damping ``c ~ 1/R`` vanished). A semi-active absorber opens its circuit in normal
use, so the whole range must hold.
"""

import csv
from pathlib import Path

import pytest

from shockfmu.scenarios import cosim_cli as cli

SSP = Path(__file__).resolve().parents[2] / "ssp"


def run(tmp_path, R, system="bench_ch4_100ohm.ssd"):
    out = tmp_path / f"R{R:g}"
    assert cli.main([str(SSP / system), "--param", f"load.R={R!r}", "--stop-time", "1",
                     "--out", str(out), "--no-plots", "--no-progress"]) == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.reader(fh))
    head = [h.split(" [")[0] for h in rows[0]]
    last = dict(zip(head, map(float, rows[-1])))
    first = dict(zip(head, map(float, rows[1])))
    return {k: last[k] - first[k] for k in ("absorber.E_harvested", "absorber.E_mech",
                                             "absorber.E_loss")}


@pytest.mark.parametrize("system", ["bench_ch4_100ohm.ssd"])
def test_harvested_energy_falls_as_one_over_R_up_to_an_open_circuit(tmp_path, system):
    # With the rotating side spinning at the input's speed, the load power is
    # V^2 R / R_tot^2 ~ V^2 / R once R >> R_internal: a thousandfold R, a thousandth
    # of the energy (to 1e-6: R_internal / R and the flywheel's slower overrun).
    E = {R: run(tmp_path, R, system) for R in (1e6, 1e9, 1e12)}
    for R, e in E.items():
        assert 0.0 < e["absorber.E_harvested"] <= e["absorber.E_mech"]
        assert e["absorber.E_loss"] <= e["absorber.E_mech"] * (1 + 1e-9)
    assert E[1e9]["absorber.E_harvested"] / E[1e6]["absorber.E_harvested"] == pytest.approx(
        1e-3, rel=1e-3)
    assert E[1e12]["absorber.E_harvested"] / E[1e9]["absorber.E_harvested"] == pytest.approx(
        1e-3, rel=1e-5)
