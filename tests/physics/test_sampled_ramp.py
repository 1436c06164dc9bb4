"""Cores driven as samples of a measured motion (parameter ``sampled = 1``).

Between two samples the velocity ramps from one to the next (a first-order hold):
the states advance with the ramp's mean held, the outputs are those at the sample.

* Order, against the analytic order of the two holds: holding the sample's own
  velocity over the interval before it (a host's zero-order hold) leads a state
  by half a sample, an error first order in the interval (halving the interval
  halves it); the ramp's mean is the midpoint rule, second order (halving the
  interval quarters it). Checked on a 40 mH coil's voltage (the rigid
  rack-pinion with the Table 2.1 generator), on the compliant contact's force
  and on the motion rectifier's compliant clutch force, each against the same
  core sampled 64 times finer.
  Bounds: a ratio of at least 3.3 for the ramp (4 in theory; at 2 ms the next
  term of the expansion still counts) and between 1.6 and 2.5 for the hold (2).
* The energy ledger of the held mean closes to 1e-9 of ``E_mech`` on every path
  of every variant, over unevenly spaced samples (a logger's jitter), as the
  zero-order hold's does (``test_energy_port.py``).
"""

import math

import numpy as np
import pytest

from shockfmu.errors import ParameterError
from shockfmu.physics import registry
from shockfmu.physics.trajectory import drive
from test_energy_port import CLOSURE_RTOL, PATHS, closure, multisine

F0, X0 = 1.5, 0.01  # Hz, m: the rack-pinion bench motion of the identification tests


def _sine(t):
    w = 2.0 * math.pi * F0
    return -X0 * np.cos(w * t), X0 * w * np.sin(w * t)


def _error(variant, params, channel, h, sampled, fine=64, T=2.0):
    """RMS error of ``channel`` sampled every ``h`` against the same core sampled h/fine."""
    n = int(round(T / h))
    t = np.arange(n + 1) * h
    tf = np.arange(n * fine + 1) * (h / fine)
    x, v = _sine(t)
    xf, vf = _sine(tf)
    ref = np.asarray(drive(registry.make(variant, **params), tf, xf, vf, R_load=10.0,
                           outputs=(channel,), sampled=True)[channel])[::fine]
    y = np.asarray(drive(registry.make(variant, **params), t, x, v, R_load=10.0,
                         outputs=(channel,), sampled=sampled)[channel])
    keep = t > 0.5  # after the start from rest
    return float(np.sqrt(np.mean((y[keep] - ref[keep]) ** 2)) / np.sqrt(np.mean(ref[keep] ** 2)))


SMOOTH = {"f_10": 0.0, "F_c": 0.0, "F_s": 0.0, "m_rack": 0.0}
"""Friction's stops at reversals are events, first order in either hold, and a rigid mass's
force at the sample is a backward difference of the velocity, first order too: left out of
the force cases."""
CASES = {
    "coil-voltage": ("rack_pinion", {"K_b": 0.0, "B": 0.0, "L": 0.04}, "V_gen"),
    "contact-force": ("rack_pinion", dict(SMOOTH, B=0.0, L=0.0, K_b=2e5), "F"),
    "clutch-force": ("mmr", dict(SMOOTH, K_c=5e6, C_c=2000.0), "F"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_ramp_is_second_order_and_the_hold_first(case):
    variant, params, channel = CASES[case]
    ramp = _error(variant, params, channel, 2e-3, True) / _error(variant, params, channel,
                                                                    1e-3, True)
    hold = _error(variant, params, channel, 2e-3, False) / _error(variant, params, channel,
                                                                     1e-3, False)
    assert ramp >= 3.3, (ramp, hold)
    assert 1.6 <= hold <= 2.5, (ramp, hold)


@pytest.mark.parametrize("name", sorted(PATHS))
def test_ledger_closes_over_jittered_samples(name):
    cls, params, R, f, X = PATHS[name]
    core = cls(**dict(params, sampled=1.0))
    rng = np.random.default_rng(7)
    h = 2e-4
    t = np.cumsum(np.r_[0.0, h * (1.0 + rng.uniform(-0.3, 0.3, 5000))])
    m = multisine(f, X)
    xv = np.array([m(s) for s in t])
    drive(core, t, xv[:, 0], xv[:, 1], R_load=R)
    L = core.energy_ledger()
    assert abs(closure(L)) <= CLOSURE_RTOL * L["mech"]
    assert 0.0 <= L["harvested"] <= L["mech"]


def test_sampled_is_a_switch():
    with pytest.raises(ParameterError, match=r"sampled = 0.5: must be 0 .* or 1"):
        registry.make("viscous", sampled=0.5)
