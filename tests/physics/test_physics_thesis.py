"""Physics cores against the thesis's own formulas and numbers.

Each reference says where it comes from. Tolerances: closed forms that the
core evaluates exactly are checked to 1e-9; quantities obtained by simulating
a bench cycle carry the discretisation error of a 1 ms communication step,
measured below 0.1 % (see ``test_harvested_energy_converges``), so 1 % is used
there; the friction calibration against the measured C_eq is a fit to one
measured number, checked to 2 %.
"""

import functools
import math

import pytest

from shockfmu.errors import DesignError, ParameterError
from shockfmu.physics import ballscrew, generator, transmission
from shockfmu.physics.mmr import BallScrewMMRAbsorber, MMRAbsorber
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.physics.viscous import ViscousAbsorber

RIGID = dict(K_b=0.0, B=0.0)
NO_FRICTION = dict(k_v=0.0, F_c=0.0, F_s=0.0, f_10=0.0)


def drive_sine(core, f, X, h, cycles, R=None, record=False):
    """Step ``core`` through ``cycles`` of x = X sin(w t); return the samples."""
    w = 2.0 * math.pi * f
    if R is not None:
        core.inputs[core.IN.R_load] = R
    n = int(round(cycles / f / h))
    rows = []
    for k in range(n):
        t = k * h
        core.inputs[core.IN.x] = X * math.sin(w * t)
        core.inputs[core.IN.v] = X * w * math.cos(w * t)
        core.evaluate()
        if record:
            rows.append((t, core.inputs[core.IN.x], core.inputs[core.IN.v], core.outputs[core.OUT.F], core.outputs[core.OUT.omega_gen]))
        assert core.step(t, h) is None
    return rows


def test_generator_rated_power_table_3_1():
    # Thesis ch. 3 eq. 3: 150 W, 48 V, 1.38 A, 6.6 ohm motor gives 41.1 W as a generator.
    assert generator.generator_rated_power(48.0, 1.38, 6.6) == pytest.approx(41.1, abs=0.05)
    assert generator.generator_rated_power(48.0, 1.38, 6.6) == pytest.approx(
        48.0 * 1.38 - 2 * 1.38 ** 2 * 6.6, rel=1e-12)


@pytest.mark.parametrize("R_load", [1.0, 10.0, 100.0], ids=lambda r: f"R={r:g}")
def test_equivalent_damping_matches_thesis_eq10(R_load):
    # Ch. 2 eq. (10): C_eq = k_h^2 k_t k_e / (r^2 eta R) + k_v, with R = R_internal + R_load,
    # for the linear model (rigid gears, L neglected); the core steps it through a sine.
    k_v = 250.0
    core = RackPinionAbsorber(**RIGID, **{**NO_FRICTION, "k_v": k_v}, L=0.0, m_rack=0.0,
                              J_G=0.0, J_m=0.0)
    p = core.p
    R = p["R_internal"] + R_load
    expected = p["k_h"] ** 2 * p["k_t"] * p["k_e"] / (p["r_pinion"] ** 2 * p["eta"] * R) + k_v
    assert transmission.equivalent_damping(p["k_h"], p["k_t"], p["k_e"], p["r_pinion"],
                                           p["eta"], R, k_v) == pytest.approx(expected, rel=1e-12)
    core.inputs[core.IN.R_load] = R_load
    core.inputs[core.IN.v] = 0.1
    core.evaluate()
    assert core.outputs[core.OUT.F] == pytest.approx(expected * 0.1, rel=1e-9)


def test_generator_damping_c_m():
    # Ch. 2.2.1: c_m = k_t k_e / R; at the rack it is c_m k_h^2 / (r^2 eta).
    c_m = generator.generator_damping(0.055, 0.07, 1.8)
    assert c_m == pytest.approx(0.055 * 0.07 / 1.8, rel=1e-12)
    core = RackPinionAbsorber(**RIGID, **NO_FRICTION, L=0.0, m_rack=0.0, J_G=0.0, J_m=0.0)
    core.inputs[core.IN.v] = -0.05
    core.evaluate()
    assert core.outputs[core.OUT.F] == pytest.approx(c_m * 81.0 / (0.0075 ** 2 * 0.85) * -0.05, rel=1e-9)


def test_virtual_stiffness_of_a_sine_test():
    # Ch. 2.2.5: K_eq = -m_eq w^2. Fit F = K x + C v over steady cycles of the linear model.
    np = pytest.importorskip("numpy")
    f, X = 0.25, 0.05
    core = RackPinionAbsorber(**RIGID, **NO_FRICTION, L=0.0)
    rows = np.array(drive_sine(core, f, X, 1e-3, 3, R=1.0, record=True))
    keep = rows[:, 0] > 1.0 / f  # skip the first cycle (start transient of the backward difference)
    A = np.column_stack([rows[keep, 1], rows[keep, 2]])
    K, C = np.linalg.lstsq(A, rows[keep, 3], rcond=None)[0]
    m_eq = core.m1 + core.p["m_rack"]
    w = 2 * math.pi * f
    assert K == pytest.approx(transmission.virtual_stiffness(m_eq, w), rel=1e-3)
    # The thesis's model value at 0.25 Hz is -624.12 N/m (ch. 2.3.3); our inertias reproduce it.
    assert K == pytest.approx(-624.12, rel=0.01)
    assert C == pytest.approx(transmission.equivalent_damping(9, 0.055, 0.07, 0.0075, 0.85, 1.8),
                              rel=1e-3)


def test_bench_equivalent_damping_matches_measured_ch2():
    # Ch. 2.3.3: measured loop area gives C_eq = dW / (pi w X^2) = 5448 N s/m at 0.25 Hz,
    # +-50 mm, 1 ohm; our default friction is calibrated to it.
    f, X = 0.25, 0.05
    core = RackPinionAbsorber()
    drive_sine(core, f, X, 1e-3, 2, R=1.0)
    W_cycle = core.energy_ledger()["mech"] / 2.0
    C_eq = W_cycle / (math.pi * 2 * math.pi * f * X ** 2)
    assert C_eq == pytest.approx(5448.0, rel=0.02)


@pytest.mark.parametrize("make", [
    lambda: RackPinionAbsorber(),
    lambda: RackPinionAbsorber(**RIGID),
    lambda: MMRAbsorber(),
    lambda: MMRAbsorber(L=1e-3),
    lambda: MMRAbsorber(K_c=2e7, C_c=2e3, d_clutch=2e-4),
    lambda: BallScrewMMRAbsorber(),
    lambda: ViscousAbsorber(c_rebound=3000.0, c_jounce=1500.0, F_hyst=50.0),
], ids=["rack_pinion_backlash", "rack_pinion_rigid", "mmr", "mmr_inductance",
        "mmr_clutch_lag", "ball_screw_mmr", "viscous_hysteresis"])
def test_energy_balance_over_bench_cycle(make):
    # Mechanical work in = electrical energy + losses + change of stored energy, to 0.5 %
    # (the implicit-midpoint and closed-form steps close it to rounding; 0.5 % is the spec).
    core = make()
    drive_sine(core, 1.5, 0.005 if core.NAME != "rack_pinion" else 0.02, 1e-3, 2)
    L = core.energy_ledger()
    assert L["mech"] > 0
    assert L["harvested"] + L["loss"] + L["stored_change"] == pytest.approx(L["mech"], rel=5e-3)
    assert L["harvested"] >= 0.0


@pytest.mark.parametrize("make", [MMRAbsorber, BallScrewMMRAbsorber,
                                  lambda: MMRAbsorber(K_c=2e7, C_c=2e3, d_clutch=2e-4)],
                         ids=["mmr", "ball_screw_mmr", "mmr_clutch_lag"])
def test_motion_rectification_generator_never_reverses(make):
    # Ch. 4.1: the rectifier turns oscillation into unidirectional rotation.
    core = make()
    rows = drive_sine(core, 3.0, 0.005, 2e-4, 2, record=True)
    omegas = [r[4] for r in rows]
    assert min(omegas) >= 0.0
    assert max(omegas) > 0.0
    # ... while the input velocity reverses.
    assert min(r[2] for r in rows) < 0 < max(r[2] for r in rows)


def test_rack_pinion_generator_does_reverse():
    rows = drive_sine(RackPinionAbsorber(**RIGID), 0.25, 0.05, 1e-3, 1, record=True)
    assert min(r[4] for r in rows) < 0 < max(r[4] for r in rows)


CONVERGENCE_CASES = {
    # name: (core, f [Hz], X [m], R_load [ohm], reference step [s], cycles)
    "rack_pinion": (RackPinionAbsorber, 0.25, 0.05, 1.0, 1e-4, 1),
    "mmr": (MMRAbsorber, 1.5, 0.005, 23.4, 1e-5, 3),
    "ball_screw_mmr": (BallScrewMMRAbsorber, 1.5, 0.005, 23.4, 1e-5, 3),
}


@functools.lru_cache(maxsize=None)
def _reference_harvest(case):
    make, f, X, R, ref_h, cycles = CONVERGENCE_CASES[case]
    ref = make()
    drive_sine(ref, f, X, ref_h, cycles, R=R)
    return ref.energy_ledger()["harvested"]


@pytest.mark.parametrize("h", [1e-2, 1e-3], ids=lambda h: f"h={h:g}")
@pytest.mark.parametrize("case", sorted(CONVERGENCE_CASES))
def test_harvested_energy_converges(case, h):
    # Communication steps 1e-5 .. 1e-2 s: harvested energy within 1 % of a fine reference
    # (the rack-pinion's compliant contact is substepped at h_max = 1e-4 s internally, so its
    # reference is 1e-4 s), on the thesis's bench tests (ch. 2: 0.25 Hz +-50 mm 1 ohm; ch. 4:
    # 1.5 Hz +-5 mm, 3 cycles = 2 s so every step divides the record).
    make, f, X, R, ref_h, cycles = CONVERGENCE_CASES[case]
    core = make()
    drive_sine(core, f, X, h, cycles, R=R)
    assert core.energy_ledger()["harvested"] == pytest.approx(_reference_harvest(case), rel=1e-2)


def test_ball_screw_dead_zone_refused():
    # Ch. 5.2.2: tan(theta) > (mu_t + mu_b) / (1 - mu_t mu_b) or the nut cannot drive the shaft.
    with pytest.raises(DesignError, match=r"dead zone.*mu_t = 0\.2"):
        BallScrewMMRAbsorber(mu_t=0.2)
    core = BallScrewMMRAbsorber()  # outside the dead zone: runs and harvests
    drive_sine(core, 1.5, 0.005, 1e-3, 1)
    assert core.energy_ledger()["harvested"] > 0.0
    theta = ballscrew.lead_angle(0.2 * 0.0254, 0.87 * 0.0254)
    assert ballscrew.dead_zone_margin(0.2 * 0.0254, 0.87 * 0.0254, 0.01, 0.005) == pytest.approx(
        math.tan(theta) - 0.015 / (1 - 0.01 * 0.005), rel=1e-12)


def test_ball_screw_design_calculation_ch5():
    # Ch. 5.2.1: required life 1,892,160,000 in; thrust load 23 lbf; rated dynamic load 284.5 lbf.
    life = ballscrew.required_life()
    assert life == 1_892_160_000
    assert ballscrew.thrust_load(115.0, 0.2) == pytest.approx(23.0)
    assert ballscrew.rated_dynamic_load(life, 23.0) == pytest.approx(284.5, abs=0.05)
    d_r, d_p = ballscrew.thread_diameters(1.0, 0.2)
    assert (round(d_r, 2), round(d_p, 2)) == (0.74, 0.87)


def test_reflected_masses():
    # Ch. 2: m_1 = (J_G + J_m k_h^2)/(r^2 eta); ch. 4 eq. 8: m_s = (J_m k_h^2 k_b^2 + J_g k_b^2 + J_b)/r^2.
    assert transmission.driven_mass_ch2(2e-4, 1.45e-4, 9, 0.0075, 0.85) == pytest.approx(
        (2e-4 + 1.45e-4 * 81) / (0.0075 ** 2 * 0.85), rel=1e-12)
    core = MMRAbsorber()
    p = core.p
    assert core.m_s == pytest.approx(transmission.flywheel_mass_ch4(
        p["J_m"], p["J_g"], p["J_b"], p["k_h"], p["k_b"], p["r_pinion"]), rel=1e-12)


@pytest.mark.parametrize("name, value", [("R_internal", -1.0), ("eta", 1.5), ("k_e", 0.0),
                                         ("B", float("nan"))])
def test_bad_parameter_names_variable_and_value(name, value):
    with pytest.raises(ParameterError, match=name):
        RackPinionAbsorber(**{name: value})


@pytest.mark.parametrize("R", [-2.0, 0.0, float("nan")], ids=["negative", "zero", "nan"])
def test_bad_input_names_variable_and_value(R):
    core = MMRAbsorber()
    core.inputs[core.IN.R_load] = R
    msg = core.check_inputs(0.314)
    assert msg and "R_load" in msg and "t = 0.314" in msg


def test_asymmetric_circuit_ch3():
    # Ch. 3.3.2 / Fig. 3.11: R_2 conducts in one direction, R_1 in the other, so
    # C_asym = K^2 k_e k_t / R per direction (+ the gear efficiency of eq. 10).
    core = RackPinionAbsorber(**RIGID, **NO_FRICTION, L=0.0, m_rack=0.0, J_G=0.0, J_m=0.0)
    core.inputs[core.IN.R_load] = 1.0
    core.inputs[core.IN.R_jounce] = 10.0
    core.inputs[core.IN.R_rebound] = 50.0
    p = core.p
    for v, R in ((0.1, 50.0), (-0.1, 10.0)):
        core.inputs[core.IN.v] = v
        core.evaluate()
        C = transmission.equivalent_damping(9, p["k_t"], p["k_e"], p["r_pinion"], p["eta"],
                                            p["R_internal"] + R)
        assert core.outputs[core.OUT.F] == pytest.approx(C * v, rel=1e-9)


def test_state_roundtrip_is_exact():
    core = RackPinionAbsorber()
    drive_sine(core, 0.25, 0.05, 1e-3, 0.3)
    s = core.get_state()
    core.inputs[core.IN.v] = 0.07
    core.step(1.2, 1e-3)
    out1 = list(core.outputs)
    core.set_state(s)
    core.inputs[core.IN.v] = 0.07
    core.step(1.2, 1e-3)
    assert core.outputs == out1
