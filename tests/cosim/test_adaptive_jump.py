"""The adaptive step across a jump that no step can resolve.

On ``ssp/quarter_car_semiactive.ssd`` with ``extrapolation=2, tol=1e-4`` the run stopped
at t = 8.9 ms: "adaptive step rejected ... with the smallest step h = 1e-07 s: error
estimate 2.01e+03 > 1". The compared output that differed was the absorber's E_loss:
0.0725 J after one step of 0.1 us and 0.4787 J after two of half, the same 0.406 J at
0.29 us. The rectifier's compliant clutch (K_c = 5e6 N/m) books its wound-up energy
(``K_c phi^2 / 2``, 0.4 mm at about 2 kN) as loss when the velocity reverses and the
other clutch takes over; one side of the reversal has it, the other not, whatever the
step. A coupling error falls with the step as ``H^2`` or faster; this did not fall at
all. Such a step is now accepted at the smallest step (the jump located to within it),
counted and noted; a refusal by a unit at the smallest step and an error that still
falls with the step still stop the run (``test_cosim_errors.py``, last test here).
"""

from pathlib import Path

import pytest

from unit_fmus import build_test_fmus

from shockfmu.cosim.master import Master
from shockfmu.errors import CouplingError
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component, Connection, System
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]


def test_a_jump_that_no_step_resolves_is_accepted_at_the_smallest_step():
    ensure_built()
    system = read_ssd(ROOT / "ssp" / "quarter_car_semiactive.ssd")
    r = Master(system, "adaptive", step=1e-3, tol=1e-4, extrapolation=2).run(
        0.0095, progress=False)
    assert r.time[-1] == pytest.approx(0.0095)
    assert r.loop_stats["adaptive_jumps"] == 1
    note = r.messages["master"][0]
    assert note.startswith("t = 0.0088977") and "absorber.E_loss" in note, note
    assert "accepted at the smallest step" in note


def test_an_error_that_still_falls_at_the_smallest_step_stops_the_run(tmp_path_factory):
    # x' = y, y' = -x as two integrators: a smooth coupling error, which falls as H^2.
    # A tolerance no step above min_step reaches is a failure, not a jump.
    f = str(build_test_fmus(tmp_path_factory.getbasetemp() / "jump_test_fmus")["integrator"])
    system = System("oscillator", [
        Component("A", f, parameters={"y0": 1.0, "gain": 1.0}),
        Component("B", f, parameters={"y0": 0.0, "gain": -1.0}),
    ], [Connection("B", "y", "A", "u"), Connection("A", "y", "B", "u")])
    master = Master(system, "adaptive", step=1e-2, tol=1e-13, atol=1e-16, min_step=1e-5)
    with pytest.raises(CouplingError, match=r"smallest step h = 1e-05 s: error estimate"):
        master.run(1.0, progress=False)
