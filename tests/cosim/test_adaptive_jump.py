"""The adaptive step across a jump that no step can resolve.

A difference between one step of ``H`` and two of ``H/2`` that falls with the step
as ``H^2`` or faster is a step error; one that falls slower straddles a jump, and
such a step is accepted at the smallest step (the jump located to within it),
counted and noted. A refusal by a unit at the smallest step and an error that still
falls as a step error does still stop the run (``test_cosim_errors.py``, last test
here).

Found first on ``ssp/quarter_car_semiactive.ssd`` with ``extrapolation=2, tol=1e-4``:
the run stopped at t = 8.9 ms, "error estimate 2.01e+03 > 1" at h = 1e-07 s. The
absorber's E_loss was 0.0725 J after one step of 0.1 us and 0.4787 J after two of
half, the same 0.406 J at 0.29 us: the rectifier's compliant clutch (K_c = 5e6 N/m)
books its wound-up energy as loss when the velocity reverses, on one side of the
reversal and not on the other, whatever the step. Since the cores divide an inertia
jump by the interval it spans, that run no longer lands a step across it.

The same reversal at tol 1e-5 (no extrapolation) stopped the run at
t = 8.96475 ms: "error estimate 1.3 > 1" at h = 1e-7 s. There the compared output
that differed was the car's velocity, and the estimate fell as the step: 7.42,
2.45, 1.41, 1.30 at 0.57, 0.19, 0.108 and 0.1 us. A force that jumps inside the
step (the clutch that takes over) is applied at different instants by the two
runs, so the velocity they give differs by the jump times a part of the step; the
jump test took only an estimate that fell by less than ``sqrt(H / H_prev)`` for a
jump, and now takes one that falls by less than ``(H / H_prev)^1.5``.

The rack-pinion's backlash contact closes with damping at t = 5.40 ms, a jump of
its force of about 830 N. With the energy estimate the bond's energy residual over
a step is that jump times the velocity and a part of the step; against
``energy_atol + tol p H`` it fell as the step once the absolute floor took over,
and the run stopped there at the smallest step (before the cores' inertia fix it
stopped there too, "error estimate 1.57 > 1" at h = 1e-8 s). Each measure is now
judged on its own by the same rule.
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


def test_a_force_jump_inside_the_step_is_accepted_at_the_smallest_step():
    ensure_built()
    system = read_ssd(ROOT / "ssp" / "quarter_car_semiactive.ssd")
    r = Master(system, "adaptive", step=1e-3, tol=1e-5).run(0.0095, progress=False)
    assert r.time[-1] == pytest.approx(0.0095)
    assert r.loop_stats["adaptive_jumps"] == 1
    note = r.messages["master"][0]
    assert note.startswith("t = 0.0089647") and "vehicle.v" in note, note
    assert "accepted at the smallest step" in note


def test_an_energy_residual_across_a_contact_is_accepted_at_the_smallest_step():
    ensure_built()
    system = read_ssd(ROOT / "ssp" / "quarter_car_rack_pinion.ssd")
    r = Master(system, "adaptive", step=1e-3, error_estimate="energy").run(
        0.01, progress=False)
    assert r.time[-1] == pytest.approx(0.01)
    assert r.loop_stats["adaptive_jumps"] == 1
    note = r.messages["master"][0]
    assert note.startswith("t = 0.0054021") and "energy of the bond absorber-vehicle" in note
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
