"""A source's consumers get its values at the start of the step, also under Gauss-Seidel.

The quarter car propagates the road over a step as ``z_r + dz_r tau`` from the
value at the start of the step (``quarter_car.quarter_car``, "Integration"),
which is the FMI 2.0 meaning of an input set before ``fmi2DoStep(t_k, h)``.
A Gauss-Seidel order that stepped the road first handed the car the road at
``t_k + h`` instead, so the car ran one step ahead of the road: an error of
``h dz_r`` in the road height, first order in ``h`` against the car's own
second-order error for a smooth road.

Measured on the shipped ``quarter_car_viscous`` system (ISO class C road,
0.25 s, travel error against a 6.25 us run, largest over the run): 4.8e-3 at
0.1 ms with the road stepped first, 1.2e-3 with the road stepped last.

The same holds whatever the scheme holds an input at. The car declares its
``dz_r`` the derivative of its ``z_r`` (FMI's ``derivative`` attribute), and the
master then holds ``z_r`` at the road's value at the start of the step and
``dz_r`` at its mean over the step (``shockfmu.cosim.plan``, "Ramped inputs").
Before, the car got the road's mean over the step with extrapolated inputs
(half a step ahead), its value at the end of the step under the implicit
coupling and under the adaptive scheme, which steps sources first (a whole
step ahead): first order, travel errors 1.7e-2, 8.6e-3, 4.3e-3 at 1, 0.5 and
0.25 ms with ``extrapolation`` 1 or 2 (Jacobi too) and under the adaptive
scheme held at one step, 3.4e-2, 1.7e-2, 8.6e-3 under the implicit coupling.
Now all are second order: 8.2e-5, 2.1e-5, 5.1e-6 (the adaptive scheme's
accepted halves: 2.1e-5, 5.1e-6, 1.3e-6).

The truth here is the linear quarter car's own exact solution under a sine road
without an absorber: a matrix exponential of the augmented system (road as two
extra states, a harmonic oscillator), written here and sharing no code with the
vehicle unit.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from shockfmu.cosim.master import Master
from shockfmu.fmu.build import default_fmu_dir, ensure_built
from shockfmu.ssp.model import Component, Connection, System

M_S, M_U, K_S, C_S, K_T = 250.0, 37.5, 15825.0, 1000.0, 163250.0
A, F_HZ = 0.01, 5.0  # sine road: 10 mm at 5 Hz (kind 2, z_r = A sin(2 pi f t))
T_END = 0.2


@pytest.fixture(scope="module")
def fmus():
    ensure_built()
    return Path(default_fmu_dir())


def _system(fmus):
    road = Component("road", str(fmus / "road_profile.fmu"), parameters={
        "kind": 2, "sine_amplitude": A, "sine_frequency": F_HZ})
    car = Component("car", str(fmus / "quarter_car.fmu"), parameters={
        "m_s": M_S, "m_u": M_U, "k_s": K_S, "c_s": C_S, "k_t": K_T, "c_t": 0.0})
    return System("road_car", [car, road], [
        Connection("road", "z_r", "car", "z_r"), Connection("road", "dz_r", "car", "dz_r")])


def _exact(t):
    """Travel ``x = z_s - z_u`` of the linear quarter car from rest under the sine road."""
    w = 2 * np.pi * F_HZ
    # y = [z_s, z_u, dz_s, dz_u, r, dr/w]; road: r'' = -w^2 r with r(0) = 0, r'(0) = A w.
    M = np.zeros((6, 6))
    M[0, 2] = M[1, 3] = 1.0
    M[2, :4] = [-K_S / M_S, K_S / M_S, -C_S / M_S, C_S / M_S]
    M[3, :5] = [K_S / M_U, -(K_S + K_T) / M_U, C_S / M_U, -C_S / M_U, K_T / M_U]
    M[4, 5], M[5, 4] = w, -w
    y0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, A])
    return np.array([(expm(M * ti) @ y0)[:2] @ [1.0, -1.0] for ti in t])


def _travel_error(r):
    x = r["car.x"]
    return np.max(np.abs(x - _exact(r.time))) / np.max(np.abs(x))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_road_fed_car_is_second_order(fmus, algorithm):
    errors = []
    for h in (1e-3, 5e-4):
        r = Master(_system(fmus), algorithm, step=h).run(T_END, progress=False)
        errors.append(_travel_error(r))
    # The car's own flow is exact for a linear road over a step, so the error is that of
    # the road's linear extrapolation, second order: the ratio is 4 for halved steps
    # (3.5: the largest error moves a little between the two runs). Measured: 1.6e-4 and
    # 4.1e-5 under both algorithms; with the road one step ahead (Gauss-Seidel stepping
    # it first) 3.4e-2 and 1.7e-2, ratio 2.0.
    assert errors[0] / errors[1] > 3.5, errors
    assert errors[0] < 1e-3, errors


def test_sources_step_last_in_the_gauss_seidel_order(fmus):
    r = Master(_system(fmus), "gauss-seidel", step=1e-3).run(0.01, progress=False)
    assert r.order == ["car", "road"]


SCHEMES = {
    "gauss-seidel-extrapolation-1": dict(algorithm="gauss-seidel", extrapolation=1),
    "gauss-seidel-extrapolation-2": dict(algorithm="gauss-seidel", extrapolation=2),
    "jacobi-extrapolation-1": dict(algorithm="jacobi", extrapolation=1),
    "implicit": dict(algorithm="gauss-seidel", coupling="implicit"),
    # Every step accepted and held at h: Gauss-Seidel over h/2 with the road stepped first.
    "adaptive-held-step": dict(algorithm="adaptive", tol=1e9),
}


@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_road_is_held_at_its_start_in_every_scheme(fmus, scheme):
    options = SCHEMES[scheme]
    errors = []
    for h in (1e-3, 5e-4):
        held = dict(min_step=h, max_step=h) if options["algorithm"] == "adaptive" else {}
        r = Master(_system(fmus), step=h, **options, **held).run(T_END, progress=False)
        errors.append(_travel_error(r))
    # As above: second order (ratio 4.0 measured for every scheme; first order, ratio 2.0,
    # and 1.7e-2 or 3.4e-2 at 1 ms while the road was held at its mean or its end value).
    assert errors[0] / errors[1] > 3.5, errors
    assert errors[0] < 1e-3, errors


def test_ramped_pair_is_compiled_from_the_derivative_attribute(fmus):
    from shockfmu.cosim.graph import DependencyGraph
    from shockfmu.cosim.plan import RAMPED, RATE

    graph = DependencyGraph(_system(fmus))
    assert graph.interfaces["car"].rates == {"dz_r": "z_r"}
    assert graph.interfaces["road"].rates == {}
    m = Master(_system(fmus), "adaptive", step=1e-3)
    m.run(2e-3, progress=False)
    car = m._plan.by_name["car"]
    assert {car.in_names[c.i]: c.ramp for c in car.conns} == {"z_r": RAMPED, "dz_r": RATE}
    assert len(car.ramp_earlier) == 2  # the adaptive scheme steps the road first
