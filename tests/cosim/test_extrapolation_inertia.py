"""Extrapolated holds and a rigidly driven mass: the coupling error falls with the step.

Found while checking ``--error-estimate energy`` with ``--extrapolation 2`` (issue 10,
item 4): ``shockfmu cosim ssp/quarter_car_rack_pinion.ssd --algorithm adaptive
--error-estimate energy --extrapolation 2 --stop-time 0.06`` took 153,871 accepted steps
(median 67 ns until 20 ms) and ended with the bond's two sides 0.92 % apart. At fixed
steps the cause showed on its own: with ``extrapolation=2`` the viscous car with a 3 kg
rack (``m_rack = 3``) was 2.6 % off the ``extrapolation=0`` run in travel and 4.8 % in
E_mech at 10, 5 and 2.5 us alike (0.01 s), where a coupling error halves with the step;
without the rack the gap halved (travel 4.45e-4, 2.22e-4, 1.11e-4). The rack-pinion car
(rack and reflected inertia, 0.02 s) was 1.6 % off in travel and 0.65 % in E_mech at 4,
2 and 1 us.

Cause. With ``p > 0`` the Gauss-Seidel step holds the absorber's velocity at the step
mean of the vehicle's (``schemes/explicit.py``, interpolating weights), and the
consistency sweep after the step re-reads the absorber at the vehicle's velocity at the
step's end. The core measured a re-read's inertia force from the held input,
``m (v(t_k+1) - v_mean) / h``: half a step's change, so half the force ``m a``. The
master extrapolates the vehicle's force from those re-reads, while the absorber booked
the whole ``m a`` from its held means: the vehicle felt half the rigid mass at any step.
The cores now measure a re-read's jump from the input the host re-read before the last
step (``physics/absorber.py``, module docstring). Measured after, the same runs: viscous
with the rack 3.9e-4, 1.9e-4, 9.7e-5 in travel; rack-pinion 1.5e-4, 5.0e-5, 4.1e-5 in
travel and 2.3e-4, 6.1e-5, 6.6e-5 in E_mech; the mmr car (1 kg rack, 0.02 s) 4.9e-4,
5.0e-4 at 4 and 2 us against 2.3e-3, 8.2e-3 before (at 1 us its clutch force is rough
for extrapolation with or without the rack, and the run says so).

The test: the gap between the two orders at one step and at half of it. A first-order
coupling error halves; the bound 0.6 leaves room for the second-order part.
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

SSP = Path(__file__).resolve().parents[2] / "ssp"


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(name, stop_time, extrapolation, step, m_rack):
    system = read_ssd(SSP / f"{name}.ssd")
    if m_rack is not None:
        system.component("absorber").parameters["m_rack"] = m_rack
    return Master(system, "gauss-seidel", step=step,
                  extrapolation=extrapolation).run(stop_time, progress=False)


def _gaps(name, stop_time, step, m_rack):
    held = _run(name, stop_time, 0, step, m_rack)
    extrapolated = _run(name, stop_time, 2, step, m_rack)
    x0, x2 = held["vehicle.x"], extrapolated["vehicle.x"]
    travel = float(np.max(np.abs(x2 - x0)) / np.max(np.abs(x0)))
    e0, e2 = held["absorber.E_mech"][-1], extrapolated["absorber.E_mech"][-1]
    return travel, abs(e2 / e0 - 1.0)


@pytest.mark.parametrize("name, stop_time, step, m_rack", [
    pytest.param("quarter_car_viscous", 0.01, 5e-6, 0.0, id="viscous"),
    pytest.param("quarter_car_viscous", 0.01, 5e-6, 3.0, id="viscous_rack_3kg"),
    pytest.param("quarter_car_rack_pinion", 0.02, 4e-6, None, id="rack_pinion"),
])
def test_extrapolated_holds_converge_to_the_held_run(name, stop_time, step, m_rack):
    (x1, e1) = _gaps(name, stop_time, step, m_rack)
    (x2, e2) = _gaps(name, stop_time, 0.5 * step, m_rack)
    assert x2 <= 0.6 * x1, f"travel gap {x1:.3g} at {step:g} s, {x2:.3g} at half of it"
    assert e2 <= 0.6 * e1, f"E_mech gap {e1:.3g} at {step:g} s, {e2:.3g} at half of it"
    assert x2 < 2e-3, f"travel gap {x2:.3g} (before the fix 1.6e-2 to 2.6e-2)"
