"""A changing communication step costs no accuracy of its own (issue 10, item 4).

The adaptive master's steps change from one to the next. A rigidly driven
mass in an absorber (the 3 kg rack of ``quarter_car_rack_pinion``) hands its
velocity jumps' impulse ``m dv`` to the vehicle through a force reported for a
hold as long as the next step. The cores divided the jump by the step before
it, so a hold of another length delivered more or less than ``m dv``: on
12.5 ms of the quarter car, Gauss-Seidel steps of 5, 5, 15, 15, 5, 5, ... us
(mean 10 us) gave an E_mech error 78 times, and a travel error 111 times, those
of uniform 10 us steps. Each report now divides a jump by the interval it
spans (``physics/absorber.py``, ``_advance``); measured after: 1.61 and 1.72
times (E_mech 4.15e-4 against 2.58e-4, travel 2.75e-4 against 1.60e-4). A
first fix booked what a hold left undelivered and added it to the next
reports (0.44 and 0.76 times), but that catch-up force jumped by about m a at
every step the adaptive master retried, which its error estimates took for
step error on every car with a rack or a clutch.

The steps are the adaptive stepper's (step doubling, every step accepted) with
its controller replaced by a fixed pattern, so both runs take the same kind of
macro steps; the reference is fixed 3.125 us Gauss-Seidel. Bound: twice the
uniform run's error (a changing step may cost some accuracy, not a factor of 80).
"""

import itertools
from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.cosim.schemes import adaptive
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

SSD = Path(__file__).resolve().parents[2] / "ssp" / "quarter_car_rack_pinion.ssd"
T = 0.0125


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(algorithm, step, **options):
    return Master(read_ssd(SSD), algorithm, step=step, **options).run(T, progress=False)


def _errors(r, ref):
    k = "absorber.E_mech"
    e_mech = abs((r[k][-1] - ref[k][-1]) / ref[k][-1])
    x = np.interp(ref.time, r.time, r["vehicle.x"])
    travel = float(np.max(np.abs(x - ref["vehicle.x"])) / np.max(np.abs(ref["vehicle.x"])))
    return e_mech, travel


def test_alternating_steps_cost_no_more_than_uniform_ones(monkeypatch):
    ref = _run("gauss-seidel", 3.125e-6)
    monkeypatch.setattr(adaptive, "step_factor", lambda *a, **k: 1.0)
    uniform = _run("adaptive", 2e-5, tol=1e9, min_step=1e-7)  # pairs of 10 us
    pattern = itertools.cycle([3.0, 1.0 / 3.0])
    monkeypatch.setattr(adaptive, "step_factor", lambda *a, **k: next(pattern))
    alternating = _run("adaptive", 1e-5, tol=1e9, min_step=1e-7)  # 5, 5, 15, 15, ... us
    assert alternating.rejected_steps == uniform.rejected_steps == 0
    assert abs(alternating.accepted_steps - uniform.accepted_steps) <= 2  # same mean step
    (e_u, x_u), (e_a, x_a) = _errors(uniform, ref), _errors(alternating, ref)
    assert e_a <= 2.0 * e_u, f"E_mech: alternating {e_a:.3g}, uniform {e_u:.3g}"
    assert x_a <= 2.0 * x_u, f"travel: alternating {x_a:.3g}, uniform {x_u:.3g}"
