"""Screening models: the FMU's own physics cores, in a form linear in most parameters.

identify ranks the effects of its vocabulary by fitting *baseline + effect*
many times. Each fit is separable: for fixed nonlinear parameters ``theta``
(a time constant, a gap, a delay, a load resistance) the force and the
voltage of the physics core are **exactly** linear in the remaining
coefficients ``beta``, so :mod:`shockfmu.identify.fit` solves ``beta`` by
least squares and searches only ``theta``.

There is no second set of equations here. Every column of the linear form
is an output of a physics core (:mod:`shockfmu.physics`) driven over the
measured trajectory by :func:`shockfmu.physics.trajectory.drive`, exactly as
the FMU is driven, with one coefficient at unit value and the others of its
group at zero. The columns add up to the core's output because the core is
linear in those coefficients:

* every housing term of :class:`~shockfmu.physics.absorber.AbsorberBase` is
  additive and linear in ``m_rack``, ``k_v``, ``F_c``, ``F_s - F_c``,
  ``F_hyst`` and ``F_offset`` (the columns come from a viscous core with zero
  damping, whose force is its housing terms alone);
* a generator without an inductance or with one (``tau_L = L / R_tot``
  fixed) gives a force linear in ``k_t k_e`` and a voltage linear in ``k_e``;
* a rigid transmission's reflected mass multiplies the same held
  acceleration as ``m_rack``;
* the driven part behind a contact (backlash, compliance) and a rectifier's
  flywheel scale with their mass when the time constants (``tau_1 = m_1 /
  c_g``, ``tau_s = m_s / c_g``), the contact or clutch frequency and its
  damping ratio are held;
* the sensor delay interpolates the undelayed history linearly.

The differential test (``tests/identify/test_identify_differential.py``)
checks that ``sum_j beta_j column_j`` equals the core with the FMU parameters
:meth:`Model.fmu` maps ``(theta, beta)`` to, for every variant and every
effect, to 1e-6 of the force range.

Sign convention (the port contract): ``F * v > 0`` is power into the
absorber; ``v > 0`` is rebound, ``v < 0`` jounce.

Baselines (FMU parameters in brackets)
--------------------------------------
``viscous``        ``c`` [``c_rebound = c_jounce``]
``rack_pinion``    rigid transmission: ``m_eq`` [``J_m``, ``m_rack``], ``k_t``, ``k_e``
``mmr``            rigid clutches: ``tau_s``, ``c_g`` [``J_m``, ``k_t``], ``k_e``
``ball_screw_mmr`` as ``mmr``

Effects
-------
``inertia`` ``m_rack``; ``viscous_friction`` ``k_v``; ``coulomb_friction``
``F_c``; ``stribeck_friction`` ``F_c``, ``F_s``, ``v_s``; ``hysteresis``
``F_hyst``, ``x_hyst``; ``force_offset`` ``F_offset``; ``sensor_delay``
``t_delay``; ``inductance`` ``L``; ``asymmetric_damping`` the input
``R_jounce`` (viscous: ``c_rebound``, ``c_jounce``); ``backlash`` ``B``,
``K_b``, ``C_b``, ``m_rack``; ``compliance`` the same contact with ``B = 0``
(rectifiers: a compliant clutch ``K_c``, ``C_c``); ``clutch_engagement_lag``
``K_c``, ``C_c``, ``d_clutch``.
"""

import math
from collections import OrderedDict

import numpy as np

from shockfmu.physics import registry
from shockfmu.physics.absorber import housing_parameters
from shockfmu.physics.trajectory import drive

#: the FMU's largest sensor delay [s] (its declared ``max``): the search stays inside it
T_DELAY_MAX = next(v.max for v in housing_parameters() if v.name == "t_delay")

EFFECTS = ("inertia", "viscous_friction", "coulomb_friction", "stribeck_friction",
           "backlash", "inductance", "asymmetric_damping", "clutch_engagement_lag",
           "compliance", "hysteresis", "force_offset", "sensor_delay")

#: effects that make sense for each variant (others are already in the
#: baseline or have no physical meaning there)
APPLICABLE = {
    # no compliance: the viscous FMU has no series spring, and every effect identify
    # names is an option of the FMU it calibrates
    "viscous": ("inertia", "coulomb_friction", "stribeck_friction", "asymmetric_damping",
                "hysteresis", "force_offset", "sensor_delay"),
    "rack_pinion": ("coulomb_friction", "stribeck_friction", "backlash", "inductance",
                    "asymmetric_damping", "compliance", "hysteresis", "force_offset",
                    "sensor_delay"),
    "mmr": ("inertia", "viscous_friction", "coulomb_friction", "stribeck_friction",
            "inductance", "clutch_engagement_lag", "compliance", "hysteresis", "force_offset",
            "sensor_delay"),
}
APPLICABLE["ball_screw_mmr"] = APPLICABLE["mmr"]

#: pairs that are not combined in one extended model (one replaces the
#: structure the other modifies)
EXCLUSIVE = {
    frozenset(("backlash", "inductance")), frozenset(("backlash", "asymmetric_damping")),
    frozenset(("backlash", "compliance")), frozenset(("coulomb_friction", "stribeck_friction")),
    frozenset(("inductance", "compliance")),
    # mmr: both modify the clutch model
    frozenset(("compliance", "clutch_engagement_lag")),
    frozenset(("inductance", "clutch_engagement_lag")),
}

#: units of every parameter that identify reports
UNITS = {
    "m_eq": "kg", "C_eq": "N.s/m", "c": "N.s/m", "m_s": "kg", "c_g": "N.s/m",
    "k_V": "V.s/m", "m_rack": "kg", "k_v": "N.s/m", "F_c": "N", "F_s": "N", "v_s": "m/s",
    "F_hyst": "N", "x_hyst": "m", "F_offset": "N", "t_delay": "s", "c_rebound": "N.s/m",
    "c_jounce": "N.s/m", "L": "H", "tau_L": "s", "K_b": "N/m", "C_b": "N.s/m", "B": "m",
    "m_1": "kg", "c_1": "N.s/m", "d_clutch": "m", "K_c": "N/m", "C_c": "N.s/m", "R_jounce": "ohm",
    "R_rebound": "ohm", "J_G": "kg.m2", "tau_s": "s", "tau_1": "s", "k_t": "N.m/A",
    "k_e": "V.s/rad", "J_m": "kg.m2", "f_contact": "Hz", "f_clutch": "Hz", "dF_s": "N",
}

#: damping ratio of the backlash contact, C_b = 2 ZETA_CONTACT sqrt(K_b m_1): not
#: searched (the contact ringing is barely sampled), only K_b is
ZETA_CONTACT = 0.2

#: damping ratio of the clutch engagement spring, not searched (only K_c is)
ZETA_CLUTCH = 0.05

#: the screening runs the cores with their largest internal substep ``h_max`` (an FMU
#: parameter) at this many sample intervals, at least the FMU's default: the compliant
#: and inductive models then take one substep per sample, 10-50 times faster than at
#: the default 0.1 ms. The calibrated model goes back to the FMU's ``h_max``
#: (:func:`shockfmu.identify.calibrate_core`).
SCREENING_H = 1.0

#: inertias other than the rotor's ``J_m`` in each variant's reflected mass
OTHER_INERTIAS = {"rack_pinion": ("J_G",), "mmr": ("J_g", "J_b"),
                  "ball_screw_mmr": ("J_screw",), "viscous": ()}


def is_mmr(variant):
    """Whether ``variant`` has a motion rectifier.

    Parameters
    ----------
    variant : str
        Variant name.

    Returns
    -------
    bool
        ``True`` for ``mmr`` and ``ball_screw_mmr``.
    """
    return variant in ("mmr", "ball_screw_mmr")


# --------------------------------------------------------------------------
# the FMU's parameters
# --------------------------------------------------------------------------

def defaults(variant):
    """FMU parameter defaults of a variant.

    Parameters
    ----------
    variant : str
        Variant name.

    Returns
    -------
    dict
        Parameter name to its start value.
    """
    return {v.name: v.start for v in registry.absorber_class(variant).PARAMETERS}


def known(variant, meta):
    """Known FMU parameters from the sidecar and options (names of the variant's FMU).

    Parameters
    ----------
    variant : str
        Variant name.
    meta : dict
        Sidecar merged with the options.

    Returns
    -------
    dict
        The numeric entries of ``meta`` that are parameters of the FMU.
    """
    d = defaults(variant)
    return {k: float(v) for k, v in meta.items()
            if k in d and isinstance(v, (int, float)) and not isinstance(v, bool)}


def switched_off(variant):
    """FMU parameters that switch every effect of the vocabulary off.

    Parameters
    ----------
    variant : str
        Variant name.

    Returns
    -------
    dict
        Parameter name to the value that switches its effect off.
    """
    off = {"F_c": 0.0, "F_s": 0.0, "k_v": 0.0, "F_hyst": 0.0, "F_offset": 0.0, "t_delay": 0.0}
    if variant == "rack_pinion":
        off.update(f_10=0.0, L=0.0, K_b=0.0, B=0.0, C_b=0.0)
    elif is_mmr(variant):
        off.update(f_10=0.0, L=0.0, K_c=0.0, C_c=0.0, d_clutch=0.0, m_rack=0.0)
    else:
        off.update(m_rack=0.0)
    return off


def load_start(variant, meta):
    """External load [ohm] of the data: ``R_external`` or the FMU input's start value.

    Parameters
    ----------
    variant : str
        Variant name.
    meta : dict
        Sidecar merged with the options.

    Returns
    -------
    float
        ``R_load`` [ohm].
    """
    starts = {v.name: v.start for v in registry.absorber_class(variant).INPUTS}
    return float(meta.get("R_external", starts["R_load"]))


def travel(p, x_abs):
    """``p`` with the half stroke ``x_max`` widened to cover ``x_abs`` [m] if needed.

    Parameters
    ----------
    p : dict
        FMU parameters (changed in place).
    x_abs : float
        Largest measured ``|x|`` [m].

    Returns
    -------
    dict
        ``p``.
    """
    if x_abs >= p["x_max"]:
        p["x_max"] = 1.5 * x_abs
    return p


def reflected_mass(variant, p):
    """Mass [kg] the variant's core reflects to the input (``m_1``, or the flywheel ``m_s``).

    From :func:`shockfmu.physics.registry.drivetrain`, the formula the cores step with
    (every inertia included), so it is the mass the FMU steps.

    Parameters
    ----------
    variant : str
        ``rack_pinion``, ``mmr`` or ``ball_screw_mmr``.
    p : dict
        Complete FMU parameters.

    Returns
    -------
    float
        Reflected mass [kg].
    """
    return float(registry.drivetrain(variant, p)[1])


def set_mass(variant, p, mass):
    """Set ``J_m`` in ``p`` so that the core reflects ``mass`` [kg] to the input.

    The reflected mass is affine in ``J_m`` (ch. 2.2, ch. 4 eq. 8); its slope and
    offset are read from the core (``J_m = 1`` alone, and the other inertias alone). The other inertias are kept, and set
    to 0 only when they alone reflect more than ``mass``.

    Parameters
    ----------
    variant : str
        ``rack_pinion``, ``mmr`` or ``ball_screw_mmr``.
    p : dict
        Complete FMU parameters (changed in place).
    mass : float
        Reflected mass [kg]; rectifiers need it > 0 (held at 1e-9 kg at least).
    """
    floor = 0.0 if variant == "rack_pinion" else 1e-9
    mass = max(float(mass), floor)

    others = OTHER_INERTIAS[variant]
    slope = reflected_mass(variant, dict(p, J_m=1.0, **{k: 0.0 for k in others}))
    m0 = reflected_mass(variant, dict(p, J_m=0.0)) if any(p[k] > 0 for k in others) else 0.0
    if m0 > mass:
        for k in others:
            p[k] = 0.0
        m0 = 0.0
    p["J_m"] = max((mass - m0) / slope, 0.0)


def input_gains(variant, p, R_load):
    """Generator damping [N s/m] and voltage gain [V s/m] at the input, read from the core.

    The core is built with ``p`` and every housing term and the inductance's lag
    left out (``L = 0``); before any step, at ``v = 1 m/s``, its instantaneous
    force is the damping ``n^2 k_t k_e / (eta R_tot)`` (``C_eq`` of ch. 2.2.5,
    ``c_g`` of ch. 4) and its load voltage the gain ``R n k_e / R_tot``.

    Parameters
    ----------
    variant : str
        ``rack_pinion``, ``mmr`` or ``ball_screw_mmr``.
    p : dict
        Complete FMU parameters.
    R_load : float
        External load [ohm].

    Returns
    -------
    damping : float
        Force per input speed [N s/m].
    gain : float
        Load voltage per input speed [V s/m].
    """
    q = dict(p)
    q.update(switched_off(variant))
    q.update(x_max=max(q["x_max"], 1.0))
    core = registry.make(variant, **q)
    values = {"x": 0.0, "v": 1.0, "R_load": float(R_load), "R_jounce": 0.0, "R_rebound": 0.0}
    core.inputs[:] = [values[v.name] for v in core.INPUTS]
    core.evaluate()
    return float(core.outputs[core.OUT.F]), float(core.outputs[core.OUT.V_gen])


def input_damping(variant, p, R_load):
    """Generator damping at the input [N s/m] (:func:`input_gains`).

    Parameters
    ----------
    variant : str
        ``rack_pinion``, ``mmr`` or ``ball_screw_mmr``.
    p : dict
        Complete FMU parameters.
    R_load : float
        External load [ohm].

    Returns
    -------
    float
        Damping [N s/m].
    """
    return input_gains(variant, p, R_load)[0]


#: FMU parameters of every core identify drives: the data are samples of a measured
#: motion (:attr:`~shockfmu.physics.absorber.AbsorberBase.sampled`), so the ``.ssv`` sets
#: them too and the FMU reproduces identify's prediction.
SAMPLED = {"sampled": 1.0}


def run(variant, params, inputs, rec):
    """Force [N] and voltage [V] of a core along one record (:func:`~shockfmu.physics.trajectory.drive`).

    Parameters
    ----------
    variant : str
        Variant name.
    params : dict
        FMU parameters.
    inputs : dict
        ``R_load``, ``R_jounce``, ``R_rebound`` [ohm].
    rec : Record
        The trajectory (``t``, ``x``, ``v``).

    Returns
    -------
    dict
        ``{"F": ndarray, "V": ndarray}``.
    """
    key = (id(rec), variant, tuple(sorted(params.items())), tuple(sorted(inputs.items())))
    hit = _RUNS.get(key)
    if hit is not None and hit[0] is rec:
        _RUNS.move_to_end(key)  # least recently used first out: the runs every trial shares
        return hit[1]           # (housing columns, the baseline) stay while the trials pass
    core = registry.make(variant, **dict(params, **SAMPLED))
    out = drive(core, rec.t, rec.x, rec.v, R_load=inputs["R_load"],
                R_jounce=inputs["R_jounce"], R_rebound=inputs["R_rebound"])
    res = {"F": np.asarray(out["F"]), "V": np.asarray(out["V_gen"])}
    _RUNS[key] = (rec, res)
    if len(_RUNS) > RUNS_KEPT:
        _RUNS.popitem(last=False)
    return res


#: core runs kept by :func:`run` (least recently used dropped first)
RUNS_KEPT = 400
_RUNS = OrderedDict()


# --------------------------------------------------------------------------
# the composable model
# --------------------------------------------------------------------------

class Context:
    """Scales of the data that set search ranges and initial values.

    Parameters
    ----------
    records : list of Record
        The data.
    meta : dict
        Known parameters (sidecar and overrides).

    Attributes
    ----------
    f_dom : float
        Dominant motion frequency [Hz].
    v_rms, x_amp, a_rms, F_rms : float
        RMS velocity [m/s], displacement half range [m], RMS acceleration
        [m/s^2], RMS force [N] (1 when no force).
    x_abs : float
        Largest measured ``|x|`` [m].
    base : dict
        Fitted baseline parameters (``tau_s``, ``m_eq``, ...), once known.
    meta : dict
        Known parameters (sidecar and overrides).
    """

    def __init__(self, records, meta):
        durations = [r.t[r.cycle_starts[-1]] - r.t[r.cycle_starts[0]] for r in records]
        ncyc = sum(r.n_cycles for r in records)
        self.f_dom = ncyc / max(sum(durations), 1e-12)
        v = np.concatenate([r.v for r in records])
        x = np.concatenate([r.xs for r in records])
        a = np.concatenate([r.a for r in records])
        self.v_rms = float(np.sqrt(np.mean(v ** 2))) or 1.0
        self.v_max = float(np.percentile(np.abs(v), 99.5)) or 1.0
        self.x_amp = float(0.5 * np.ptp(np.percentile(x, [1, 99]))) or 1.0
        self.x_abs = max(float(np.max(np.abs(r.x))) for r in records)
        self.a_rms = float(np.sqrt(np.mean(a ** 2))) or 1.0
        f = [r.force for r in records if r.force is not None]
        self.F_rms = float(np.sqrt(np.mean(np.concatenate(f) ** 2))) if f else 1.0
        self.dt = float(np.median(np.concatenate([np.diff(r.t) for r in records])))
        self.base = {}
        self.meta = dict(meta)


class Param:
    """A nonlinear parameter: name, search bounds, log scale, initial value.

    Parameters with the same ``group`` are searched on a joint grid (they
    trade off against each other, e.g. the backlash gap and the coast time
    of the driven part).

    Parameters
    ----------
    name : str
        Parameter name.
    lo, hi : float
        Search bounds (in the parameter's unit).
    init : float, optional
        Initial value (default the geometric or arithmetic mid-point).
    log : bool
        Search on a log scale.
    group : str, optional
        Joint-search group.
    """

    def __init__(self, name, lo, hi, init=None, log=True, group=None):
        self.name, self.lo, self.hi, self.log = name, float(lo), float(hi), log
        self.group = group
        self.init = float(init) if init is not None else (
            math.sqrt(lo * hi) if log and lo > 0 else 0.5 * (lo + hi))


class Column:
    """A regressor: coefficient name, values, bounds of the coefficient.

    Parameters
    ----------
    name : str
        Coefficient name.
    values : ndarray
        The column (the core's output per unit coefficient).
    lo, hi : float
        Bounds of the coefficient.
    """

    __slots__ = ("name", "values", "lo", "hi")

    def __init__(self, name, values, lo=-np.inf, hi=np.inf):
        self.name, self.values, self.lo, self.hi = name, values, lo, hi


POS = (0.0, np.inf)


class Model:
    """Baseline of ``variant`` plus ``effects``, separable in ``theta``/``beta``.

    Parameters
    ----------
    variant : str
        One of the variants of :mod:`shockfmu.identify.data`.
    effects : sequence of str
        Effects of the vocabulary, each applicable to the variant.
    ctx : Context
        Scales of the data.
    """

    def __init__(self, variant, effects, ctx):
        self.variant = variant
        self.effects = tuple(effects)
        self.ctx = ctx
        bad = [e for e in self.effects if e not in APPLICABLE[variant]]
        if bad:
            raise ValueError(f"effects {bad} do not apply to variant {variant!r}")
        p = defaults(variant)
        p.update(known(variant, ctx.meta))
        p.update(switched_off(variant))
        if "h_max" in p:  # screening: one internal substep per sample (see SCREENING_H)
            p["h_max"] = min(max(p["h_max"], SCREENING_H * ctx.dt), 1e-2)
        self.base = travel(p, ctx.x_abs)
        self.R_load = load_start(variant, ctx.meta)
        self.k_e_ref = p.get("k_e", 1.0)

    # ---- structure ---------------------------------------------------------
    @property
    def contact(self):
        """Rack-pinion with a compliant transmission (backlash or compliance)."""
        return self.variant == "rack_pinion" and bool(
            {"backlash", "compliance"} & set(self.effects))

    @property
    def clutch(self):
        """Rectifier with a compliant clutch (engagement lag or compliance)."""
        return is_mmr(self.variant) and bool(
            {"clutch_engagement_lag", "compliance"} & set(self.effects))

    # ---- nonlinear parameters --------------------------------------------
    def params(self):
        """Nonlinear parameters with their search ranges.

        Returns
        -------
        list of Param
            In search order.
        """
        c = self.ctx
        T = 1.0 / c.f_dom
        out = []
        mmr = is_mmr(self.variant)
        e = self.effects
        fmax = 0.2 / c.dt
        if mmr and not self.clutch:
            out.append(Param("tau_s", 0.01 * T, 100.0 * T, c.base.get("tau_s", 0.3 * T)))
        if "stribeck_friction" in e:
            # a low-speed effect: up to half the RMS speed (beyond, the hump is a
            # speed-dependent damping that absorbs any small damping or gain error)
            out.append(Param("v_s", 0.05 * c.v_rms, 0.5 * c.v_rms, 0.2 * c.v_rms))
        if "hysteresis" in e:
            out.append(Param("x_hyst", 1e-3 * c.x_amp, 1.0 * c.x_amp, 0.05 * c.x_amp))
        if "inductance" in e:
            out.append(Param("tau_L", 1e-3 * T, 0.3 * T, 0.02 * T))
        if "asymmetric_damping" in e and self.variant != "viscous":
            out.append(Param("R_jounce", 0.1 * self.R_load, 30.0 * self.R_load,
                             1.5 * self.R_load))
        if "sensor_delay" in e:
            hi = min(0.15 * T, T_DELAY_MAX)  # (a period over 6.7 s: the FMU's bound)
            out.append(Param("t_delay", 0.0, hi, min(0.01 * T, 0.5 * hi), log=False))
        if self.contact:
            m = c.base.get("m_eq", 1.0)
            cc = c.base.get("C_eq", 1.0)
            tau1 = max(m / cc, 1e-4 * T) if cc > 0 and m > 0 else 0.1 * T
            if "backlash" in e:
                out.append(Param("B", 3e-3 * c.x_amp, 0.3 * c.x_amp, 0.02 * c.x_amp,
                                 group="gap"))
                out.append(Param("tau_1", max(3e-3 * T, 2 * c.dt), 1.0 * T, tau1, group="gap"))
                out.append(Param("f_contact", min(10.0 * c.f_dom, fmax / 4), fmax,
                                 min(40.0 * c.f_dom, fmax / 2)))
            else:  # a series spring: the contact without a gap, often slow
                out.append(Param("tau_1", max(3e-3 * T, 2 * c.dt), 1.0 * T, tau1,
                                 group="spring"))
                out.append(Param("f_contact", min(1.0 * c.f_dom, fmax / 4), fmax,
                                 min(10.0 * c.f_dom, fmax / 2), group="spring"))
        if self.clutch:
            out.append(Param("tau_s", 0.01 * T, 100.0 * T, c.base.get("tau_s", 0.3 * T),
                             group="clutch"))
            if "clutch_engagement_lag" in e:
                out.append(Param("d_clutch", 1e-3 * c.x_amp, 0.5 * c.x_amp, 0.02 * c.x_amp,
                                 group="clutch"))
            out.append(Param("f_clutch", min(3.0 * c.f_dom, fmax / 4), fmax,
                             min(20.0 * c.f_dom, fmax / 2), group="clutch"))
        return out

    def search_smoothing(self):
        """Low-pass time constant [s] of the search loss, or ``None``.

        Impacts (backlash, clutch engagement) make the raw loss a needle in
        their timing; seen through a low pass at three times the motion
        frequency it is smooth, and the final coefficients use the raw data.

        Returns
        -------
        float or None
            Time constant [s].
        """
        if "backlash" in self.effects or self.clutch:
            return 1.0 / (2 * math.pi * 3.0 * self.ctx.f_dom)
        return None

    # ---- core runs ---------------------------------------------------------
    def _inputs(self, th):
        return {"R_load": self.R_load, "R_jounce": float(th.get("R_jounce", 0.0)),
                "R_rebound": 0.0}

    def _housing(self, rec, th, **unit):
        """A housing column: the viscous core with zero damping and ``unit`` set."""
        p = defaults("viscous")
        p.update(switched_off("viscous"))
        p.update(c_rebound=0.0, c_jounce=0.0, t_delay=float(th.get("t_delay", 0.0)))
        p.update(unit)
        travel(p, self.ctx.x_abs)
        return run("viscous", p, {"R_load": 1.0, "R_jounce": 0.0, "R_rebound": 0.0},
                   rec)["F"]

    def _transmission(self, th):
        """FMU parameters of the transmission column run (unit coefficients), or ``None``.

        Returns
        -------
        dict
            Parameters of the run: the force it gives is per unit of the
            force coefficient, its voltage per unit ``k_e``.
        """
        v = self.variant
        if v == "viscous":
            return None
        p = dict(self.base)
        p["t_delay"] = float(th.get("t_delay", 0.0))
        p["k_e"] = 1.0
        p["m_rack"] = 0.0  # the housing columns carry it
        if "inductance" in self.effects:
            p["L"] = th["tau_L"] * (p["R_internal"] + self.R_load)
        if self.contact:  # per unit m_1: c_g = 1 / tau_1, K_b = omega^2, C_b = 2 zeta omega
            p["J_G"] = 0.0
            set_mass(v, p, 1.0)
            w = 2 * math.pi * th["f_contact"]
            p["K_b"], p["C_b"] = w * w, 2 * ZETA_CONTACT * w
            p["B"] = th.get("B", 0.0)
            p["k_t"] = 1.0
            p["k_t"] = (1.0 / th["tau_1"]) / input_damping(v, p, self.R_load)
            return p
        if v == "rack_pinion":  # per unit k_t: no reflected mass (it is m_eq's column)
            p["J_G"] = p["J_m"] = 0.0
            p["k_t"] = 1.0
            return p
        if self.clutch:  # per unit m_s: c_g = 1 / tau_s, K_c = omega^2, C_c = 2 zeta omega
            set_mass(v, p, 1.0)
            w = 2 * math.pi * th["f_clutch"]
            p["K_c"], p["C_c"] = w * w, 2 * ZETA_CLUTCH * w
            p["d_clutch"] = th.get("d_clutch", 0.0)
            p["k_t"] = 1.0
            p["k_t"] = (1.0 / th["tau_s"]) / input_damping(v, p, self.R_load)
            return p
        # rigid clutches, per unit c_g: m_s = tau_s
        set_mass(v, p, th["tau_s"])
        p["k_t"] = 1.0
        p["k_t"] = 1.0 / input_damping(v, p, self.R_load)
        return p

    # ---- regressors --------------------------------------------------------
    def columns(self, rec, th):
        """Force and voltage regressors of one record for nonlinear ``th``.

        Parameters
        ----------
        rec : Record
            The data.
        th : dict
            Nonlinear parameters.

        Returns
        -------
        dict
            ``{"F": [Column, ...], "V": [Column, ...]}``.
        """
        e = self.effects
        F, V = [], []
        H = self._housing
        if self.variant == "viscous":
            if "asymmetric_damping" in e:
                F += [Column("c_rebound", H(rec, th, c_rebound=1.0), *POS),
                      Column("c_jounce", H(rec, th, c_jounce=1.0), *POS)]
            else:
                F.append(Column("c", H(rec, th, c_rebound=1.0, c_jounce=1.0), *POS))
        else:
            out = run(self.variant, self._transmission(th), self._inputs(th), rec)
            V.append(Column("k_e", out["V"], *POS))
            if self.contact:
                F += [Column("m_rack", H(rec, th, m_rack=1.0), *POS),
                      Column("m_1", out["F"], *POS)]
            elif self.variant == "rack_pinion":
                F += [Column("m_eq", H(rec, th, m_rack=1.0), *POS),
                      Column("k_t", out["F"], *POS)]
            elif self.clutch:
                F.append(Column("m_s", out["F"], *POS))
            else:
                F.append(Column("c_g", out["F"], *POS))
        if "inertia" in e:
            F.append(Column("m_rack", H(rec, th, m_rack=1.0), *POS))
        if "viscous_friction" in e:
            F.append(Column("k_v", H(rec, th, k_v=1.0), *POS))
        if "coulomb_friction" in e or "stribeck_friction" in e:
            F.append(Column("F_c", H(rec, th, F_c=1.0), *POS))
        if "stribeck_friction" in e:
            F.append(Column("dF_s", H(rec, th, F_s=1.0, v_s=th["v_s"]), *POS))
        if "hysteresis" in e:
            F.append(Column("F_hyst", H(rec, th, F_hyst=1.0, x_hyst=th["x_hyst"]), *POS))
        if "force_offset" in e:
            F.append(Column("F_offset", H(rec, th, F_offset=1.0)))
        return {"F": F, "V": V}

    # ---- the FMU parameters of a fit ---------------------------------------------
    def fmu(self, th, beta):
        """The FMU parameters and inputs whose core output is ``sum_j beta_j column_j``.

        Parameters
        ----------
        th : dict
            Nonlinear parameters.
        beta : dict
            Linear coefficients (a missing ``k_e`` keeps the known or default one).

        Returns
        -------
        params : dict
            Complete FMU parameter set.
        inputs : dict
            ``R_load``, ``R_jounce``, ``R_rebound`` [ohm].
        """
        v = self.variant
        e = self.effects
        p = dict(self.base)
        b = {k: float(x) for k, x in beta.items()}
        p["t_delay"] = min(max(float(th.get("t_delay", 0.0)), 0.0), T_DELAY_MAX)
        for k in ("k_v", "F_c", "F_hyst", "F_offset"):
            if k in b:
                p[k] = b[k] if k == "F_offset" else max(b[k], 0.0)
        if "stribeck_friction" in e:
            p["F_s"] = p["F_c"] + max(b.get("dF_s", 0.0), 0.0)
            p["v_s"] = th["v_s"]
        if "hysteresis" in e:
            p["x_hyst"] = th["x_hyst"]
        if "inertia" in e:
            p["m_rack"] = max(b.get("m_rack", 0.0), 0.0)
        inputs = self._inputs(th)
        if v == "viscous":
            if "asymmetric_damping" in e:
                p["c_rebound"] = max(b.get("c_rebound", 0.0), 0.0)
                p["c_jounce"] = max(b.get("c_jounce", 0.0), 0.0)
            else:
                p["c_rebound"] = p["c_jounce"] = max(b.get("c", 0.0), 0.0)
            return p, inputs
        if "k_e" in b:
            p["k_e"] = max(b["k_e"], 1e-12)
        if "inductance" in e:
            p["L"] = th["tau_L"] * (p["R_internal"] + self.R_load)
        if self.contact:
            m1 = max(b.get("m_1", 0.0), 1e-9)
            p["m_rack"] = max(b.get("m_rack", 0.0), 0.0)
            p["J_G"] = 0.0
            set_mass(v, p, m1)
            w = 2 * math.pi * th["f_contact"]
            p["K_b"], p["C_b"] = m1 * w * w, 2 * ZETA_CONTACT * w * m1
            p["B"] = th.get("B", 0.0)
            damp = m1 / th["tau_1"]
        elif v == "rack_pinion":
            m_eq = max(b.get("m_eq", 0.0), 0.0)
            if m_eq < p["m_rack"]:
                p["m_rack"] = m_eq
            set_mass(v, p, m_eq - p["m_rack"])
            p["k_t"] = max(b.get("k_t", 0.0), 1e-12) / p["k_e"]
            return p, inputs
        elif self.clutch:
            m_s = max(b.get("m_s", 0.0), 1e-9)
            set_mass(v, p, m_s)
            w = 2 * math.pi * th["f_clutch"]
            p["K_c"], p["C_c"] = m_s * w * w, 2 * ZETA_CLUTCH * w * m_s
            p["d_clutch"] = th.get("d_clutch", 0.0)
            damp = m_s / th["tau_s"]
        else:
            c_g = max(b.get("c_g", 0.0), 1e-9)
            set_mass(v, p, th["tau_s"] * c_g)
            damp = c_g
        p["k_t"] = 1.0
        p["k_t"] = damp / input_damping(v, p, self.R_load)
        return p, inputs

    # ---- physical parameters --------------------------------------------------
    def physical(self, th, beta):
        """Named parameters of a fit: the FMU's, plus the lumped ones they give.

        Parameters
        ----------
        th : dict
            Nonlinear parameters.
        beta : dict
            Linear coefficients.

        Returns
        -------
        dict
            FMU parameters of the effects (``F_c``, ``L``, ``B``, ``K_b``, ...),
            the inputs that differ from their start (``R_jounce``), and the
            lumped quantities of the baseline (``m_eq``, ``C_eq``, ``k_V``,
            ``m_s``, ``c_g``, ``tau_s``), all through the FMU parameters.
        """
        p, inputs = self.fmu(th, beta)
        e = self.effects
        v = self.variant
        out = {}
        if v == "viscous":
            if "asymmetric_damping" in e:
                out.update(c_rebound=p["c_rebound"], c_jounce=p["c_jounce"])
            else:
                out["c"] = p["c_rebound"]
        else:
            damp, out["k_V"] = input_gains(v, p, self.R_load)
            mass = reflected_mass(v, p)
            out.update(k_e=p["k_e"], k_t=p["k_t"], J_m=p["J_m"])
            if is_mmr(v):
                out.update(m_s=mass, c_g=damp, tau_s=mass / damp if damp > 0 else math.inf)
            elif self.contact:
                out.update(m_1=mass, c_1=damp, m_eq=mass + p["m_rack"], m_rack=p["m_rack"],
                           C_eq=damp, tau_1=th["tau_1"])
            else:
                out.update(m_eq=mass + p["m_rack"], C_eq=damp)
        for k in ("m_rack", "k_v", "F_c", "F_hyst", "F_offset"):
            if k in beta:
                out[k] = p[k]
        if "stribeck_friction" in e:
            out.update(F_c=p["F_c"], F_s=p["F_s"], v_s=p["v_s"])
        if "hysteresis" in e:
            out["x_hyst"] = p["x_hyst"]
        if "inductance" in e:
            out.update(L=p["L"], tau_L=th["tau_L"])
        if "sensor_delay" in e:
            out["t_delay"] = p["t_delay"]
        if "asymmetric_damping" in e and v != "viscous":
            out["R_jounce"] = inputs["R_jounce"]
        if self.contact:
            out.update(K_b=p["K_b"], C_b=p["C_b"], B=p["B"])
        if self.clutch:
            out.update(K_c=p["K_c"], C_c=p["C_c"], d_clutch=p["d_clutch"])
        return out

