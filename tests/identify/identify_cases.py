"""Hidden-effect cases: which effect, how strong, and the truth parameters.

Rack-pinion cases use thesis Table 2.1 (C_eq = 3623 N s/m at 1 ohm, m_eq
~ 253 kg); motion-rectifier cases a flywheel of m_s = 50 kg behind
c_g = 1000 N s/m (tau = 50 ms, so the clutches disengage well before each
reversal at 1.5 Hz, as in thesis Fig. 4.11). Two strengths per effect:
``weak`` changes the force by roughly 10-15 % RMS, ``strong`` by 30-50 %.

MMR inductance and compliance are carried by the force (no voltage-only
data needed): on the Table 2.1 coil resistances (R_tot = 1.8 ohm) L = 30 mH
and 45 mH (tau_L = 17 ms and 25 ms) change the force by about 21 % and 27 %
RMS, and a clutch of K_c = 3e6 and 1e6 N/m (39 Hz and 22 Hz on m_s, no dead
travel) by about 26 % and 31 %. Smaller inductances are absorbed by the
refitted baseline flywheel below the sampled-clutch floor (held-out force
NRMSE about 3 % on clean data, set by the engagement instants falling
between samples).
"""

import numpy as np

import identify_truth as tr

# baseline truth: no inductance (it is a hidden effect of its own)
RP = dict(tr.TABLE_2_1, m_1=tr.M1_THESIS, k_v=0.0, L=0.0)
# MMR: the Table 2.1 coil resistances, so that an inductance is reported as L [H]
MMR = dict(m_s=50.0, c_g=1000.0, k_V=20.0, R_internal=0.8, R_external=1.0)

# effect -> (weak, strong) extra truth parameters, and the name/value
# the identified parameter must match (within 20 %)
RP_EFFECTS = {
    "coulomb_friction": [({"F_c": 40.0}, {"F_c": 40.0}), ({"F_c": 100.0}, {"F_c": 100.0})],
    "stribeck_friction": [({"F_c": 30.0, "F_s": 90.0, "v_s": 0.01}, {"F_s": 90.0}),
                          ({"F_c": 50.0, "F_s": 180.0, "v_s": 0.015}, {"F_s": 180.0})],
    "hysteresis": [({"F_hyst": 60.0, "x_hyst": 1e-3}, {"F_hyst": 60.0}),
                   ({"F_hyst": 150.0, "x_hyst": 1e-3}, {"F_hyst": 150.0})],
    "force_offset": [({"F_offset": 30.0}, {"F_offset": 30.0}),
                     ({"F_offset": 100.0}, {"F_offset": 100.0})],
    "sensor_delay": [({"t_delay": 0.004}, {"t_delay": 0.004}),
                     ({"t_delay": 0.010}, {"t_delay": 0.010})],
    "asymmetric_damping": [({"R_rebound": 1.0, "R_jounce": 1.6}, {"R_jounce": 1.6}),
                           ({"R_rebound": 1.0, "R_jounce": 3.0}, {"R_jounce": 3.0})],
    "inductance": [({"L": 0.04}, {"L": 0.04}), ({"L": 0.1}, {"L": 0.1})],
    "compliance": [({"K_series": 1.0e6}, {"K_b": 1.0e6}), ({"K_series": 3.0e5}, {"K_b": 3.0e5})],
    "backlash": [({"B": 0.5e-3, "K_b": 1e7, "C_b": 2e4}, {"B": 0.5e-3}),
                 ({"B": 1.5e-3, "K_b": 1e7, "C_b": 2e4}, {"B": 1.5e-3})],
}
MMR_EFFECTS = {
    "inertia": [({"m_rack_extra": 8.0}, {"m_rack": 8.0}), ({"m_rack_extra": 20.0}, {"m_rack": 20.0})],
    "viscous_friction": [({"k_v": 150.0}, {"k_v": 150.0}), ({"k_v": 400.0}, {"k_v": 400.0})],
    "coulomb_friction": [({"F_c": 8.0}, {"F_c": 8.0}), ({"F_c": 20.0}, {"F_c": 20.0})],
    "stribeck_friction": [({"F_c": 6.0, "F_s": 20.0, "v_s": 0.01}, {"F_s": 20.0}),
                          ({"F_c": 10.0, "F_s": 40.0, "v_s": 0.015}, {"F_s": 40.0})],
    "hysteresis": [({"F_hyst": 10.0, "x_hyst": 5e-4}, {"F_hyst": 10.0}),
                   ({"F_hyst": 25.0, "x_hyst": 5e-4}, {"F_hyst": 25.0})],
    "force_offset": [({"F_offset": 8.0}, {"F_offset": 8.0}), ({"F_offset": 25.0}, {"F_offset": 25.0})],
    "sensor_delay": [({"t_delay": 0.004}, {"t_delay": 0.004}),
                     ({"t_delay": 0.010}, {"t_delay": 0.010})],
    "clutch_engagement_lag": [({"d_clutch": 0.3e-3, "K_c": 1e6}, {"d_clutch": 0.3e-3}),
                              ({"d_clutch": 1.0e-3, "K_c": 1e6}, {"d_clutch": 1.0e-3})],
    # coil inductance on R_tot = 1.8 ohm: tau_L = 11 ms and 28 ms change the
    # force by about 16 % and 28 % RMS (material in the force, no voltage needed)
    "inductance": [({"L": 0.03}, {"L": 0.03}), ({"L": 0.045}, {"L": 0.045})],
    # compliant clutch without dead travel (d_clutch = 0): 39 Hz and 22 Hz on m_s
    "compliance": [({"K_c": 3e6}, {"K_c": 3e6}), ({"K_c": 1e6}, {"K_c": 1e6})],
}

CASES = ([("rack_pinion", e, s) for e in RP_EFFECTS for s in ("weak", "strong")]
         + [("mmr", e, s) for e in MMR_EFFECTS for s in ("weak", "strong")])


def motion(variant, effect=None):
    """Test motion of each case: two tones (so that delays, lags and
    compliance differ from a changed mass or damping), 4 cycles of the first;
    backlash a single tone as in the thesis tests (impacts at every reversal
    of a two-tone motion make the force a train of spikes)."""
    if variant == "rack_pinion":
        if effect == "backlash":
            return tr.Motion(1.0, 0.010), 4.0
        return tr.Motion(1.0, 0.010, 3.3, 0.003), 4.0
    return tr.Motion(1.5, 0.008, 4.1, 0.002), 4.0 / 1.5


def rate(variant, effect):
    """Sampling rate [Hz]: backlash and clutch impacts need 1 kHz."""
    return 1000.0 if effect in ("backlash", "clutch_engagement_lag") else 500.0


def make(folder, variant, effect, strength, seed=1):
    """Write the case's CSV + sidecar; return (path, expected parameters)."""
    mo, T = motion(variant, effect)
    fs = rate(variant, effect)
    t = np.arange(0.0, T + 0.5 / fs, 1.0 / fs)
    table = RP_EFFECTS if variant == "rack_pinion" else MMR_EFFECTS
    if effect is None:
        extra, expect = {}, {}
    else:
        extra, expect = table[effect][0 if strength == "weak" else 1]
    if variant == "rack_pinion":
        p = dict(RP, **extra)
        F, V = tr.rack_pinion(t, mo, p)
        meta = {k: RP[k] for k in ("k_e", "k_t", "R_internal", "k_h", "r_pinion", "R_external",
                                   "eta", "m_rack")}
    else:
        p = dict(MMR, **extra)
        F, V = tr.mmr(t, mo, p)
        meta = {k: MMR[k] for k in ("R_internal", "R_external")}
    meta["variant"] = variant
    name = f"{variant}_{effect or 'clean'}_{strength}"
    return tr.write_case(folder, name, t, mo, F, V, seed, meta=meta), expect
