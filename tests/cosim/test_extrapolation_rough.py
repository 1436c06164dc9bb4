"""An extrapolated hold that predicts its source worse than holding it says so (issue 10).

Found (fixed-step Gauss-Seidel at 0.1 ms over 0.25 s, the full car 0.1 s; errors against
a 12.5 us run, as in ``test_adaptive_target.py``): ``--extrapolation 1`` left the mmr car's travel error 14
times, and its E_mech error 25 times, those of ``--extrapolation 0`` (2.2e-1 and 1.0e-1
against 1.6e-2 and 3.9e-3), the ball screw car's 9.9 and 9.8 times, the rack-pinion car's
3.3 and 2.8, the full car's 2.3 and 2.5 and the semi-active car's 1.9 and 1.9, with exit
status 0 and no word; on the viscous car both were 6.7 and 4.4 times smaller. An
absorber's force changes from step to step by jumps (a clutch's engagements, the report of
a rigidly driven inertia from the held velocity's jump), which a straight line through the
last two values overshoots: summed over the run, the line missed the mmr force's next value
by 1.35 times its change over the step (ball screw 1.51, rack-pinion 1.09, the full car's
front ones 1.05 and 1.28, its rear ones 0.47 and 0.41, the semi-active car's 0.30), the
viscous force's by 0.02. The road's rate is
constant between the profile's points and jumps at them: the line misses by 2.0 times.

The run now names every extrapolated source that a straight line predicted worse than
holding its value (``ROUGH`` in ``cosim/schemes/explicit.py``), in ``summary.txt``'s step
line and the master's messages. The accuracy comparisons below are the finding itself,
so that the flag stays tied to a loss of accuracy that was measured: a 25 us reference for
the mmr car (its errors at 0.1 ms are 14 times apart), 12.5 us for the viscous car (whose
extrapolated error, 1.75e-4, is below the 25 us run's own).
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.cosim.schemes.explicit import ROUGH
from shockfmu.fmu.build import ensure_built
from shockfmu.scenarios import cosim_cli as cli
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]
STOP = 0.25


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(name, step, extrapolation=0):
    return Master(read_ssd(ROOT / "ssp" / f"{name}.ssd"), "gauss-seidel", step=step,
                  extrapolation=extrapolation).run(STOP, progress=False)


def _travel_error(r, ref):
    x = np.interp(ref.time, r.time, r["vehicle.x"])
    return float(np.max(np.abs(x - ref["vehicle.x"])) / np.max(np.abs(ref["vehicle.x"])))


def test_the_mmr_cars_force_is_named_and_extrapolating_it_costs_accuracy():
    ref = _run("quarter_car_mmr", 2.5e-5)
    held, extrapolated = _run("quarter_car_mmr", 1e-4), _run("quarter_car_mmr", 1e-4, 1)
    e0, e1 = _travel_error(held, ref), _travel_error(extrapolated, ref)
    assert e1 > 3.0 * e0, (e0, e1)  # measured 2.2e-1 against 1.5e-2
    rough = extrapolated.loop_stats["extrapolation_rough"]
    assert set(rough) == {"absorber.F", "road.dz_r"}, rough
    assert rough["absorber.F"] > ROUGH  # measured 1.35
    assert rough["road.dz_r"] == pytest.approx(2.0, abs=0.05)  # constant between jumps
    note = next(m for m in extrapolated.messages["master"] if "absorber.F" in m)
    assert note.startswith("extrapolation 1: absorber.F (into vehicle.F) is rough at this step")
    assert "extrapolation_rough" not in held.loop_stats  # order 0 extrapolates nothing


def test_the_viscous_cars_force_is_not_named_and_extrapolating_it_pays():
    ref = _run("quarter_car_viscous", 1.25e-5)
    held, extrapolated = _run("quarter_car_viscous", 1e-4), _run("quarter_car_viscous", 1e-4, 1)
    e0, e1 = _travel_error(held, ref), _travel_error(extrapolated, ref)
    assert e1 < 0.5 * e0, (e0, e1)  # measured 1.75e-4 against 1.18e-3
    assert set(extrapolated.loop_stats["extrapolation_rough"]) == {"road.dz_r"}


def test_the_summary_says_which_sources_extrapolation_predicted_worse(tmp_path, capsys):
    argv = [str(ROOT / "ssp" / "quarter_car_mmr.ssd"), "--extrapolation", "1", "--step",
            "1e-4", "--stop-time", "0.05", "--out", str(tmp_path / "o"), "--no-plots",
            "--no-progress"]
    assert cli.main(argv) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert ("extrapolation 1 predicted road.dz_r, absorber.F worse than holding the value "
            "(a straight line missed 2.00, ") in first, first
    assert "predicted road.dz_r, absorber.F worse" in (tmp_path / "o" / "summary.txt").read_text()
