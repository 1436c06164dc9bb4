"""Generator ratings (Table 3.1: 48 V, 2700 rpm, 1.38 A) reported by the rectifier FMUs in fmpy."""

import math
import shutil

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from shockfmu.fmu.build import ensure_built
from shockfmu.fmu.callbacks import logging_callbacks

FMI2_WARNING = 1


@pytest.fixture(scope="module")
def mmr_fmu():
    return ensure_built(["mmr"])["mmr"]


def _run(path, v_of_t, steps, h=1e-3):
    import fmpy

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    log = []
    cb = logging_callbacks(lambda status, category, message: log.append((status, message)))
    where = fmpy.extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=where,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rating")
    fmu.instantiate(loggingOn=True, callbacks=cb)
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        counts = []
        for k in range(steps):
            fmu.setReal([vr["v"]], [v_of_t(k * h)])
            fmu.doStep(k * h, h)
            counts.append(fmu.getReal([vr["n_over_rating"]])[0])
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(where, ignore_errors=True)
    return names, counts, log


def test_rating_output_is_appended_last(mmr_fmu):
    md = read_model_description(str(mmr_fmu))
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outs[:8] == ["F", "P_load", "V_gen", "I_gen", "omega_gen", "E_harvested", "E_mech",
                        "E_loss"]
    assert outs[-1] == "n_over_rating"


def test_one_warning_per_excursion(mmr_fmu):
    # n = k_h k_b / r = 4875 rad/m: 0.1 m/s spins the generator to 487 rad/s (4655 rpm),
    # beyond 2700 rpm; 0.02 m/s (97.5 rad/s) is within every rating. Two bursts, two excursions.
    def v(t):
        return 0.1 if (t < 0.05 or 0.5 <= t < 0.55) else 0.0

    _, counts, log = _run(mmr_fmu, v, 1000)
    warnings = [m for s, m in log if s == FMI2_WARNING and "beyond its rating" in m]
    assert len(warnings) == 2, log
    assert "omega_rated" in warnings[0] and "rpm" in warnings[0]
    assert counts[-1] == 2.0 and counts[10] == 1.0


def test_within_ratings_no_warning(mmr_fmu):
    _, counts, log = _run(mmr_fmu, lambda t: 0.02 * math.sin(2 * math.pi * t), 500)
    assert counts[-1] == 0.0
    assert not [m for s, m in log if "beyond its rating" in m]


def test_semiactive_system_reports_its_exceedance(tmp_path):
    # The skyhook switches the MMR from 1000 ohm to 19 ohm while the flywheel side spins
    # fast: the shipped system goes beyond the 150 W motor's ratings, and says so. One
    # second of road is enough: it counts 7 excursions by then (the first at 9 ms, the
    # rest from 0.15 s on; P_peak 1956 W against the 150 W rating).
    import csv
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).parents[2]
    subprocess.run([sys.executable, "-m", "shockfmu.cli", "cosim",
                    str(root / "ssp" / "quarter_car_semiactive.ssd"), "--stop-time", "1",
                    "--out", str(tmp_path)], check=True, capture_output=True, cwd=root)
    rows = list(csv.reader(open(tmp_path / "results.csv")))
    k = rows[0].index("absorber.n_over_rating [1]")
    assert float(rows[-1][k]) >= 3.0
