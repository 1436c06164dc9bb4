"""Coupling algorithms against analytic solutions: orders, loops, adaptive stepping."""

import math
import shutil
import zipfile

import numpy as np
import pytest

from unit_fmus import build_test_fmus

from shockfmu.cosim import Master
from shockfmu.errors import CouplingError
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component, Connection, System

C_VISCOUS = 5000.0  # viscous.fmu default c_rebound = c_jounce [N s/m] (physics/viscous.py)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    paths = build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")
    paths["viscous"] = ensure_built(["viscous"])["viscous"]
    return paths


def oscillator(fmus):
    """x' = y, y' = -x as two integrator units: x = cos t, y = -sin t."""
    f = str(fmus["integrator"])
    return System("oscillator", [
        Component("A", f, parameters={"y0": 1.0, "gain": 1.0}),
        Component("B", f, parameters={"y0": 0.0, "gain": -1.0}),
    ], [Connection("B", "y", "A", "u"), Connection("A", "y", "B", "u")])


def oscillator_error(fmus, algorithm, p, h, T=2.0):
    master = Master(oscillator(fmus), algorithm=algorithm, step=h, extrapolation=p)
    r = master.run(T, progress=False)
    return math.hypot(r["A.y"][-1] - math.cos(T), r["B.y"][-1] + math.sin(T))


# Holding the step mean of the order-p extrapolation makes each integrator see
# the integral of its input to O(h^(p+2)) per step, so the global error is
# O(h^(p+1)) (the Adams-Bashforth/Adams-Moulton orders).
@pytest.mark.parametrize("algorithm,p,order", [
    ("jacobi", 0, 1), ("jacobi", 1, 2), ("jacobi", 2, 3),
    ("gauss-seidel", 0, 1), ("gauss-seidel", 2, 3),
], ids=lambda v: str(v))
def test_extrapolation_order_gives_the_convergence_order(fmus, algorithm, p, order):
    errors = [oscillator_error(fmus, algorithm, p, h) for h in (0.02, 0.01, 0.005)]
    observed = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert observed == pytest.approx([order, order], abs=0.15), errors


def loop_system(fmus, tau):
    return System("loop", [
        Component("absorber", str(fmus["viscous"])),
        Component("mass", str(fmus["compliant_mass"]), parameters={"x0": 0.05, "tau": tau}),
    ], [
        Connection("mass", "x", "absorber", "x"),
        Connection("mass", "v", "absorber", "v"),
        Connection("absorber", "F", "mass", "F"),
    ])


@pytest.mark.parametrize("algorithm,tau,newton", [
    ("gauss-seidel", 0.2, True), ("gauss-seidel", 5e-5, False), ("jacobi", 0.2, True),
], ids=["gs-gain-4-newton", "gs-gain-0.001-fixed-point", "jacobi-gain-4-newton"])
def test_algebraic_loop_is_solved_at_every_point(fmus, algorithm, tau, newton):
    # Loop: F = c v and v = v_s - tau F / m, loop gain c tau / m (m = 250 kg):
    # 4 makes fixed-point iteration diverge (Newton needed), 0.001 contracts
    # fast enough that fixed-point iteration is cheaper than Newton.
    r = Master(loop_system(fmus, tau), algorithm=algorithm, step=1e-3).run(0.3, progress=False)
    assert len(r.loops) == 1
    F, v = r["absorber.F"], r["mass.v"]
    assert np.max(np.abs(F - C_VISCOUS * v)) <= 1e-6 * np.max(np.abs(F))
    assert (r.loop_stats["newton_iterations"] > 0) == newton
    assert r.loop_stats["solves"] >= r.accepted_steps


def test_loop_without_solution_names_its_units(fmus):
    # sq.y = u^2 + 1 feeds g.y = u back into sq: u = u^2 + 1 has no real root.
    system = System("no root", [
        Component("sq", str(fmus["square"]), parameters={"b": 1.0}),
        Component("g", str(fmus["gain"])),
    ], [Connection("sq", "y", "g", "u"), Connection("g", "y", "sq", "u")])
    master = Master(system, step=0.01)
    with pytest.raises(CouplingError, match=r"did not converge at t = 0 s") as info:
        master.run(0.1, progress=False)
    assert "'sq'" in str(info.value) and "'g'" in str(info.value)
    assert all(i.phase == "freed" for i in master.instances.values())


def event_system(fmus):
    """Mass on a spring + viscous absorber; a 1 kN force step at t = 0.5 s."""
    return System("step event", [
        Component("absorber", str(fmus["viscous"]),
                  parameters={"c_rebound": 2000.0, "c_jounce": 2000.0}),
        Component("mass", str(fmus["mass_spring"])),
        Component("force", str(fmus["step_source"]),
                  parameters={"t_event": 0.5, "amplitude": 1000.0}),
    ], [
        Connection("mass", "x", "absorber", "x"),
        Connection("mass", "v", "absorber", "v"),
        Connection("absorber", "F", "mass", "F"),
        Connection("force", "y", "mass", "F_ext"),
    ])


@pytest.fixture(scope="module")
def event_reference(fmus):
    # Fixed-step Gauss-Seidel (first order) at h = 0.1 ms: it differs from a
    # 10 us run by < 1e-4 of the amplitude, far below the tolerances tested.
    return Master(event_system(fmus), step=1e-4).run(1.5, progress=False)


@pytest.mark.parametrize("tol", [1e-2, 1e-3], ids=lambda t: f"tol={t:g}")
def test_adaptive_rejects_steps_at_the_event_and_meets_tolerance(fmus, event_reference, tol):
    r = Master(event_system(fmus), algorithm="adaptive", step=1e-3, tol=tol).run(
        1.5, progress=False)
    ref = event_reference
    x = np.interp(ref.time, r.time, r["mass.x"])
    amplitude = np.max(np.abs(ref["mass.x"]))
    assert r.rejected_steps > 0
    assert r.accepted_steps < 0.05 * len(ref.time)
    # The step shrinks around the event and grows away from it.
    h_event = r.step_sizes[np.searchsorted(r.time, 0.5) - 1]
    assert h_event < 0.1 * r.step_sizes.max()
    # First-order coupling: the error follows sqrt(tol) (measured 1.2 % at
    # 1e-2, 0.4 % at 1e-3 of the amplitude); 0.3 sqrt(tol) leaves a margin.
    assert np.max(np.abs(x - ref["mass.x"])) < 0.3 * math.sqrt(tol) * amplitude


def test_adaptive_energy_estimate_bounds_the_interface_residual(fmus):
    loose = Master(event_system(fmus), algorithm="adaptive", step=1e-3, tol=1e-2,
                   error_estimate="doubling").run(1.5, progress=False)
    tight = Master(event_system(fmus), algorithm="adaptive", step=1e-3, tol=1e-2,
                   error_estimate="both", energy_atol=1e-4).run(1.5, progress=False)
    res_loose = loose.ledger.entries[0].interface_residual_abs
    res_tight = tight.ledger.entries[0].interface_residual_abs
    assert res_tight < 0.5 * res_loose
    assert tight.accepted_steps > loose.accepted_steps


def without_state(fmu, path):
    """Copy of ``fmu`` at ``path`` that declares canGetAndSetFMUstate="false"."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(path, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                data = data.replace(b'canGetAndSetFMUstate="true"',
                                    b'canGetAndSetFMUstate="false"')
            dst.writestr(info, data)
    return path


def test_adaptive_refuses_units_that_cannot_roll_back(fmus, tmp_path):
    system = event_system(fmus)
    system.component("mass").source = str(without_state(fmus["mass_spring"],
                                                        tmp_path / "no_state.fmu"))
    with pytest.raises(CouplingError, match=r"canGetAndSetFMUstate is false for 'mass'"):
        Master(system, algorithm="adaptive").run(0.1, progress=False)
    shutil.rmtree(tmp_path, ignore_errors=True)


# ------------------------------------------------------------------ implicit coupling
def test_implicit_coupling_is_backward_euler_on_the_oscillator(fmus):
    # Each integrator steps y1 = y0 + h u with u held; the implicit step holds every
    # input at its end-of-step value, so the pair is exactly backward Euler:
    # z_{k+1} = (I - h A)^-1 z_k with A = [[0, 1], [-1, 0]] (to the Newton tolerance).
    h, n = 0.01, 200
    r = Master(oscillator(fmus), step=h, coupling="implicit").run(n * h, progress=False)
    step = np.linalg.inv(np.eye(2) - h * np.array([[0.0, 1.0], [-1.0, 0.0]]))
    z = np.linalg.matrix_power(step, n) @ np.array([1.0, 0.0])
    assert r["A.y"][-1] == pytest.approx(z[0], abs=1e-9)
    assert r["B.y"][-1] == pytest.approx(z[1], abs=1e-9)
    stats = r.loop_stats
    assert stats["coupling_unconverged"] == 0
    # Linear units: once the Jacobian is known, one Newton step per macro step.
    assert stats["coupling_jacobians"] == 1
    assert stats["coupling_iterations"] == n


def test_implicit_coupling_refuses_units_that_cannot_roll_back(fmus, tmp_path):
    system = oscillator(fmus)
    system.component("B").source = str(without_state(fmus["integrator"],
                                                     tmp_path / "no_state.fmu"))
    with pytest.raises(CouplingError, match=r"coupling 'implicit'.*false for 'B'"):
        Master(system, coupling="implicit").run(0.1, progress=False)


@pytest.mark.parametrize("kwargs,match", [
    ({"coupling": "iterated"}, r"coupling = 'iterated'"),
    ({"coupling": "implicit", "algorithm": "adaptive"}, r"adaptive"),
    ({"coupling": "implicit", "extrapolation": 2}, r"extrapolation = 2"),
])
def test_implicit_coupling_bad_options(fmus, kwargs, match):
    from shockfmu.errors import ParameterError

    with pytest.raises(ParameterError, match=match):
        Master(oscillator(fmus), **kwargs)


def test_gauss_seidel_uses_the_new_values_and_beats_jacobi(fmus):
    # On x' = y, y' = -x at h = 0.01 (order-0 hold), Gauss-Seidel hands B the value A
    # just computed, Jacobi the start-of-step one. Measured errors at T = 2 s:
    # Gauss-Seidel 0.00454, Jacobi 0.01005 (symplectic Euler against explicit Euler,
    # whose first-order error constants differ by about 2). A Gauss-Seidel that read a
    # start-of-step snapshot would give Jacobi's error.
    gs = oscillator_error(fmus, "gauss-seidel", 0, 0.01)
    jac = oscillator_error(fmus, "jacobi", 0, 0.01)
    assert gs < 0.6 * jac, (gs, jac)
    assert jac == pytest.approx(0.01005, rel=0.02)
