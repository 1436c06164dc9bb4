"""The implicit coupling across a clutch switch: a step without a fixed point.

A one-way clutch that engages or releases inside a step makes the absorber's force a
discontinuous function of the velocity held over the step, and the implicit equations
(every input at its source's end-of-step value) can have no solution there. The step
used to keep the Newton iterate with the smallest residual: a force on the car that the
absorber did not give (at t = 9 ms on the motion-rectifier quarter car, 763 N where the
absorber gave -21 N), held for the whole step. The steps without a fixed point cover a
fixed stretch of time around each switch, so their number grows as 1/h while each
injects an impulse of order h: the error did not shrink with the step. Measured on
``ssp/quarter_car_mmr.ssd`` over 0.25 s against a fixed 12.5 us Gauss-Seidel run
(errors as in ``test_adaptive_target.py``, relative): E_mech 14.3 %, 13.0 %, 12.5 % and
travel 34.6 %, 34.2 %, 33.0 % at 100, 50 and 25 us (66 such steps at 100 us, 256 at
25 us).

Such a step is now stepped explicitly (Gauss-Seidel, the units rolled back to the start
of the step): a consistent step whose error is that of the explicit scheme, so the run
converges at first order.  Measured: E_mech 4.3e-2, 2.2e-2, travel 4.3e-2, 2.1e-2 at 100
and 50 us. Still about ten times the explicit run's error (E_mech 3.9e-3, travel 1.6e-2 at
100 us): between switches the end-of-step holds are a first-order scheme with a large
error constant on the flywheel's engaged phases (travel at 8 ms, before any switch:
0.483 mm at 100 us, 0.489 mm at 50 us against 0.4947 mm; the explicit run 0.4945 mm).
The shipped rack-pinion (a 0.5 mm backlash gap in front of its 250 kg reflected inertia)
is a switch too: at 100 us the implicit coupling is 1.2 % off in E_mech against the
explicit run's 0.13 % (1.17 % before this change; 31 steps without a fixed point in
0.25 s at 100 us). The README says so: the implicit coupling is for an inertia that is
always engaged, as with rigid gears, where the explicit step fails (last test).

Tolerances: the convergence ratio of a first-order scheme is 2 for halving the step;
1.6 leaves room for the reference's own error (about 1/8 of the 100 us run's) and was
1.0 to 1.1 before.  The README's numbers are checked to 10 %.
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]
T_END = 0.25


def _runs(name, *implicit_steps):
    """The 12.5 us reference, the explicit 0.1 ms run and implicit runs of ``name``."""
    ensure_built()

    def run(step, **options):
        return Master(read_ssd(ROOT / "ssp" / f"{name}.ssd"), "gauss-seidel", step=step,
                      **options).run(T_END, progress=False)

    out = {"ref": run(1.25e-5), "explicit": run(1e-4)}
    out.update({h: run(h, coupling="implicit") for h in implicit_steps})
    return out


@pytest.fixture(scope="module")
def runs():
    return _runs("quarter_car_mmr", 1e-4, 5e-5)


@pytest.fixture(scope="module")
def backlash_runs():
    return _runs("quarter_car_rack_pinion", 1e-4)


def _errors(r, ref):
    """E_mech at the end and the largest travel error, both relative."""
    e0, e1 = ref["absorber.E_mech"][0], ref["absorber.E_mech"][-1]
    e_mech = abs((r["absorber.E_mech"][-1] - r["absorber.E_mech"][0]) / (e1 - e0) - 1.0)
    x = np.interp(ref.time, r.time, r["vehicle.x"])
    travel = float(np.max(np.abs(x - ref["vehicle.x"])) / np.max(np.abs(ref["vehicle.x"])))
    return e_mech, travel


def test_a_step_without_a_fixed_point_is_stepped_explicitly(runs):
    r = runs[1e-4]
    assert r.loop_stats["coupling_unconverged"] > 0
    notes = r.messages["master"]
    assert "no fixed point" in notes[0] and "stepped explicitly" in notes[0], notes[0]


def test_the_implicit_coupling_converges_across_clutch_switches(runs):
    ref = runs["ref"]
    coarse = _errors(runs[1e-4], ref)
    fine = _errors(runs[5e-5], ref)
    for name, c, f in zip(("E_mech", "travel"), coarse, fine):
        assert c / f > 1.6, (name, c, f)


# README, section on reflected inertia, at 0.1 ms: implicit E_mech and travel, then the
# explicit default's. The rectifier; the shipped rack-pinion (a 0.5 mm backlash gap in
# front of its 250 kg reflected inertia).
README = {"runs": (4.3e-2, 4.3e-2, 3.9e-3, 1.6e-2),
          "backlash_runs": (1.2e-2, 4.4e-3, 1.3e-3, 2.6e-3)}


@pytest.mark.parametrize("fixture", sorted(README))
def test_readme_numbers_of_the_implicit_coupling(fixture, request):
    r = request.getfixturevalue(fixture)
    measured = _errors(r[1e-4], r["ref"]) + _errors(r["explicit"], r["ref"])
    assert measured == pytest.approx(README[fixture], rel=0.1)


def test_rigid_gears_need_the_implicit_coupling():
    # README: with rigid gears the shipped rack-pinion's 250 kg reflected inertia sits
    # directly on the wheel (37.5 kg); the explicit step passes its force one step late and
    # the wheel leaves the absorber's travel within 0.7 ms, the implicit step runs.
    from shockfmu.errors import CouplingError

    ensure_built()
    rigid = {"K_b": 0.0, "B": 0.0}

    def system():
        s = read_ssd(ROOT / "ssp" / "quarter_car_rack_pinion.ssd")
        next(c for c in s.components if c.name == "absorber").parameters.update(rigid)
        return s

    with pytest.raises(CouplingError, match=r"t = 0\.0007 s.*outside the travel"):
        Master(system(), "gauss-seidel", step=1e-4).run(0.05, progress=False)
    r = Master(system(), "gauss-seidel", step=1e-4, coupling="implicit").run(0.05,
                                                                             progress=False)
    assert np.max(np.abs(r["vehicle.x"])) < 0.01


def test_the_fallback_step_is_the_chosen_algorithms():
    # --algorithm jacobi --coupling implicit: a step without a fixed point is a Jacobi step.
    ensure_built()
    r = Master(read_ssd(ROOT / "ssp" / "quarter_car_mmr.ssd"), "jacobi", step=1e-4,
               coupling="implicit").run(0.012, progress=False)
    assert r.loop_stats["coupling_unconverged"] > 0
    assert r.messages["master"][0].endswith("stepped explicitly (jacobi)")
