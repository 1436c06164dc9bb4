"""The adaptive algorithm on every shipped system, through the CLI.

Before: every vehicle system stopped at t = 0 with "error estimate 657 > 1",
unchanged down to h = 1e-7 s. The estimate compared the absorber's force, a
feed-through output: at t = 0 the road starts 9 mm away from the wheel at rest,
and in a clutch engagement the force jumps; one step of H and two of H/2 put
such a jump at different times, so they differ by the whole jump however small
the step. It also measured each output against its own magnitude, which for a
quantity that starts at zero (the body at rest, the energies) makes every
first step wrong by 100 %. Now the estimate compares the outputs without
feed-through only, each against the largest magnitude reached so far by the
compared outputs of its unit of measure.
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.scenarios import cosim_cli as cli
from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]
SYSTEMS = sorted((ROOT / "ssp").glob("*.ssd"))


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


@pytest.mark.parametrize("ssd", SYSTEMS + [None], ids=lambda p: p.stem if p else "built-in")
def test_adaptive_runs_every_shipped_system(ssd, tmp_path, capsys):
    argv = [str(ssd)] if ssd is not None else []
    rc = cli.main(argv + ["--algorithm", "adaptive", "--stop-time", "0.1", "--no-progress",
                          "--out", str(tmp_path)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "adaptive" in out.out and (tmp_path / "results.csv").is_file()


def test_steps_are_small_where_the_clutch_acts_and_long_elsewhere():
    r = Master(read_ssd(ROOT / "ssp" / "quarter_car_mmr.ssd"), "adaptive", step=1e-3).run(
        0.3, progress=False)
    h = np.diff(r.time)
    rate = np.abs(np.diff(r["absorber.F"])) / h  # clutch engagement: F rises at K_c dx/dt
    hot = rate > np.quantile(rate, 0.95)
    # Measured over 0.5 s: median 2.3 us where the force changes fastest, 0.26 ms elsewhere.
    assert np.median(h[hot]) < 0.05 * np.median(h[~hot])
    assert np.median(h[~hot]) > 1e-4


ENERGY_FAILS = {  # measured over 0.06 s, tol 1e-3 (3ccef06)
    "quarter_car_rack_pinion": "rejected at t = 5.41 ms with h = 1e-8 s: estimate 1.57 > 1",
    "quarter_car_mmr": "rejected at t = 43.5 ms with h = 2.5e-9 s: estimate 1.28 > 1",
    "quarter_car_ball_screw_mmr": "rejected at t = 49.1 ms with h = 2.5e-9 s: estimate 7.03 > 1",
    "quarter_car_semiactive": "rejected at t = 39.2 ms with h = 2.5e-9 s: estimate 1.83 > 1",
}


@pytest.mark.parametrize("name", ["quarter_car_viscous"] + sorted(ENERGY_FAILS), ids=str)
def test_the_energy_estimate_runs_the_quarter_cars(name, tmp_path, capsys, request):
    """``--error-estimate energy`` on the quarter cars, through the CLI.

    It fails on every one with an absorber of inertia or a clutch: each bond's energy
    residual over a step, ``|int F v_used - int F_used v|``, stops falling with the step
    below about a microsecond. At 0.1-0.2 us steps the absorber's side of the
    rack-pinion's bond takes -3.7e-7 J over a step where the car's side gives 1.4e-6 J
    (t = 1.1 ms, tol 1e-3, step 1 ms first). The full car (not run here: 32 s) finishes
    0.06 s with 76625 accepted and 15659 rejected steps, a mean step of 0.8 us. The
    viscous car runs (3346 steps over 0.06 s). Strict expected failures with the
    message measured, so that the test fails as soon as one of them runs.
    """
    if name in ENERGY_FAILS:
        request.applymarker(pytest.mark.xfail(strict=True, reason=ENERGY_FAILS[name]))
    rc = cli.main([str(ROOT / "ssp" / f"{name}.ssd"), "--algorithm", "adaptive",
                   "--error-estimate", "energy", "--stop-time", "0.06", "--no-progress",
                   "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
