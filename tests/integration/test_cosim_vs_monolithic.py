"""Co-simulation against the same system solved as one ODE (scipy), thesis issue acceptance.

System: SUV rear quarter car on an ISO 8608 class C road at 30 mph, with the ch. 3
retrofit rack-pinion absorber (rigid gears, viscous friction only, coil inductance on)
on a 10 ohm load. The monolithic model is written here from the same physics: the
absorber force ``F = m_eq x'' + n k_t i / eta + k_v v`` with ``L di/dt = n k_e v - R i``,
the quarter car's two masses and tire with lift-off; ``x''`` couples the two masses
through the absorber's reflected inertia, so the accelerations come from a 2x2 solve.
Reference: ``solve_ivp`` (Radau, rtol 1e-6: its energy is within 2e-7 of rtol 1e-7)
with the road evaluated by the same road unit. Tolerances: the issue's 1 % on harvested energy and RMS body acceleration.

Two absorbers:

* with its reflected inertia (``m_eq = 11 kg``: rotor, gearhead and rack at the
  input), coupled with ``coupling="implicit"``. An inertia between body and wheel
  is an acceleration-dependent force; an explicit step passes it on one step late,
  which costs 5.8 % of the harvested energy here (the last test shows it), while the
  implicit step (inputs held at their end-of-step values, Newton with rollback)
  leaves only the first-order hold error: measured +0.004 % energy, +0.33 % RMS
  body acceleration at 1 ms;
* without it (``J_m = J_G = m_rack = 0``), coupled explicitly (Gauss-Seidel, the
  default): +0.45 % energy, +0.02 % RMS body acceleration.
"""


import numpy as np
import pytest
from scipy.integrate import solve_ivp

from quarter_car.quarter_car import G_N, preset
from quarter_car.road import MPH, RoadProfile
from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.physics.registry import PRESETS
from shockfmu.ssp.model import Component, Connection, System

T_END = 6.0
V = 30 * MPH
R_LOAD = 10.0
# Coulomb friction is left out: the monolithic ODE would need an event at every reversal.
WITH_INERTIA = {**PRESETS["retrofit_ch3"], "K_b": 0.0, "B": 0.0, "F_c": 0.0, "F_s": 0.0,
                "f_10": 0.0, "k_v": 150.0}
MASSLESS = {**WITH_INERTIA, "J_m": 0.0, "J_G": 0.0, "m_rack": 0.0}
CASES = {"with_inertia": (WITH_INERTIA, "implicit"), "massless": (MASSLESS, "explicit")}
ROAD = {"kind": 1, "V": V, "road_class": 2, "seed": 3}
CAR = preset("suv_suburban_rear")


def monolithic(ABS):
    core = RackPinionAbsorber(**ABS)
    p = core.p
    n, eta = core.n, p["eta"]
    m_eq = core.m1 + p["m_rack"]
    R = p["R_internal"] + R_LOAD
    m_s, m_u, k_s, k_t = CAR["m_s"], CAR["m_u"], CAR["k_s"], CAR["k_t"]
    c_t = CAR.get("c_t", 0.0)
    W = (m_s + m_u) * G_N
    road = RoadProfile(**ROAD)
    M = np.array([[m_s + m_eq, -m_eq], [-m_eq, m_u + m_eq]])
    Minv = np.linalg.inv(M)

    def rhs(t, y):
        z_s, z_u, dz_s, dz_u, i, E = y
        z_r, dz_r = road.motion(t) if hasattr(road, "motion") else _road_at(road, t)
        x, v = z_s - z_u, dz_s - dz_u
        T = max(-W, k_t * (z_r - z_u) + c_t * (dz_r - dz_u))
        F0 = n * p["k_t"] * i / eta + p["k_v"] * v  # absorber force without inertia
        # m_s a_s = -k_s x - F, m_u a_u = k_s x + F + T, F = F0 + m_eq (a_s - a_u)
        rhs_ = np.array([-k_s * x - F0, k_s * x + F0 + T])
        a_s, a_u = Minv @ rhs_
        di = (n * p["k_e"] * v - R * i) / p["L"]
        return [dz_s, dz_u, a_s, a_u, di, R_LOAD * i * i]

    t_eval = np.arange(0.0, T_END + 1e-9, 1e-3)
    sol = solve_ivp(rhs, (0.0, T_END), [0.0] * 6, method="Radau", t_eval=t_eval, rtol=1e-6,
                    atol=1e-9, max_step=5e-3)
    assert sol.success, sol.message
    a = np.array([rhs(t, y)[2] for t, y in zip(sol.t, sol.y.T)])
    return {"E": sol.y[5, -1], "a_rms": float(np.sqrt(np.mean(a ** 2)))}


def _road_at(road, t):
    road.t = t
    road.evaluate()
    return road.outputs[road.OUT.z_r], road.outputs[road.OUT.dz_r]


def cosim(ABS, coupling, step=1e-3):
    f = ensure_built(["quarter_car", "rack_pinion", "road_profile"])
    system = System("qc_rack_pinion", [
        Component("road", str(f["road_profile"]), parameters=dict(ROAD)),
        Component("car", str(f["quarter_car"]), parameters=dict(CAR)),
        Component("absorber", str(f["rack_pinion"]), parameters={**ABS, "R_load": R_LOAD}),
    ], [
        Connection("road", "z_r", "car", "z_r"), Connection("road", "dz_r", "car", "dz_r"),
        Connection("car", "x", "absorber", "x"), Connection("car", "v", "absorber", "v"),
        Connection("absorber", "F", "car", "F"),
    ])
    r = Master(system, "gauss-seidel", step=step, coupling=coupling).run(T_END, progress=False)
    a = np.asarray(r["car.a_s"])
    return {"E": float(np.asarray(r["absorber.E_harvested"])[-1]),
            "a_rms": float(np.sqrt(np.mean(a ** 2)))}


_RUNS = {}


def run(case, coupling=None):
    """Monolithic or co-simulated result of a case, computed once per module."""
    key = (case, coupling)
    if key not in _RUNS:
        absorber = CASES[case][0]
        _RUNS[key] = monolithic(absorber) if coupling is None else cosim(absorber, coupling)
    return _RUNS[key]


@pytest.fixture(scope="module", params=list(CASES))
def both(request):
    return run(request.param), run(request.param, CASES[request.param][1])


def test_harvested_energy_within_1_percent(both):
    mono, co = both
    assert mono["E"] > 0
    assert co["E"] == pytest.approx(mono["E"], rel=0.01)


def test_sprung_acceleration_rms_within_1_percent(both):
    mono, co = both
    assert co["a_rms"] == pytest.approx(mono["a_rms"], rel=0.01)


def test_reflected_inertia_needs_the_implicit_step():
    """Explicitly coupled, the inertia force lags a step: the energy error is far larger."""
    mono = run("with_inertia")
    explicit = run("with_inertia", "explicit")
    implicit = run("with_inertia", "implicit")
    err_e = abs(explicit["E"] / mono["E"] - 1.0)
    err_i = abs(implicit["E"] / mono["E"] - 1.0)
    assert err_e > 0.03  # measured 5.8 %; implicit 0.004 %
    assert err_i < 0.01 and err_e > 20 * err_i
