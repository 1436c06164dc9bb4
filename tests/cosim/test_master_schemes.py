"""The master's parts: the C kernel's batches against the general step, the controller, the pool.

The fixed-step runs with zero-order hold and no algebraic loop take their
steps in the C kernel's batches (``shockfmu.cosim.schemes.kernel``: one
ordered pass of feed-through refreshes instead of the repeated sweep, no
``ft_earlier`` refresh, the FMI calls made from C). Here the kernel and the
general ``ExplicitStepper.step`` in Python run the shipped quarter cars and
the results must agree to rounding (1e-12 of each signal's range: the two
paths make the same FMI calls with the same values, a refresh skipped by the
kernel is one whose inputs did not change; the ledger's batch sums add the
same terms in the same order).
"""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim.fmi import FMUPool
from shockfmu.cosim.master import Master
from shockfmu.cosim.newton import FIXED_POINT_MAX_ITER
from shockfmu.cosim.master import PROGRESS_EVERY
from shockfmu.cosim.schemes import adaptive, kernel
from shockfmu.cosim.schemes.explicit import ExplicitStepper
from shockfmu.fmu.build import ensure_built
from shockfmu.fmu.hosts import find_c_compiler
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def run(ssd, algorithm, **kw):
    return Master(read_ssd(ROOT / "ssp" / ssd), algorithm, **kw).run(0.02, progress=False)


@pytest.mark.parametrize("ssd", ["quarter_car_mmr.ssd", "quarter_car_semiactive.ssd"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_kernel_agrees_with_the_general_step(ssd, algorithm, monkeypatch):
    fast = run(ssd, algorithm)
    monkeypatch.setattr(ExplicitStepper, "batch", lambda self, capacity: None)
    general = run(ssd, algorithm)
    assert fast.accepted_steps == general.accepted_steps > 100
    for name, a in fast.values.items():
        b = general[name]
        span = max(float(np.ptp(b)), float(np.max(np.abs(b))), 1e-300)
        assert np.max(np.abs(a - b)) <= 1e-12 * span, name
    assert fast.ledger.as_dict()["total"]["E_coupling"] == pytest.approx(
        general.ledger.as_dict()["total"]["E_coupling"], rel=1e-12)


@pytest.mark.skipif(find_c_compiler() is None, reason="the kernel needs a C compiler")
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_default_fixed_step_runs_in_the_kernel(algorithm, monkeypatch):
    batches = []
    original = kernel.KernelSteps.run

    def counted(self, *args):
        batches.append(original(self, *args))
        return batches[-1]

    monkeypatch.setattr(kernel.KernelSteps, "run", counted)
    r = run("quarter_car_mmr.ssd", algorithm)
    # 800 steps of 25 us: three full batches and the rest, every step in the kernel.
    assert r.accepted_steps == sum(batches) == 800
    assert batches == [PROGRESS_EVERY] * 3 + [800 - 3 * PROGRESS_EVERY]


def test_step_controller_limits():
    k = 0.5
    assert adaptive.step_factor(1.0, 1.0, k) == pytest.approx(adaptive.SAFETY)
    assert adaptive.step_factor(0.0, 1.0, k) == adaptive.MAX_GROWTH
    assert adaptive.step_factor(1.0, 1e-12, k) == adaptive.MIN_SHRINK
    # A rejected step always shrinks, a failed one by the fixed factor.
    assert adaptive.reject_factor(1.0 + 1e-9, k, False, safety=1.0) == adaptive.MAX_AFTER_REJECT
    assert adaptive.reject_factor(1e6, k, False) == adaptive.MIN_SHRINK
    assert adaptive.reject_factor(float("inf"), k, True) == adaptive.FAILURE_SHRINK


def test_loop_docstring_states_the_fixed_point_limit():
    assert f"FIXED_POINT_MAX_ITER` = {FIXED_POINT_MAX_ITER}" in Master.__doc__


def test_a_pool_given_to_the_master_is_used_and_closed():
    made = []

    class CountingPool(FMUPool):
        def instantiate(self, interface):
            made.append(interface.name)
            return super().instantiate(interface)

    pool = CountingPool()
    r = run("quarter_car_viscous.ssd", "gauss-seidel", pool=pool)
    assert r.accepted_steps > 0
    assert sorted(made) == sorted(r.order)
    assert pool.all_freed
