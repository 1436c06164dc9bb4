"""The force port carries exactly the energy the core books, on every path of every absorber.

Property (port contract): with the inputs held over each step (zero-order hold),
``sum(F v_held h)`` over the steps is ``E_mech``, whichever way a host reads ``F``
(after ``step``, or after setting the next inputs and before stepping), and the
ledger closes: ``E_mech = E_harvested + E_loss + (E_stored(t) - E_stored(0))``.

Tolerances: the port identity holds to rounding (each step books ``F v h`` from the
same impulse), so 1e-6 relative leaves six orders for summation error over up to
1e5 steps; the closure is a sum of booked terms, 1e-9 of ``E_mech``.
"""

import math

import numpy as np
import pytest

from shockfmu.physics.mmr import BallScrewMMRAbsorber, MMRAbsorber
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.physics.viscous import ViscousAbsorber

PORT_RTOL = 1e-6
CLOSURE_RTOL = 1e-9

# (class, parameters, load [ohm], frequency [Hz], amplitude [m]) for every path.
PATHS = {
    "viscous": (ViscousAbsorber, {"m_rack": 2.0}, 10.0, 1.5, 0.02),
    "viscous-asym-friction-hyst": (ViscousAbsorber, {
        "c_jounce": 1500.0, "m_rack": 2.0, "F_c": 30.0, "F_s": 60.0, "F_hyst": 40.0,
        "F_offset": 15.0}, 10.0, 1.5, 0.02),
    "rack-pinion-backlash": (RackPinionAbsorber, {}, 1.0, 1.0, 0.02),
    "rack-pinion-rigid-L": (RackPinionAbsorber, {"K_b": 0.0, "B": 0.0}, 1.0, 1.0, 0.02),
    "rack-pinion-rigid-L0": (RackPinionAbsorber, {"K_b": 0.0, "B": 0.0, "L": 0.0}, 5.0,
                             1.0, 0.02),
    "rack-pinion-compliant-L0-hyst": (RackPinionAbsorber, {"L": 0.0, "B": 0.0, "F_hyst": 30.0},
                                      5.0, 1.0, 0.02),
    "mmr-ideal": (MMRAbsorber, {}, 23.4, 3.0, 0.005),
    "mmr-ideal-L": (MMRAbsorber, {"L": 5e-3}, 23.4, 3.0, 0.005),
    "mmr-compliant": (MMRAbsorber, {"K_c": 5e6, "C_c": 2000.0}, 23.4, 3.0, 0.005),
    "mmr-compliant-L-dead": (MMRAbsorber, {"K_c": 5e6, "C_c": 2000.0, "L": 5e-3,
                                           "d_clutch": 2e-4}, 23.4, 3.0, 0.005),
    "mmr-friction-hyst": (MMRAbsorber, {"F_s": 40.0, "F_hyst": 20.0}, 93.4, 3.0, 0.005),
    "ball-screw-ideal": (BallScrewMMRAbsorber, {}, 20.0, 3.0, 0.005),
    "ball-screw-compliant": (BallScrewMMRAbsorber, {"K_c": 5e6, "C_c": 3000.0}, 20.0, 3.0,
                             0.005),
}


def drive(core, motion, h, T, R, read="before"):
    """Drive ``core`` with ``motion(t) -> (x, v)`` held over steps of ``h``.

    Returns ``(sum F v h, ledger)``; ``read`` is when the host reads ``F``:
    ``"after"`` the step, or ``"before"`` it (with the step's inputs set).
    """
    W = 0.0
    for k in range(int(round(T / h))):
        t = k * h
        x, v = motion(t)
        core.inputs[core.IN.x], core.inputs[core.IN.v], core.inputs[core.IN.R_load] = x, v, R
        core.evaluate()
        if read == "before":
            W += core.outputs[core.OUT.F] * v * h
        msg = core.step(t, h)
        assert msg is None, msg
        if read == "after":
            W += core.outputs[core.OUT.F] * v * h
    return W, core.energy_ledger()


def sine(f, X):
    """``x = -X cos(w t)``: starts at rest, as a test machine does."""
    w = 2.0 * math.pi * f
    return lambda t: (-X * math.cos(w * t), X * w * math.sin(w * t))


def multisine(f, X):
    """Three incommensurate tones (1, 2.37, 4.11 times f), amplitudes summing to X, from rest."""
    tones = [(1.0, 0.6), (2.37, 0.25), (4.11, 0.15)]

    def m(t):
        x = sum(-a * X * math.cos(2 * math.pi * r * f * t) for r, a in tones)
        v = sum(a * X * 2 * math.pi * r * f * math.sin(2 * math.pi * r * f * t)
                for r, a in tones)
        return x, v
    return m


def closure(L):
    return L["mech"] - L["harvested"] - L["loss"] - L["stored_change"]


@pytest.mark.parametrize("name", sorted(PATHS))
@pytest.mark.parametrize("h", [1e-4, 1e-3], ids=lambda h: f"h={h:g}")
@pytest.mark.parametrize("shape", ["sine", "multisine"])
def test_force_port_integrates_to_E_mech_and_ledger_closes(name, h, shape):
    cls, params, R, f, X = PATHS[name]
    core = cls(**params)
    motion = (sine if shape == "sine" else multisine)(f, X)
    W, L = drive(core, motion, h, 1.0, R)
    assert L["mech"] > 0.0
    assert W == pytest.approx(L["mech"], rel=PORT_RTOL)
    assert abs(closure(L)) <= CLOSURE_RTOL * L["mech"]
    assert 0.0 <= L["harvested"] <= L["mech"]


@pytest.mark.parametrize("name", sorted(PATHS))
def test_force_after_the_step_converges_to_the_booked_energy(name):
    # Read after each step, F is the force at t + h (what a host holds over the next
    # step); sum F v_held h is then the rectangle rule of the booked work, first order
    # in h. Measured at 2e-4 / 1e-4 s: at most 3.4e-4 / 1.7e-4 relative (rack-pinion,
    # compliant), halving with the step; the fmpy table (1e-5 s) is within 1e-5.
    cls, params, R, f, X = PATHS[name]
    err = []
    for h in (2e-4, 1e-4):
        W, L = drive(cls(**params), sine(f, X), h, 1.0, R, read="after")
        err.append(abs(W / L["mech"] - 1.0))
    assert err[1] < 2.5e-4, err
    assert err[1] < 0.6 * err[0] or err[1] < 3e-5, err


@pytest.mark.parametrize("name", ["mmr-ideal", "mmr-compliant", "ball-screw-ideal",
                                  "rack-pinion-backlash", "viscous-asym-friction-hyst"])
def test_reading_the_force_does_not_change_the_run(name):
    # The prediction advances a copy of the state; the step then takes it as it is.
    cls, params, R, f, X = PATHS[name]
    a, b = cls(**params), cls(**params)
    drive(a, sine(f, X), 1e-4, 0.5, R, read="before")
    drive(b, sine(f, X), 1e-4, 0.5, R, read="after")
    assert a.energy_ledger() == b.energy_ledger()
    assert a.get_state()["s"] == b.get_state()["s"]


def test_step_changes_keep_the_ledger_closed():
    # A host whose step changes (adaptive): the prediction assumed the last step's
    # length, so the port is then first order, but the booking is exact.
    core = MMRAbsorber(K_c=5e6, C_c=2000.0)
    motion = sine(3.0, 0.005)
    rng = np.random.default_rng(4)
    t, W = 0.0, 0.0
    while t < 0.7:
        h = float(rng.choice([2e-5, 1e-4, 3e-4]))
        x, v = motion(t)
        core.inputs[core.IN.x], core.inputs[core.IN.v], core.inputs[core.IN.R_load] = x, v, 23.4
        core.evaluate()
        W += core.outputs[core.OUT.F] * v * h
        assert core.step(t, h) is None
        t += h
    L = core.energy_ledger()
    assert W == pytest.approx(L["mech"], rel=2e-3)
    assert abs(closure(L)) <= CLOSURE_RTOL * L["mech"]


# --- the engaged rigid clutch ------------------------------------------------------------

@pytest.mark.parametrize("cls", [MMRAbsorber, BallScrewMMRAbsorber])
@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["rebound", "jounce"])
def test_engaged_clutch_force_one_step_after_a_velocity_jump(cls, direction):
    # Thesis ch. 4.3 (Fig. 4.7): engaged, the rotating side moves with the input, so
    # F = sign(v) (m_s a + c_g u + f_10) plus the housing terms, with a the input's
    # acceleration. A jump from u0 to u1 held over h is a = (u1 - u0) / h.
    R, h, u0, u1 = 23.4, 1e-3, 0.05, 0.08
    core = cls(F_c=0.0, F_s=0.0, k_v=0.0)
    p = core.p
    core.inputs[core.IN.v], core.inputs[core.IN.R_load] = direction * u0, R
    for k in range(5):  # engaged at u0: the rotating side is at u0
        core.evaluate()
        assert core.step(k * h, h) is None
    assert core.s["v_s"] == pytest.approx(u0, rel=1e-12)
    core.inputs[core.IN.v] = direction * u1
    core.evaluate()
    F_before = core.outputs[core.OUT.F]
    assert core.step(5 * h, h) is None
    F_after = core.outputs[core.OUT.F]
    c_g = core.c_g(p["R_internal"] + R)
    a = (u1 - u0) / h
    m_rack = p["m_rack"]
    expected = direction * (core.m_s * a + c_g * u1 + p["f_10"]) + m_rack * direction * a
    assert F_after == pytest.approx(expected, rel=1e-9)
    assert F_before == pytest.approx(expected, rel=1e-9)
    # Power into the absorber, never out of it, in both directions.
    assert F_after * direction * u1 > 0.0


@pytest.mark.parametrize("cls", [MMRAbsorber, BallScrewMMRAbsorber])
def test_overrunning_clutch_transmits_nothing(cls):
    # Input stopped after engagement: the rotating side overruns and the clutch
    # force is zero (only the housing's inertia of the stop remains in that step).
    core = cls(F_c=0.0, F_s=0.0, k_v=0.0, m_rack=0.0)
    h = 1e-3
    core.inputs[core.IN.v], core.inputs[core.IN.R_load] = 0.05, 23.4
    for k in range(5):
        core.evaluate()
        core.step(k * h, h)
    core.inputs[core.IN.v] = 0.01  # slower than the rotating side: it overruns the whole step
    core.evaluate()
    assert core.step(5 * h, h) is None
    assert core.outputs[core.OUT.F] == 0.0
    assert core.s["v_s"] > 0.01


# --- the compliant clutch converges to the rigid one -------------------------------------

def engagement_forces(cls, K_c, h=2e-5, T=2.0 / 3.0):
    """Force after each step, 3 Hz +-5 mm, with a critically damped clutch of stiffness K_c."""
    m_s = cls().m_s
    params = {} if K_c is None else {"K_c": K_c, "C_c": 2.0 * math.sqrt(K_c * m_s),
                                     "h_max": h}
    core = cls(**params)
    motion = sine(3.0, 0.005)
    F = []
    for k in range(int(round(T / h))):
        x, v = motion(k * h)
        core.inputs[core.IN.x], core.inputs[core.IN.v], core.inputs[core.IN.R_load] = x, v, 23.4
        core.evaluate()
        assert core.step(k * h, h) is None
        F.append(core.outputs[core.OUT.F])
    return np.array(F)


@pytest.mark.parametrize("cls", [MMRAbsorber, BallScrewMMRAbsorber])
def test_compliant_clutch_force_converges_to_the_rigid_clutch(cls):
    # As K_c grows (critically damped, C_c = 2 sqrt(K_c m_s)), the clutch's wind-up time
    # sqrt(m_s / K_c) -> 0 and its force tends to the rigid clutch's. Compared over the
    # second cycle (the first holds the spin-up from rest, an impulse for the rigid
    # clutch). Measured NRMSE: mmr 0.067, 0.024, 0.013; ball screw 0.090, 0.032, 0.017
    # at 1e7, 1e8, 1e9 N/m; the issue asks for a monotone fall below 0.02.
    ideal = engagement_forces(cls, None)
    second = slice(len(ideal) // 2, None)
    scale = np.sqrt(np.mean(ideal[second] ** 2))
    nrmse = [float(np.sqrt(np.mean((engagement_forces(cls, K)[second] - ideal[second]) ** 2))
                   / scale) for K in (1e7, 1e8, 1e9)]
    assert nrmse[0] > nrmse[1] > nrmse[2], nrmse
    assert nrmse[-1] < 0.02, nrmse


# --- the ledger with stored energy -------------------------------------------------------

def test_ledger_closes_with_stored_energy_a_tenth_of_the_work():
    # A 20 kg rack stopped after 0.2 s of a fast stroke on a light load (500 ohm): the
    # rectifier's flywheel still spins, so E_stored is a large part of E_mech and the
    # closure must count it.
    core = MMRAbsorber(m_rack=20.0)
    h = 1e-4
    for k in range(2020):
        t = k * h
        v = 0.2 if t < 0.2 else 0.0
        inp = core.inputs
        inp[core.IN.x], inp[core.IN.v], inp[core.IN.R_load] = 0.2 * min(t, 0.2), v, 500.0
        core.evaluate()
        assert core.step(t, h) is None
    L = core.energy_ledger()
    assert L["stored_change"] == core.stored_energy() - core.s["E_stored0"]
    assert L["stored_change"] > 0.1 * L["mech"]
    assert abs(closure(L)) <= CLOSURE_RTOL * L["mech"]


# --- from a short circuit to an open one -------------------------------------------------

VARIANTS = {
    "viscous": (ViscousAbsorber, {}),
    "rack_pinion": (RackPinionAbsorber, {}),
    "mmr": (MMRAbsorber, {}),
    "mmr-compliant": (MMRAbsorber, {"K_c": 5e6, "C_c": 2000.0}),
    "mmr-L": (MMRAbsorber, {"L": 1e-3}),
    "ball_screw_mmr": (BallScrewMMRAbsorber, {}),
}


@pytest.mark.parametrize("name", sorted(VARIANTS))
@pytest.mark.parametrize("R", [0.01, 1.0, 100.0, 1e6, 1e12, math.inf],
                         ids=lambda r: f"R={r:g}")
@pytest.mark.parametrize("f,X,h", [(0.5, 0.04, 1e-3), (3.0, 0.005, 1e-4)],
                         ids=["0.5Hz-40mm-1ms", "3Hz-5mm-0.1ms"])
def test_ledger_holds_from_short_to_open_circuit(name, R, f, X, h):
    cls, params = VARIANTS[name]
    core = cls(**params)
    W, L = drive(core, sine(f, X), h, 1.0, R)
    assert W == pytest.approx(L["mech"], rel=PORT_RTOL)
    assert abs(closure(L)) <= CLOSURE_RTOL * L["mech"]
    assert 0.0 <= L["harvested"] <= L["mech"]
    if R == math.inf:
        assert L["harvested"] == 0.0
    assert all(math.isfinite(o) for o in core.outputs)
