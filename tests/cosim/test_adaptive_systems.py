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

import re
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


def _clutch_events(ref, signal, fast):
    """Spans of ``ref`` where ``signal`` changes faster than ``fast`` times its largest
    magnitude per second, merged when under 0.5 ms apart."""
    rate = np.abs(np.diff(ref[signal])) / np.diff(ref.time)
    spans = []
    for t in ref.time[:-1][rate > fast * np.max(np.abs(ref[signal]))]:
        if spans and t - spans[-1][1] < 5e-4:
            spans[-1][1] = t
        else:
            spans.append([t, t])
    return spans


def test_steps_are_small_where_the_clutch_acts_and_long_elsewhere():
    """The mmr quarter car's steps near its clutch's switches against elsewhere.

    The switches are found in a fixed 12.5 us run: where the absorber's force changes
    by its largest magnitude in under 5 ms (beyond the 99th percentile of that run's
    rates, 178 per second; the median is 39), 19 spans over 0.3 s, at t = 0 and then
    every 3 to 50 ms. Steps whose middle lies within 0.2 ms of a span are near it.
    The first 10 ms are left out: there the absorbers' energies, which start at zero,
    hold every step to microseconds (``docs/adaptive-target.md``). Measured after
    them: median step 51 us near a switch, 341 us elsewhere (the cores before the
    inertia report divided by the step it spans, 57 and 332 us). The test before
    compared the 5 % of steps with the fastest force change, which were the first
    50 us of the run, not the clutch.
    """
    system = read_ssd(ROOT / "ssp" / "quarter_car_mmr.ssd")
    ref = Master(system, "gauss-seidel", step=1.25e-5).run(0.3, progress=False)
    r = Master(system, "adaptive", step=1e-3).run(0.3, progress=False)
    spans = _clutch_events(ref, "absorber.F", 200.0)
    assert len(spans) > 10
    h, mid = np.diff(r.time), 0.5 * (r.time[1:] + r.time[:-1])
    near = np.zeros(len(h), bool)
    for a, b in spans:
        near |= (mid > a - 2e-4) & (mid < b + 2e-4)
    run = mid > 1e-2
    assert np.median(h[near & run]) < 0.3 * np.median(h[~near & run])
    assert np.median(h[~near & run]) > 1e-4


QUARTER_CARS = ["quarter_car_ball_screw_mmr", "quarter_car_mmr", "quarter_car_rack_pinion",
                "quarter_car_semiactive", "quarter_car_viscous"]


def _energy_run(name, tmp_path, capsys, *options):
    """``shockfmu cosim`` of ``ssp/<name>.ssd``, adaptive with the energy estimate, 0.06 s."""
    rc = cli.main([str(ROOT / "ssp" / f"{name}.ssd"), "--algorithm", "adaptive",
                   "--error-estimate", "energy", *options, "--stop-time", "0.06",
                   "--no-progress", "--out", str(tmp_path)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return out


@pytest.mark.parametrize("name", QUARTER_CARS, ids=str)
def test_the_energy_estimate_runs_the_quarter_cars(name, tmp_path, capsys):
    """``--error-estimate energy`` on the quarter cars, through the CLI.

    Before, it stopped on every car with an absorber of inertia or a clutch (the
    rack-pinion at t = 5.41 ms, "error estimate 1.57 > 1" at h = 1e-8 s; the mmr, ball
    screw and semi-active cars at 39-49 ms at h = 2.5e-9 s), and the issue's mmr run
    over 2 s took 621,807 steps. Two causes in the absorber cores: the inertia force
    divided a velocity jump by the step before (the jump the car hands over spans the
    current one), and a rejected step's retry repaid the held momentum as a force jump
    of about ``m a`` however short the retry; neither falls with the step, so neither
    does the bond's energy residual. A third was the rack-pinion's backlash contact
    engaging with damping, a real force jump, which the jump test missed because the
    residual's absolute floor made it fall with the step.

    Measured over 0.06 s (tol 1e-3): 2744 accepted steps for the rack-pinion, 4772
    for the mmr, 5127 for the ball screw, 4662 for the semi-active car, 3346 for the
    viscous one. The bound, 10000 steps (a mean step of 6 us), is about twice the most
    of these and an eighth of the crawl before (76625 steps, 0.8 us mean, full car).
    """
    out = _energy_run(name, tmp_path, capsys)
    accepted = int(re.search(r"adaptive, (\d+) accepted", out.out).group(1))
    assert accepted < 0.06 / 6e-6, out.out


@pytest.mark.xfail(strict=True, reason=(
    "rack-pinion, energy estimate with extrapolation 2 over 0.06 s: 164 accepted steps, "
    "the vehicle side of the bond 2.34 J against E_mech 2.194 J (6.3 %); the fixed 2 us "
    "run gives 2.305 and 2.304 J"))
def test_the_energy_estimate_with_extrapolation_keeps_the_bond(tmp_path, capsys):
    """``--error-estimate energy --extrapolation 2``: the run ends without the bond warning.

    Known, not fixed. With extrapolation the energy estimate accepts steps whose bond
    residual adds up to far more than ``tol`` of the energy: 6.3 % at tol 1e-3, 1 % at
    tol 1e-4 (50937 accepted and 16410 rejected steps, 1181 of them accepted at the
    smallest step as jumps). Before the cores measured a re-read's inertia from the
    input sampled before the step (``test_extrapolation_inertia.py``) the same run took
    153,871 steps and ended 0.92 % apart. Step doubling with extrapolation 2 ends 0.95 %
    apart at tol 1e-3 (1599 steps) and within 0.1 % at tol 1e-4.
    """
    out = _energy_run("quarter_car_rack_pinion", tmp_path, capsys, "--extrapolation", "2")
    assert "the vehicle side of its bond" not in out.out + out.err, out.out
