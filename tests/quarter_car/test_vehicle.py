"""Vehicle units against analytic solutions: free vibration, sine road, lift-off, damper power."""

import json
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from quarter_car.full_car import CORNERS, FullCar
from quarter_car.quarter_car import G_N, OUT, PRESETS, QuarterCar, preset
from quarter_car.road import KINDS, N0, RoadProfile, iso_gd0
from shockfmu.errors import ParameterError

H = 1e-3  # communication step [s]
RTOL = 1e-9  # exact integration: agreement to rounding


def matrices(p):
    """Mass, damping and stiffness matrices of the quarter car in contact, q = (z_s, z_u)."""
    M = np.diag([p["m_s"], p["m_u"]])
    C = np.array([[p["c_s"], -p["c_s"]], [-p["c_s"], p["c_s"] + p["c_t"]]])
    K = np.array([[p["k_s"], -p["k_s"]], [-p["k_s"], p["k_s"] + p["k_t"]]])
    return M, C, K


def run(car, road, n, h=H, damper=0.0, record=lambda car: list(car.outputs)):
    """Step ``car`` on ``road`` for ``n`` steps, ``F = damper * v`` held per step."""
    out = []
    for k in range(n):
        t = k * h
        car.inputs[car.IN.z_r], car.inputs[car.IN.dz_r] = road.at(t)
        car.inputs[car.IN.F] = damper * car.outputs[car.OUT.v]
        assert car.step(t, h) is None
        out.append(record(car))
    return np.array(out)


# --- free vibration -----------------------------------------------------------------

def test_undamped_free_vibration_matches_the_modal_solution():
    """Golden car, no damping, released from z_s = 5 mm: two cosines at the eigenfrequencies.

    ``omega^2`` are the roots of ``omega^4 - b omega^2 + c = 0`` with
    ``b = k_s/m_s + (k_s + k_t)/m_u`` and ``c = k_s k_t / (m_s m_u)``; each
    mode ``(1, r_j)`` has ``r_j = (k_s - m_s omega_j^2) / k_s``.
    """
    p = preset("golden_car", z_s0=0.005)
    car = QuarterCar(**p)
    m_s, m_u, k_s, k_t = p["m_s"], p["m_u"], p["k_s"], p["k_t"]
    b = k_s / m_s + (k_s + k_t) / m_u
    c = k_s * k_t / (m_s * m_u)
    w2 = np.array([(b - math.sqrt(b * b - 4 * c)) / 2, (b + math.sqrt(b * b - 4 * c)) / 2])
    r = (k_s - m_s * w2) / k_s  # z_u / z_s of each mode
    # z_s0 = a1 + a2, z_u0 = a1 r1 + a2 r2 = 0
    a2 = -0.005 * r[0] / (r[1] - r[0])
    a1 = 0.005 - a2
    n = 2000
    t = H * np.arange(1, n + 1)
    z_s = a1 * np.cos(np.sqrt(w2[0]) * t) + a2 * np.cos(np.sqrt(w2[1]) * t)
    z_u = a1 * r[0] * np.cos(np.sqrt(w2[0]) * t) + a2 * r[1] * np.cos(np.sqrt(w2[1]) * t)
    out = run(car, RoadProfile(kind=KINDS["flat"]), n)
    # the golden car's body and wheel-hop frequencies
    assert np.sqrt(w2) / (2 * math.pi) == pytest.approx([1.208, 11.005], abs=0.001)
    assert np.abs(out[:, OUT.z_s] - z_s).max() <= RTOL * 0.005
    assert np.abs(out[:, OUT.z_u] - z_u).max() <= RTOL * 0.005
    assert np.array_equal(out[:, OUT.x], out[:, OUT.travel])  # travel is x
    assert car.switches == 0


def test_damped_free_vibration_matches_the_matrix_exponential():
    p = preset("golden_car_passive", c_t=100.0, z_s0=-0.01, z_u0=0.002)
    M, C, K = matrices(p)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    y0 = np.array([-0.01, 0.002, 0.0, 0.0])
    car = QuarterCar(**p)
    out = run(car, RoadProfile(kind=KINDS["flat"]), 1500)
    for k in (0, 99, 777, 1499):
        ref = scipy.linalg.expm(A * H * (k + 1)) @ y0
        assert out[k, OUT.z_s] == pytest.approx(ref[0], rel=RTOL, abs=RTOL * 0.01)
        assert out[k, OUT.z_u] == pytest.approx(ref[1], rel=RTOL, abs=RTOL * 0.01)
        assert out[k, OUT.v] == pytest.approx(ref[2] - ref[3], rel=RTOL, abs=RTOL * 0.1)


# --- sine road ------------------------------------------------------------------------

@pytest.mark.parametrize("f", [0.5, 1.2, 3.0, 11.0], ids=lambda f: f"f={f:g}Hz")
def test_sine_road_frequency_response(f):
    """Steady-state x / z_r equals ``H(j w)`` of ``(K - w^2 M + j w C) q = (0, k_t + j w c_t) z_r``.

    The road is extrapolated linearly inside a step, so its error is
    ``z'' tau^2 / 2``: the response is second order in ``w h``; the bound
    ``(w h)^2 / 2`` is about twice the error seen (1.3e-3 at 10 Hz).
    """
    p = preset("golden_car_passive", c_t=50.0)
    M, C, K = matrices(p)
    w = 2 * math.pi * f
    q = np.linalg.solve(K - w * w * M + 1j * w * C, np.array([0.0, p["k_t"] + 1j * w * p["c_t"]]))
    Hx = q[0] - q[1]
    A = 0.005
    road = RoadProfile(kind=KINDS["sine"], sine_amplitude=A, sine_frequency=f)
    car = QuarterCar(**p)
    n_transient = 8000  # 8 s: slowest mode decays as exp(-3.0 t) (zeta 0.38 at 1.19 Hz)
    n_fit = int(round(max(2.0, 2.0 / f) / H))
    out = run(car, road, n_transient + n_fit)[n_transient:, 0]
    t = H * np.arange(n_transient + 1, n_transient + n_fit + 1)
    # x = A (Re(H) sin(w t) + Im(H) cos(w t))
    coef = np.linalg.lstsq(np.c_[np.sin(w * t), np.cos(w * t)], out, rcond=None)[0]
    est = (coef[0] + 1j * coef[1]) / A
    tol = (w * H) ** 2 / 2 + 1e-6
    assert abs(est) / abs(Hx) == pytest.approx(1.0, abs=tol)
    assert np.angle(est / Hx) == pytest.approx(0.0, abs=tol)


# --- lift-off --------------------------------------------------------------------------

def reference_with_events(p, road, n, h):
    """solve_ivp of the same held inputs (F = 0, road extrapolated), tire lift-off as events."""
    m_s, m_u, k_s, c_s, k_t, c_t = (p[k] for k in ("m_s", "m_u", "k_s", "c_s", "k_t", "c_t"))
    W = (m_s + m_u) * G_N
    y = np.zeros(4)
    xs = []
    for k in range(n):
        t0 = k * h
        zr0, dzr = road.at(t0)

        def g(t, y):
            return W + k_t * (zr0 + dzr * (t - t0) - y[1]) + c_t * (dzr - y[3])

        contact = g(t0, y) >= 0.0
        ta = t0
        while True:
            def rhs(t, y, contact=contact):
                zs, zu, vs, vu = y
                T = k_t * (zr0 + dzr * (t - t0) - zu) + c_t * (dzr - vu) if contact else -W
                f = k_s * (zs - zu) + c_s * (vs - vu)
                return [vs, vu, -f / m_s, (f + T) / m_u]

            event = lambda t, y: g(t, y)  # noqa: E731
            event.terminal = True
            event.direction = -1.0 if contact else 1.0
            sol = solve_ivp(rhs, (ta, t0 + h), y, method="DOP853", rtol=1e-13, atol=1e-16,
                            events=event)
            y = sol.y[:, -1]
            if sol.status != 1:
                break
            ta, y, contact = sol.t_events[0][0], sol.y_events[0][0], not contact
        xs.append(y[0] - y[1])
    return np.array(xs)


def test_tire_lifts_off_a_big_bump_and_matches_an_event_located_reference():
    """10 cm bump, 0.5 m long at 20 m/s: the wheel flies for about 67 ms."""
    p = PRESETS["golden_car_passive"]
    road = RoadProfile(kind=KINDS["bump"], V=20.0, bump_height=0.10, bump_length=0.5,
                       bump_position=1.0)
    car = QuarterCar(**p)
    n = 300
    out = run(car, road, n)
    W = (p["m_s"] + p["m_u"]) * G_N
    airborne = out[:, OUT.F_tire_dyn] == -W
    assert car.switches >= 2
    assert 0.05 < airborne.sum() * H < 0.09
    assert out[:, OUT.F_tire_dyn].min() == -W  # the tire never pulls
    x_ref = reference_with_events(p, road, n, H)
    assert np.abs(out[:, OUT.x] - x_ref).max() <= RTOL * np.abs(x_ref).max()


def test_no_lift_off_on_a_small_bump():
    road = RoadProfile(kind=KINDS["bump"], V=10.0, bump_height=0.01, bump_length=1.0)
    car = QuarterCar(**PRESETS["golden_car_passive"])
    run(car, road, 1500)
    assert car.switches == 0


# --- damper power: the acceptance criterion ---------------------------------------------

@pytest.mark.parametrize("V, road_class, car_preset, c", [
    (26.82, 2, "golden_car", 1500.0),
    (15.0, 2, "golden_car", 1500.0),
    (35.0, 2, "golden_car", 1500.0),
    (26.82, 1, "golden_car", 1500.0),
    (26.82, 2, "suv_suburban_rear", 3000.0),
], ids=lambda v: str(v))
def test_mean_damper_power_equals_the_closed_form(V, road_class, car_preset, c):
    r"""Mean power of a linear damper on an ISO 8608 road: ``pi^2 n0^2 Gd(n0) V k_t``.

    Derivation. With ``Gd(n) = Gd(n0) (n/n0)^-2`` and ``z_r(t) = z(V t)`` the
    temporal PSD is ``G_z(f) = Gd(f/V) / V = Gd(n0) n0^2 V / f^2``, so the
    road velocity ``w = dz_r/dt`` is white: ``G_w = (2 pi f)^2 G_z =
    4 pi^2 n0^2 Gd(n0) V`` (one-sided, per Hz). Power enters the car only
    through the tire spring (``c_t = 0``): ``P = k_t E[y w]`` with
    ``y = z_r - z_u``. As ``dy/dt = w - dz_u`` and ``dz_u`` is continuous,
    the impulse response ``g`` of ``y`` to ``w`` starts at ``g(0+) = 1``;
    with ``R_w(tau) = (G_w / 2) delta(tau)``, ``E[y w] = int_0^inf g(tau)
    R_w(tau) dtau = G_w / 4`` (half the delta). In steady state the stored
    energy is constant and the damper is the only dissipator, so its mean
    power is ``k_t G_w / 4 = pi^2 n0^2 Gd(n0) V k_t``: independent of the
    masses, the spring and the damping.

    Simulation. Cores stepped in Python at 1 ms, ``F = c v`` held over each
    step and its work counted exactly as ``F (x_k+1 - x_k)``. 10 s of
    transient (the slowest mode decays faster than ``exp(-1.7 t)``), then
    exactly one period of the road (``L / V`` = 94 ... 218 s): over a whole
    period the cross terms of the harmonics integrate to zero, so the average
    has no sampling variance. What remains is the band (0.011 ... 2.83
    cycle/m: the dissipation above the cut-off falls as ``f^-4``; the tail
    is below 0.7 % at 15 m/s), the spectral grid, the held damper force and
    a few ms of lift-off on class C; together they stay under 0.2 %, well
    inside the 5 % of the acceptance criterion.
    """
    road = RoadProfile(kind=KINDS["iso8608"], V=V, road_class=road_class, seed=7)
    car = QuarterCar(**PRESETS[car_preset])
    n_transient = 10000
    n = int(round(road.period / V / H))
    inp, out = car.inputs, car.outputs
    work = 0.0
    for k in range(n_transient + n):
        t = k * H
        inp[car.IN.z_r], inp[car.IN.dz_r] = road.at(t)
        F = c * out[car.OUT.v]
        inp[car.IN.F] = F
        x0 = out[car.OUT.x]
        car.step(t, H)
        if k >= n_transient:
            work += F * (out[car.OUT.x] - x0)
    P = work / (n * H)
    expected = math.pi ** 2 * N0 ** 2 * iso_gd0(road_class) * V * car.p["k_t"]
    assert P == pytest.approx(expected, rel=0.05)
    assert P == pytest.approx(expected, rel=0.005)  # what the error budget above promises


# --- protocol -----------------------------------------------------------------------------

def test_long_steps_are_split_exactly():
    p = preset("golden_car_passive", z_s0=0.01)
    a = QuarterCar(**p)
    b = QuarterCar(**p)
    for car in (a, b):
        car.inputs[:] = [0.002, 0.05, 120.0]
    assert a.step(0.0, 0.01) is None  # split into 10 substeps of h_max = 1 ms
    for k in range(10):
        b.inputs[b.IN.z_r] = 0.002 + 0.05 * k * H  # the road line a extrapolates over its long step
        b.step(k * H, H)
    assert a.outputs == pytest.approx(b.outputs, rel=1e-9, abs=1e-12)


def test_state_roll_back_is_exact():
    road = RoadProfile(kind=KINDS["bump"], V=20.0, bump_height=0.1, bump_length=0.5,
                       bump_position=1.0)
    car = QuarterCar(**PRESETS["golden_car_passive"])
    run(car, road, 60)
    state = json.loads(json.dumps(car.get_state()))
    first = run(car, road, 40)
    car.set_state(state)
    again = run(car, road, 40)
    assert np.array_equal(first, again)


def test_feed_through_outputs_follow_the_inputs():
    car = QuarterCar(**PRESETS["golden_car"])
    a0 = car.outputs[car.OUT.a_s]
    car.inputs[car.IN.F] = 250.0
    car.inputs[car.IN.z_r] = 0.01
    car.evaluate()
    assert car.outputs[car.OUT.a_s] == pytest.approx(a0 - 250.0 / 250.0)  # a_s = -F / m_s more
    assert car.outputs[car.OUT.F_tire_dyn] == pytest.approx(163250.0 * 0.01)  # F_tire_dyn = k_t z_r
    names = {v.name: v for v in QuarterCar.OUTPUTS}
    assert names["a_s"].depends_on == ("F",)
    assert names["x"].depends_on == () and names["v"].depends_on == ()


def test_inadmissible_values_are_named():
    with pytest.raises(ParameterError, match="m_s"):
        QuarterCar(m_s=0.0)
    car = QuarterCar()
    car.inputs[car.IN.F] = float("nan")
    assert "F" in car.check_inputs(0.5)
    assert car.step(0.0, -1.0) is not None
    with pytest.raises(ParameterError, match="preset"):
        preset("sedan")


def test_suv_preset_is_the_thesis_vehicle_rear_corner():
    p = PRESETS["suv_suburban_rear"]
    assert p["m_s"] + p["m_u"] == pytest.approx(2230.0 / 2 * 0.45359237)  # Table 3.2
    f_body = math.sqrt(p["k_s"] / p["m_s"]) / (2 * math.pi)
    assert f_body == pytest.approx(1.4)


# --- full car -------------------------------------------------------------------------------

def test_full_car_with_symmetric_road_is_two_quarter_cars():
    """With ``I_pitch = m_s a b`` (the preset) and left = right, each axle is a quarter car.

    The pitch-plane kinetic energy is then ``m_s b / (2 L)`` per front corner
    and ``m_s a / (2 L)`` per rear corner with no coupling, and the roll
    mode is not excited. The rear road is the front one shifted by the
    wheelbase.
    """
    fc = FullCar()
    p = fc.p
    L = p["a"] + p["b"]
    assert p["I_pitch"] == pytest.approx(p["m_s"] * p["a"] * p["b"])
    V = 15.0
    bump = dict(kind=KINDS["bump"], V=V, bump_height=0.03, bump_length=1.0, bump_position=1.0)
    front_road = RoadProfile(**bump)
    rear_road = RoadProfile(**bump, x_offset=-L)
    qf = QuarterCar(m_s=p["m_s"] * p["b"] / (2 * L), m_u=p["m_u_f"], k_s=p["k_s_f"],
                    k_t=p["k_t"])
    qr = QuarterCar(m_s=p["m_s"] * p["a"] / (2 * L), m_u=p["m_u_r"], k_s=p["k_s_r"],
                    k_t=p["k_t"])
    c = 3000.0
    ix = fc.output_index
    n = 800
    for k in range(n):
        t = k * H
        zf, dzf = front_road.at(t)
        zr, dzr = rear_road.at(t)
        for i, (z, dz) in enumerate([(zf, dzf), (zf, dzf), (zr, dzr), (zr, dzr)]):
            fc.inputs[fc.input_index[f"z_r_{CORNERS[i]}"]] = z
            fc.inputs[fc.input_index[f"dz_r_{CORNERS[i]}"]] = dz
            fc.inputs[i] = c * fc.outputs[ix[f"v_{CORNERS[i]}"]]
        qf.inputs[:] = [zf, dzf, c * qf.outputs[qf.OUT.v]]
        qr.inputs[:] = [zr, dzr, c * qr.outputs[qr.OUT.v]]
        for unit in (fc, qf, qr):
            assert unit.step(t, H) is None
        scale = 0.03
        assert fc.outputs[ix["x_fl"]] == pytest.approx(qf.outputs[qf.OUT.x], abs=RTOL * scale)
        assert fc.outputs[ix["x_fr"]] == pytest.approx(qf.outputs[qf.OUT.x], abs=RTOL * scale)
        assert fc.outputs[ix["x_rl"]] == pytest.approx(qr.outputs[qr.OUT.x], abs=RTOL * scale)
        assert fc.outputs[ix["F_tire_dyn_rr"]] == pytest.approx(qr.outputs[qr.OUT.F_tire_dyn],
                                                               abs=RTOL * 1e4)
        assert abs(fc.outputs[ix["roll"]]) < 1e-12
    assert qr.outputs[qr.OUT.x] != 0.0 and qf.outputs[qf.OUT.x] != 0.0


def test_full_car_antisymmetric_input_only_rolls_and_one_wheel_can_lift():
    fc = FullCar()
    ix = fc.output_index
    F = 2000.0
    fc.inputs[fc.IN.F_fl], fc.inputs[fc.IN.F_fr], fc.inputs[fc.IN.F_rl], fc.inputs[fc.IN.F_rr] = F, -F, F, -F
    for k in range(300):
        fc.step(k * H, H)
    assert fc.outputs[ix["roll"]] < 0.0  # pushed down on the left
    assert abs(fc.outputs[ix["heave"]]) < 1e-12
    assert abs(fc.outputs[ix["pitch"]]) < 1e-12
    # a 12 cm bump under the front left tire only lifts that wheel off
    fc = FullCar()
    road = RoadProfile(kind=KINDS["bump"], V=20.0, bump_height=0.12, bump_length=0.5,
                       bump_position=1.0)
    airborne = set()
    for k in range(300):
        z, dz = road.at(k * H)
        fc.inputs[fc.input_index["z_r_fl"]], fc.inputs[fc.input_index["dz_r_fl"]] = z, dz
        fc.step(k * H, H)
        for i, corner in enumerate(CORNERS):
            if fc.outputs[ix[f"F_tire_dyn_{corner}"]] == -fc.W[i]:
                airborne.add(corner)
    assert airborne == {"fl"}
    assert fc.switches >= 2
    state = fc.get_state()
    fc.step(0.3, H)
    after = list(fc.outputs)
    fc.set_state(state)
    fc.step(0.3, H)
    assert fc.outputs == after
