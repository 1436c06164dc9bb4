"""Issue 10 item 4's target: the adaptive run of each shipped vehicle system reaches the
accuracy of the fixed 0.1 ms run with fewer steps than it.

Checked on short runs (0.25 s; the full car 0.1 s) against a fixed 12.5 us run.
The reference is good enough to rank the two: the coupling error is first order,
so the reference's own error is about 1/8 of the 0.1 ms run's; measured against
a 6.25 us run over 0.25 s it is at most 6.9e-4 in E_mech and 2.3e-3 in travel
(ball screw), against 8.2e-3 and 2.6e-2 for the 0.1 ms run.

Errors compared, relative: E_mech and E_harvested of every absorber at the end
(the energy totals), and the largest travel error over the run against the
largest travel. Reported too (not compared): the largest E_mech error over the
run against the final E_mech; the error of the cumulative work oscillates through
zero, so its end value alone can flatter a run. "Fewer steps": accepted steps, as the
target says; each accepted adaptive step costs three macro steps (one of H and two of
H/2), reported in the failure messages too.

Measured (default options, tol 1e-3): no shipped vehicle system holds it; each is a strict
expected failure with its numbers, so the test fails as soon as one of them holds. What
limits it, and what was tried, with the numbers of every probe: ``docs/adaptive-target.md``
(until 2026-12-25 the log was this docstring).
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]
X_SIGNALS = ("vehicle.x", "car.x_fl")
TARGET = ("E_mech", "E_harvested", "x")
"""The errors the target compares; ``E_mech_sup`` is only reported."""


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(name, algorithm, step, stop_time, **options):
    return Master(read_ssd(ROOT / "ssp" / f"{name}.ssd"), algorithm, step=step,
                  **options).run(stop_time, progress=False)


def _errors(r, ref):
    """Target errors (``E_mech``, ``E_harvested`` at the end, travel ``x``) and ``E_mech_sup``."""
    out = {"E_mech": 0.0, "E_harvested": 0.0, "E_mech_sup": 0.0}
    for k in ref.values:
        kind = k.rsplit(".", 1)[-1]
        if kind not in ("E_mech", "E_harvested"):
            continue
        total = ref[k][-1] - ref[k][0]
        if total == 0.0:  # a passive damper harvests nothing
            continue
        out[kind] = max(out[kind], abs((r[k][-1] - r[k][0]) / total - 1.0))
        if kind == "E_mech":
            e = np.interp(ref.time, r.time, r[k] - r[k][0])
            sup = float(np.max(np.abs(e - (ref[k] - ref[k][0]))) / abs(total))
            out["E_mech_sup"] = max(out["E_mech_sup"], sup)
    name = next(k for k in X_SIGNALS if k in ref.values)
    x = np.interp(ref.time, r.time, r[name])
    out["x"] = float(np.max(np.abs(x - ref[name])) / np.max(np.abs(ref[name])))
    return out


def _measure(name, stop_time, options):
    ref = _run(name, "gauss-seidel", 1.25e-5, stop_time)
    fixed = _run(name, "gauss-seidel", 1e-4, stop_time)
    adaptive = _run(name, "adaptive", 1e-3, stop_time, **options)
    return _errors(fixed, ref), _errors(adaptive, ref), fixed, adaptive


def _xfail(why):
    return pytest.mark.xfail(strict=True, reason=why)


CASES = [  # measured errors: adaptive (tol 1e-3) against fixed 0.1 ms
    pytest.param("quarter_car_ball_screw_mmr", 0.25, {}, id="ball_screw_mmr", marks=_xfail(
        "E_harvested 2.05e-2 against 8.7e-3, travel 2.1e-2 against 1.6e-2 (E_mech 2.5e-3 "
        "against 7.7e-3), 652 accepted steps against 2500")),
    pytest.param("quarter_car_mmr", 0.25, {}, id="mmr", marks=_xfail(
        "E_harvested 1.95e-2 against 5.1e-3 (E_mech 1.5e-3 against 3.9e-3, travel 1.1e-2 "
        "against 1.6e-2), 630 accepted steps against 2500")),
    pytest.param("quarter_car_rack_pinion", 0.25, {}, id="rack_pinion", marks=_xfail(
        "E_mech 8.1e-3 against 1.3e-3, E_harvested 2.1e-3 against 7.0e-4, travel 1.2e-2 "
        "against 2.6e-3, 541 accepted steps against 2500")),
    pytest.param("quarter_car_semiactive", 0.25, {}, id="semiactive", marks=_xfail(
        "travel 3.1e-2 against 1.3e-2, E_harvested 1.24e-3 against 1.12e-3 (E_mech 1.2e-4 "
        "against 4.4e-3), 636 accepted steps against 2500")),
    pytest.param("quarter_car_viscous", 0.25, {}, id="viscous", marks=_xfail(
        "E_mech 1.5e-3 against 8.0e-4, travel 7.7e-3 against 1.2e-3, 461 accepted steps "
        "against 2500")),
    pytest.param("full_car_mmr", 0.1, {}, id="full_car_mmr", marks=_xfail(
        "E_harvested 1.1e-2 against 5.6e-3 (E_mech 4.1e-3 against 5.9e-3, travel 5.4e-3 "
        "against 8.0e-3), 483 accepted steps against 1000")),
    # Measured: E_mech 2.5e-4 against 8.0e-4, travel 5.0e-4 against 1.2e-3, 298 accepted
    # steps against 2500 (with the road a step ahead it missed).
    pytest.param("quarter_car_viscous", 0.25, {"extrapolation": 2, "tol": 1e-4},
                 id="viscous_extrapolated"),
]


@pytest.mark.parametrize("name, stop_time, options", CASES)
def test_adaptive_reaches_fixed_accuracy_with_fewer_steps(name, stop_time, options):
    fixed, adaptive, rf, ra = _measure(name, stop_time, options)
    text = (f"fixed 0.1 ms {fixed}, {rf.accepted_steps} steps; adaptive {adaptive}, "
            f"{ra.accepted_steps} accepted / {ra.rejected_steps} rejected "
            f"({3 * (ra.accepted_steps + ra.rejected_steps)} macro steps)")
    assert ra.accepted_steps < rf.accepted_steps, text
    for k in TARGET:
        assert adaptive[k] <= fixed[k], f"{k}: {text}"
