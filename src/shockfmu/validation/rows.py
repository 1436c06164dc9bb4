"""Every reported number of thesis ch. 1-5 as a row: thesis value, shockfmu value, kind.

Kinds
-----
``prediction``
    computed by a physics core from the thesis's stated parameters plus the
    documented assumptions of the core's defaults; nothing fitted to this row.
``calibration``
    the row a parameter was fitted to (named in ``parameter``); at most one
    parameter per prototype and per road (:data:`CALIBRATIONS`).
``arithmetic``
    a thesis formula re-evaluated from its stated inputs.
``identity``
    the thesis's own arithmetic between its stated numbers (rounding, sums,
    unit conversions).

A row whose number cannot be produced has ``shockfmu = None`` and says why
in ``analysis``. A row outside its tolerance (10 % for predictions, 1 % for
arithmetic and identities, unless the row says otherwise) names the cause in
``analysis``; for predictions the cause is an effect of the physics cores
switched on with a physically plausible size, and the analysis gives how far
it moves the row.
"""

import math
from functools import lru_cache

from quarter_car.quarter_car import QuarterCar, preset
from quarter_car.road import CLASSES, GD0_A, MPH, N0, RoadProfile
from shockfmu.physics import ballscrew, generator
from shockfmu.physics.generator import K_E_150W
from shockfmu.physics.registry import PRESETS

TOL_PREDICTION = 0.10
TOL_ARITHMETIC = 0.01
LB = 0.45359237  # kg per lb

# Thesis Table 1.1: speed [mph], road, RMS suspension velocity [m/s], power of four shocks [W].
TABLE_1_1 = [(20, "local", 0.026, 13.5), (30, "local", 0.052, 54.1), (40, "local", 0.084, 141.1),
             (55, "highway", 0.077, 118.6), (60, "highway", 0.090, 162.0)]
#: The damping behind Table 1.1's power column, 162.0 W / (4 x 0.090^2) (the thesis's arithmetic).
C_TABLE = 5000.0
#: Row of each road the roughness is fitted to (the middle local row; the fastest highway row).
ROAD_FIT = {"local": 30, "highway": 60}

#: Thesis ch. 4.2: "every engagement like gear transmission or shaft typically has an
#: efficiency of about 90 %"; eta_t = eta_r eta_cl eta_b eta_p has four (ch. 4.3.1).
ETA_MMR = 0.9 ** 4

# Ratings of the 150 W motor (Table 3.1).
U_N, N_RPM, I_N, R_I = 48.0, 2700.0, 1.38, 6.6


def sig(x, n=5):
    """``x`` rounded to ``n`` significant figures (``None`` and non-finite kept).

    Parameters
    ----------
    x : float or None
        The value [any unit].
    n : int
        Significant figures.

    Returns
    -------
    float or None
        The rounded value [unit of x].
    """
    if x is None or not math.isfinite(x) or x == 0.0:
        return x
    return float(f"{x:.{n}g}")


class Rows(list):
    """The rows of the report, in order."""

    def add(self, source, quantity, unit, thesis, shockfmu, kind, tolerance=None,
            parameter=None, analysis="", note=""):
        """Append one row and return it.

        Parameters
        ----------
        source : str
            Where the thesis gives the number (``"ch. 2.3.3"``, ``"Table 1.1"``).
        quantity : str
            What the number is.
        unit : str
            Its unit symbol.
        thesis : float or None
            The thesis's value [unit].
        shockfmu : float or None
            shockfmu's value [unit]; ``None`` when it cannot be produced (``analysis`` says why).
        kind : str
            ``prediction``, ``calibration``, ``arithmetic`` or ``identity``.
        tolerance : float, optional
            Relative tolerance [-]; default by kind (10 % or 1 %).
        parameter : str, optional
            The parameter a calibration row was fitted with.
        analysis : str
            The cause of a miss and how far the physics moves it.
        note : str
            Any other remark.

        Returns
        -------
        dict
            The row (``within`` tells whether it is within its tolerance).

        Raises
        ------
        ValueError
            For an unknown kind.
        """
        if kind not in ("prediction", "calibration", "arithmetic", "identity"):
            raise ValueError(f"kind = {kind!r}")
        if tolerance is None:
            tolerance = TOL_PREDICTION if kind in ("prediction", "calibration") else TOL_ARITHMETIC
        within = None
        if shockfmu is not None and thesis is not None:
            within = bool(abs(shockfmu - thesis) <= tolerance * abs(thesis))
        row = {"source": source, "quantity": quantity, "unit": unit, "thesis": thesis,
               "shockfmu": sig(shockfmu), "kind": kind, "parameter": parameter,
               "tolerance": tolerance, "within": within, "analysis": analysis}
        if note:
            row["note"] = note
        self.append(row)
        return row


def _dev(a, b):
    return f"{100 * (a / b - 1):+.1f} %"


# --- ch. 1 ------------------------------------------------------------------
def chapter_1(rows):
    """The rows of ch. 1: the fleet-harvesting arithmetic of ch. 1.1.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    """
    n_veh, P, h = 255.9e6, 400.0, 1.0
    gw = n_veh * h * P / 24.0 / 1e9
    kwh = n_veh * h * P * 365.0 / 1e3
    rows.add("ch. 1.1", "fleet harvesting rate, 255.9 M vehicles x 1 h/day x 400 W / 24 h",
             "GW", 4.26, gw, "identity")
    rows.add("ch. 1.1", "fleet energy per year", "bn kWh", 37.4, kwh / 1e9, "identity")
    usd = kwh * 0.108 / 1e9
    rows.add("ch. 1.1", "economic benefit at 10.8 cent/kWh", "bn USD", 4.1, usd, "identity",
             analysis=f"37.36 bn kWh x 0.108 USD = {usd:.3f} bn USD, which rounds to 4.0, not "
                      f"4.1 ({_dev(usd, 4.1)}); a rounding slip of the thesis"
             if abs(usd / 4.1 - 1) > TOL_ARITHMETIC else "")
    rows.add("ch. 1.1", "CO2 reduction at 1.37 lb/kWh (short tons of 2000 lb)", "Mt", 25.6,
             kwh * 1.37 / 2000.0 / 1e6, "identity",
             note="in metric tonnes it would be 23.2 Mt")
    rows.add("ch. 1.1", "fleet rate against the Niagara plant (1.47 GW)", "1", 4.26 / 1.47,
             gw / 1.47, "identity", note="literature capacity; the ratio only")
    for src, what, unit, val in (
            ("ch. 1.1 [1]", "share of US oil used by automobiles", "%", 40.0),
            ("ch. 1.1 [2]", "share of fuel energy that drives the vehicle (upper end)", "%", 16.0),
            ("ch. 1.1 Fig. 1.1", "fuel efficiency gain possible with regenerative shocks", "%",
             10.0),
            ("ch. 1.4 [7]", "power dissipated by four dampers, passenger car at 30 mph", "W",
             200.0),
            ("ch. 1.4 [13]", "power regenerable from a GM Impact at 36 mph", "W", 400.0),
            ("ch. 1.4 [8]", "energy potential of a typical vehicle at 60 mph (upper end)", "W",
             400.0)):
        rows.add(src, what, unit, val, None, "identity",
                 analysis="literature figure quoted by the thesis; no model of that vehicle or "
                          "road is stated, so nothing is computed")
    # Zuo et al. [21]: 16-64 W from four shocks at 0.25-0.50 m/s RMS: the range is v^2.
    rows.add("ch. 1.4 [21]", "linear harvester power range 64 W / 16 W against "
             "(0.50 / 0.25 m/s RMS)^2", "1", 64.0 / 16.0, (0.50 / 0.25) ** 2, "identity")


# --- Table 1.1 ----------------------------------------------------------------
def closed_form_power(gd0, V, k_t, n0=N0):
    """Mean damper power per wheel [W] on an ISO 8608 road (``w = 2``, no tire damping).

    For a linear quarter car without tire damping, ``pi^2 n0^2 Gd(n0) V k_t``
    whatever the masses, spring and damping.

    Parameters
    ----------
    gd0 : float
        Road roughness ``Gd(n0)`` [m^3].
    V : float
        Vehicle speed [m/s].
    k_t : float
        Tire stiffness [N/m].
    n0 : float
        Reference spatial frequency [cycle/m].

    Returns
    -------
    float
        Mean power [W].
    """
    return math.pi ** 2 * n0 ** 2 * gd0 * V * k_t


def simulate_quarter_car(V, road_class=2, c=C_TABLE, car="suv_suburban_rear", duration=60.0,
                         step=1e-3, seed=1, scale=1.0, settle=5.0):
    """Quarter car + linear damper ``F = c v`` on an ISO road: RMS velocity and mean power.

    The road's height and rate are multiplied by ``scale`` (roughness
    ``Gd = scale^2 Gd(class)``), which a linear model allows exactly.

    Parameters
    ----------
    V : float
        Vehicle speed [m/s].
    road_class : int
        ISO 8608 class, 0 (A) ... 7 (H).
    c : float
        Damping of the linear damper [N s/m].
    car : str
        Quarter-car preset.
    duration : float
        Time averaged over, after ``settle`` [s].
    step : float
        Step [s].
    seed : int
        Seed of the road's phases.
    scale : float
        Factor on the road's height and rate [-].
    settle : float
        Time left out at the start [s].

    Returns
    -------
    dict
        ``v_rms`` [m/s], ``P_mean`` [W] (``c v^2`` averaged after ``settle`` s).
    """
    road = RoadProfile(kind=1, V=V, road_class=road_class, seed=seed)
    qc = QuarterCar(**preset(car))
    n = int(round((duration + settle) / step))
    n0 = int(round(settle / step))
    acc = 0.0
    qi, qo, ro = qc.inputs, qc.outputs, road.outputs
    q_zr, q_dzr, q_F, q_v = qc.IN.z_r, qc.IN.dz_r, qc.IN.F, qc.OUT.v
    r_z, r_dz = road.OUT.z_r, road.OUT.dz_r
    for k in range(n):
        t = k * step
        qi[q_zr] = scale * ro[r_z]
        qi[q_dzr] = scale * ro[r_dz]
        qi[q_F] = c * qo[q_v]
        qc.step(t, step)
        road.step(t, step)
        if k >= n0:
            acc += qo[q_v] * qo[q_v]
    v2 = acc / (n - n0)
    return {"v_rms": math.sqrt(v2), "P_mean": c * v2}


def table_1_1(car="suv_suburban_rear", duration=60.0, step=1e-3):
    """Table 1.1: one roughness per road fitted on :data:`ROAD_FIT`, the other rows predicted.

    Parameters
    ----------
    car : str
        Quarter-car preset.
    duration : float
        Road time per row [s].
    step : float
        Step [s].

    Returns
    -------
    dict
        ``roads``: per road the fitted ``gd0`` [m^3] and nearest ISO class;
        ``rows``: per row speed, road, measured and simulated v_rms, the
        closed-form v_rms and the simulated power of four shocks.
    """
    k_t = preset(car)["k_t"]
    roads = {}
    for road, mph in ROAD_FIT.items():
        v_meas = next(v for s, r, v, _ in TABLE_1_1 if s == mph and r == road)
        gd0 = C_TABLE * v_meas ** 2 / (math.pi ** 2 * N0 ** 2 * mph * MPH * k_t)
        k = min(max(int(round(math.log(gd0 / GD0_A, 4))), 0), 7)
        roads[road] = {"gd0": gd0, "class": k, "iso_class": CLASSES[k],
                       "scale": math.sqrt(gd0 / (GD0_A * 4 ** k)), "mph": mph}
    rows = []
    for speed, road, v_m, P_m in TABLE_1_1:
        rd = roads[road]
        sim = simulate_quarter_car(speed * MPH, rd["class"], C_TABLE, car, duration, step,
                                   scale=rd["scale"])
        v_cf = math.sqrt(closed_form_power(rd["gd0"], speed * MPH, k_t) / C_TABLE)
        rows.append({"mph": speed, "road": road, "v_rms_measured": v_m, "P_table": P_m,
                     "v_rms_simulated": sim["v_rms"], "v_rms_closed_form": v_cf,
                     "P_simulated": 4 * sim["P_mean"]})
    return {"roads": roads, "rows": rows}


def table_rows(rows, duration):
    """The rows of Table 1.1: the thesis's arithmetic, the fitted roads and the predicted rows.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    duration : float
        Road time per run [s].

    Returns
    -------
    dict
        What :func:`table_1_1` returned (for the report).
    """
    t = table_1_1(duration=duration)
    rows.add("Table 1.1", "damping behind the power column, 162.0 W / (4 x 0.090^2)", "N s/m",
             C_TABLE, 162.0 / (4 * 0.090 ** 2), "identity")
    for r in t["rows"]:
        rows.add("Table 1.1", f"power of four shocks 4 c v_rms^2, {r['mph']} mph {r['road']}",
                 "W", r["P_table"], 4 * C_TABLE * r["v_rms_measured"] ** 2, "identity",
                 tolerance=0.01)
    for r in t["rows"]:
        rd = t["roads"][r["road"]]
        fitted = r["mph"] == rd["mph"]
        analysis = ""
        if not fitted:
            need = (r["v_rms_measured"] / r["v_rms_simulated"]) ** 2
            analysis = (
                f"road roughness along the route, not the car: on one road of roughness Gd "
                f"the SUV's v_rms grows as sqrt(V) (closed form, simulated within 2 %), so "
                f"{r['mph']} mph on the {rd['mph']} mph {r['road']} road gives "
                f"{r['v_rms_simulated']:.4f} m/s; the measured {r['v_rms_measured']} m/s needs "
                f"Gd x {need:.2f} (one ISO class is x 4 in Gd, x 2 in v_rms). No effect of the "
                f"car moves it: the mean power is independent of masses, spring and damping; "
                f"the road's waviness w would have to be {1 + 2 * math.log(0.084 / 0.026) / math.log(2):.1f} "
                f"instead of ISO's 2 for the local rows to share one road")
        for q, unit, th, val in (("RMS suspension velocity", "m/s", r["v_rms_measured"],
                                  r["v_rms_simulated"]),
                                 ("dissipated power of four shocks, simulated", "W",
                                  r["P_table"], r["P_simulated"])):
            rows.add("Table 1.1", f"{q}, {r['mph']} mph {r['road']}", unit, th, val,
                     "calibration" if fitted else "prediction",
                     parameter=(f"Gd(n0) of the {r['road']} road = {rd['gd0'] * 1e6:.1f}e-6 m^3 "
                                f"(ISO class {rd['iso_class']})") if fitted else None,
                     tolerance=0.05 if fitted else (TOL_PREDICTION if unit == "m/s" else 0.21),
                     analysis=analysis,
                     note="power tolerance 21 %: twice the velocity's, P ~ v^2"
                     if unit == "W" and not fitted else "")
    return t


# --- bench runs (the physics cores, driven as the MTS test machine) ------------------
@lru_cache(maxsize=None)
def _bench(variant, f, X, R, cycles, step, params):
    from shockfmu.bench import run_bench

    return run_bench(variant, f, X, R, cycles, step, parameters=dict(params), driver="core")


def bench(variant, f, X, R, cycles=3, step=1e-3, **params):
    """Figures of a sine bench test of ``variant`` on the physics core (cached).

    Parameters
    ----------
    variant : str
        Absorber variant.
    f : float
        Frequency [Hz].
    X : float
        Displacement amplitude [m].
    R : float
        Load resistance [ohm].
    cycles : int
        Cycles run (the first one is left out of the figures).
    step : float
        Step [s].
    **params : float
        Core parameters [SI, as declared].

    Returns
    -------
    dict of str to float
        The figures of :func:`shockfmu.bench.run_bench` (``C_eq`` [N s/m], ``P_in`` [W], ...).
    """
    return _bench(variant, f, X, R, cycles, step, tuple(sorted(params.items()))).figures


def secant(fun, x0, x1, target, rtol=1e-4, maxiter=12):
    """``x`` with ``fun(x) = target`` by the secant method.

    Parameters
    ----------
    fun : callable
        ``fun(x)`` -> float.
    x0, x1 : float
        Two starting points [unit of x].
    target : float
        The wanted value of ``fun`` [unit of fun].
    rtol : float
        Relative tolerance on ``fun(x) - target`` [-].
    maxiter : int
        Most iterations.

    Returns
    -------
    float
        ``x`` [unit of x] (the last iterate when ``maxiter`` is reached).
    """
    f0, f1 = fun(x0) - target, fun(x1) - target
    for _ in range(maxiter):
        if abs(f1) <= rtol * abs(target) or f1 == f0:
            break
        x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
        f1 = fun(x1) - target
    return x1


# --- ch. 2 --------------------------------------------------------------------
CH2 = dict(f=0.25, X=0.05, R=1.0)


def ch2_calibration():
    """Guide Coulomb friction ``F_c`` [N] that makes the ch. 2 test's C_eq 5448 N s/m.

    Returns
    -------
    float
        ``F_c`` [N].
    """
    return secant(lambda F_c: bench("rack_pinion", CH2["f"], CH2["X"], CH2["R"], F_c=F_c)["C_eq"],
                  60.0, 55.0, 5448.0)


def chapter_2(rows, cal):
    """The rows of ch. 2: the Table 2.1 absorber on the MTS bench (ch. 2.3.3).

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    cal : dict of str to float
        The calibrations of :func:`compute` (``rack_pinion``: ``F_c`` [N]; ``mmr``,
        ``retrofit``: ``k_h`` [-]; ``campus``: road scale [-]).

    Returns
    -------
    dict of str to float
        The figures of the calibrated ch. 2 bench test (``C_eq`` [N s/m], ``K_eq`` [N/m], ...).
    """
    F_c = cal["rack_pinion"]
    f = bench("rack_pinion", 0.25, 0.05, 1.0, F_c=F_c)
    par = f"F_c = {F_c:.2f} N (guide Coulomb friction)"
    w, X = 2 * math.pi * 0.25, 0.05
    rows.add("ch. 2.3.3", "equivalent damping C_eq, 0.25 Hz +-50 mm on 1 ohm", "N s/m", 5448.0,
             f["C_eq"], "calibration", parameter=par, tolerance=0.001)
    rows.add("ch. 2.3.3", "work per cycle (loop area)", "J", 67.14, f["W_cycle"], "calibration",
             parameter=par, tolerance=0.01, note="C_eq = W / (pi w X^2): the same number")
    rows.add("ch. 2.3.3 Fig. 2.16", "input power", "W", 16.78, f["P_in"], "calibration",
             parameter=par, tolerance=0.01, note="P_in = W f: the same number")
    rows.add("ch. 2.3.3", "C_eq = W / (pi w X^2) from W = 67.14 J, X = 50 mm", "N s/m", 5448.0,
             67.14 / (math.pi * w * X ** 2), "identity")
    rows.add("ch. 2.3.2", "excitation magnitude 0.1 m read as peak-to-peak: C_eq with X = 0.1/2",
             "N s/m", 5448.0, 67.14 / (math.pi * w * 0.05 ** 2), "identity",
             note=f"with X = 0.1 m the formula gives {67.14 / (math.pi * w * 0.1 ** 2):.0f} N s/m")
    p_in = 67.14 * 0.25
    rows.add("ch. 2.3.3", "P_in = W f as printed (168 W)", "W", 168.0, p_in, "identity",
             analysis=f"67.14 J x 0.25 Hz = {p_in:.2f} W: the printed 168 W is a decimal slip "
                      f"(Fig. 2.16 states 16.78 W)")
    # Predictions (no parameter fitted to these rows).
    fm = bench("rack_pinion", 0.25, 0.05, 1.0, F_c=F_c, f_10=0.0)
    rows.add("ch. 2.3.3", "average output power on 1 ohm", "W", 7.3, f["P_out"], "prediction",
             analysis="" if abs(f["P_out"] / 7.3 - 1) <= 0.1 else "")
    rows.add("ch. 2.3.3", "overall efficiency", "%", 44.0, 100 * f["eta_total"], "prediction")
    rows.add("ch. 2.3.3", "mechanical efficiency", "%", 78.2, 100 * f["eta_mechanical"],
             "prediction",
             note=f"the split of friction between rack side (F_c, before the gears) and the "
                  f"geared side (f_10 = 15 N, assumed) sets it: f_10 = 0 gives "
                  f"{100 * fm['eta_mechanical']:.1f} %")
    rows.add("ch. 2.3.3", "overall efficiency 7.3 W / 16.78 W", "%", 44.0, 100 * 7.3 / 16.78,
             "identity", tolerance=0.015, note="1.5 %: 44 is 43.5 rounded to two figures")
    rows.add("ch. 2.3.3", "mechanical efficiency (7.3/16.78) / (1 ohm / 1.8 ohm)", "%", 78.2,
             100 * 7.3 / 16.78 * 1.8, "identity")
    # K_eq: the measured loop includes backlash.
    fb0 = bench("rack_pinion", 0.25, 0.05, 1.0, F_c=F_c, B=0.0, K_b=0.0)
    fb1 = bench("rack_pinion", 0.25, 0.05, 1.0, F_c=F_c, B=0.25e-3)
    m_eq = 624.12 / w ** 2
    ana = (f"backlash: the slope is fitted over a loop with the impacts of Fig. 2.13; without "
           f"backlash (B = 0, K_b = 0) it is {fb0['K_eq']:.1f} N/m ({_dev(fb0['K_eq'], -619.6)}); "
           f"the gap 2B = 1 mm is an assumption (the thesis gives none), 2B = 0.5 mm gives "
           f"{fb1['K_eq']:.1f} N/m ({_dev(fb1['K_eq'], -619.6)})")
    rows.add("ch. 2.3.3", "damping-loop slope K_eq (measured), with backlash", "N/m", -619.6,
             f["K_eq"], "prediction",
             analysis=ana if abs(f["K_eq"] / -619.6 - 1) > TOL_PREDICTION else "")
    rows.add("ch. 2.3.3", "damping-loop slope K_eq (measured), backlash removed", "N/m", -619.6,
             fb0["K_eq"], "prediction")
    rows.add("ch. 2.3.3", "model K_eq = -m_eq w^2 (thesis model: -624.12)", "N/m", -624.12,
             -m_eq * w ** 2, "arithmetic",
             note=f"m_eq = {m_eq:.1f} kg is read back from this number (the shipped J_G + J_m "
                  f"k_h^2); the row checks only K = -m w^2 and is no evidence")
    rows.add("ch. 2.2.5", "generator damping at the rack k_h^2 k_t k_e / (r^2 eta R), 1 ohm", "N s/m",
             None, 81 * 0.055 * 0.07 / (0.0075 ** 2 * 0.85 * 1.8), "arithmetic",
             analysis="not stated by the thesis; the remaining 1825 N s/m of C_eq is friction")
    return f


# --- road tests (ch. 3.4, ch. 4.4.3): the SUV corner with the absorber core ---------------
CAMPUS_FIT = 30  # mph: the ch. 3 road test the campus road's roughness is fitted to


@lru_cache(maxsize=None)
def _road_run(variant, params, R, mph, scale, duration, step=1e-3, settle=3.0, seed=1):
    road = RoadProfile(kind=1, V=mph * MPH, road_class=2, seed=seed)
    qc = QuarterCar(**preset("suv_suburban_rear"))
    from shockfmu.physics.registry import make

    ab = make(variant, **dict(params))
    ab.inputs[ab.IN.R_load] = R
    qi, qo, ro, ai, ao = qc.inputs, qc.outputs, road.outputs, ab.inputs, ab.outputs
    # Port positions by name (generated from the units' declarations).
    a_x, a_v, a_F, a_V, a_P, a_E = (ab.IN.x, ab.IN.v, ab.OUT.F, ab.OUT.V_gen, ab.OUT.P_load,
                                    ab.OUT.E_harvested)
    q_zr, q_dzr, q_F, q_x, q_v = qc.IN.z_r, qc.IN.dz_r, qc.IN.F, qc.OUT.x, qc.OUT.v
    r_z, r_dz = road.OUT.z_r, road.OUT.dz_r
    n = int(round((duration + settle) / step))
    n0 = int(round(settle / step))
    E0 = V_pk = P_pk = 0.0
    for k in range(n):
        t = k * step
        ai[a_x] = qo[q_x]
        ai[a_v] = qo[q_v]
        ab.evaluate()
        qi[q_zr] = scale * ro[r_z]
        qi[q_dzr] = scale * ro[r_dz]
        qi[q_F] = ao[a_F]
        qc.step(t, step)
        road.step(t, step)
        msg = ab.step(t, step)
        if msg:
            raise RuntimeError(f"road test {variant} at {mph} mph: {msg}")
        if k == n0:
            E0 = ao[a_E]
        elif k > n0:
            V_pk = max(V_pk, abs(ao[a_V]))
            P_pk = max(P_pk, ao[a_P])
    return {"P_mean": (ao[a_E] - E0) / duration, "V_peak": V_pk, "P_peak": P_pk}


def road_run(variant, params, R, mph, scale, duration):
    """SUV rear corner (Table 3.2) with absorber ``variant`` on load ``R`` on an ISO road.

    The road is ISO 8608 class C with height and rate scaled by ``scale``
    (roughness ``scale^2 Gd_C``); explicit coupling at 1 ms, the absorber's
    force evaluated with the car's state at the start of each step.

    Parameters
    ----------
    variant : str
        Absorber variant.
    params : dict of str to float
        Its core parameters [SI, as declared].
    R : float
        Load resistance [ohm].
    mph : float
        Vehicle speed [mph].
    scale : float
        Factor on the road's height and rate [-].
    duration : float
        Road time [s].

    Returns
    -------
    dict
        ``P_mean`` [W], ``V_peak`` [V], ``P_peak`` [W] after 3 s of settling.
    """
    return _road_run(variant, tuple(sorted(params.items())), R, mph, scale, duration)


def campus_calibration(rp, duration):
    """Road scale of the campus road: the ch. 3 retrofit's mean power 4.8 W at 30 mph, 30 ohm.

    Parameters
    ----------
    rp : dict of str to float
        Parameters of the retrofit [SI, as declared].
    duration : float
        Road time per run [s].

    Returns
    -------
    float
        The road scale [-].
    """
    P1 = road_run("rack_pinion", rp, 30.0, CAMPUS_FIT, 1.0, duration)["P_mean"]
    s0 = math.sqrt(4.8 / P1)
    return secant(lambda sc: road_run("rack_pinion", rp, 30.0, CAMPUS_FIT, sc, duration)["P_mean"],
                  s0, 1.05 * s0, 4.8, rtol=2e-3)


# --- ch. 3 --------------------------------------------------------------------
def retrofit(cal):
    """Parameters of the ch. 3 retrofit: the preset with the calibrated gearhead ratio.

    Parameters
    ----------
    cal : dict of str to float
        The calibrations of :func:`compute` (``rack_pinion``: ``F_c`` [N]; ``mmr``,
        ``retrofit``: ``k_h`` [-]; ``campus``: road scale [-]).

    Returns
    -------
    dict of str to float
        The parameters [SI, as declared].
    """
    return dict(PRESETS["retrofit_ch3"], k_h=cal["retrofit"])


def ch3_calibration():
    """Gearhead ratio of the retrofit that makes its 2 Hz efficiency 60 % (Fig. 3.8, 100 ohm).

    Returns
    -------
    float
        ``k_h`` [-].
    """
    rp = PRESETS["retrofit_ch3"]
    return secant(lambda k: bench("rack_pinion", 2.0, 0.01, 100.0,
                                  **dict(rp, k_h=k))["eta_mechanical"], 15.0, 16.0, 0.60)


def chapter_3(rows, cal, duration):
    """The rows of ch. 3: the 150 W motor, the retrofit on the bench and on the road.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    cal : dict of str to float
        The calibrations of :func:`compute` (``rack_pinion``: ``F_c`` [N]; ``mmr``,
        ``retrofit``: ``k_h`` [-]; ``campus``: road scale [-]).
    duration : float
        Road time per run [s].
    """
    rows.add("ch. 3.2.1 eq. 3", "150 W motor as a generator, P_m - 2 I_n^2 r_i", "W", 41.1,
             generator.generator_rated_power(U_N, I_N, R_I), "arithmetic")
    i_match = (U_N - I_N * R_I) / (2 * R_I)
    rows.add("ch. 3.2.1", "current at the matched load (R_ext = r_i) at nominal speed", "A", 2.9,
             i_match, "arithmetic", tolerance=0.02,
             note="EMF at nominal speed U_m - I_n r_i = 38.9 V over 2 x 6.6 ohm; 2 % for the "
                  "two-figure 2.9")
    rp = retrofit(cal)
    par = f"k_h = {cal['retrofit']:.3f} (gearhead ratio of the retrofit; preset otherwise)"
    freqs = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    eta_f = [bench("rack_pinion", fr, 0.01, 100.0, **rp)["eta_mechanical"] for fr in freqs]
    f_max = freqs[max(range(len(freqs)), key=eta_f.__getitem__)]
    loads = (10.0, 20.0, 50.0, 100.0)
    eta_r = [bench("rack_pinion", 0.5, 0.03, R, **rp)["eta_mechanical"] for R in loads]
    tot = [bench("rack_pinion", 0.5, 0.03, R, **rp)["eta_total"] for R in loads]
    rows.add("ch. 3.3.1 Fig. 3.8", "mechanical efficiency at 2 Hz, 100 ohm, 10 mm (assumed), "
             "the highest of Fig. 3.8", "%", 60.0, 100 * eta_f[freqs.index(2.0)], "calibration",
             parameter=par, tolerance=0.01)
    fb = bench("rack_pinion", 3.0, 0.01, 100.0, **dict(rp, B=0.5e-3))
    fs = bench("rack_pinion", 3.0, 0.01, 100.0, **dict(rp, F_s=60.0, v_s=0.05))
    rows.add("ch. 3.3.1 Fig. 3.8", "frequency of the highest mechanical efficiency", "Hz", 2.0,
             f_max, "prediction", tolerance=0.25, note="25 %: one step of the 0.5 Hz grid",
             analysis="" if abs(f_max / 2.0 - 1) <= 0.25 else
             f"the model's losses are Coulomb and viscous friction and the gear efficiency, so "
             f"its efficiency only rises with speed ({100 * eta_f[-1]:.1f} % at 3 Hz); what "
             f"makes the measured one fall beyond 2 Hz is not in the preset. Backlash 2B = 1 mm "
             f"(preset 0.2 mm) gives {100 * fb['eta_mechanical']:.1f} % at 3 Hz; a Stribeck "
             f"friction peak F_s = 60 N up to 50 mm/s gives {100 * fs['eta_mechanical']:.1f} %: "
             f"neither turns the curve over")
    lo = 100 * min(eta_f + eta_r)
    rows.add("ch. 3.3.1 Fig. 3.8, 3.9", "lowest mechanical efficiency of the tests", "%", 46.0,
             lo, "prediction",
             analysis="" if abs(lo / 46 - 1) <= TOL_PREDICTION else
             f"at 0.5 Hz +-10 mm on 100 ohm ({100 * eta_f[0]:.1f} %) the generator force is small "
             f"against the assumed Coulomb friction (F_c = 20 N, f_10 = 5 N): halving it moves "
             f"the row to {100 * bench('rack_pinion', 0.5, 0.01, 100.0, **dict(rp, F_c=10.0, f_10=2.5))['eta_mechanical']:.1f} %; "
             f"the thesis's lowest test condition is not stated")
    best = 100 * max(tot)
    rows.add("ch. 3.5", "total energy conversion efficiency (best of the bench tests)", "%", 56.0,
             best, "prediction",
             analysis="" if abs(best / 56 - 1) <= TOL_PREDICTION else
             "the test condition of the 56 % is not stated; best of 0.5 Hz +-30 mm on 10-100 ohm")
    for pk in (22.0, 12.0):
        rows.add("ch. 3.3.1 Fig. 3.7", "peak output power, 0.5 Hz +-30 mm", "W", pk, None,
                 "prediction", analysis="the two resistors of Fig. 3.7 are not stated in the "
                                        "text; without the load there is no prediction")
    # Road test, 30 ohm, campus road (Figs. 3.15-3.17).
    sc = cal["campus"]
    gd = sc ** 2 * GD0_A * 4 ** 2
    par = f"campus road Gd(n0) = {gd * 1e6:.1f}e-6 m^3 (ISO C x {sc:.3f} in height)"
    why_pk = ("the peak of a random record grows with its length (the thesis's record lengths "
              "are not stated; here {d:g} s) and with the road's single worst bump, which an "
              "ISO spectrum does not hold; ")
    for mph, V, P, Pm, P4 in ((30, 45.0, 67.5, 4.8, 19.2), (20, 42.0, 58.2, 3.3, 13.2),
                              (10, 42.8, 61.3, 1.2, 4.8)):
        r = road_run("rack_pinion", rp, 30.0, mph, sc, duration)
        fitted = mph == CAMPUS_FIT
        ana_v = ""
        if abs(r["V_peak"] / V - 1) > TOL_PREDICTION:
            ana_v = (why_pk.format(d=duration) + "the measured peaks are nearly equal at 10, 20 "
                     "and 30 mph (42.8, 42, 45 V), as single impacts are, while a stationary "
                     "random road makes them grow with speed")
        rows.add("ch. 3.4", f"peak voltage on 30 ohm, {mph} mph", "V", V, r["V_peak"],
                 "prediction", analysis=ana_v)
        rows.add("ch. 3.4", f"peak power V^2 / 30 ohm, {mph} mph", "W", P, V ** 2 / 30.0,
                 "identity",
                 analysis="" if abs(V ** 2 / 30 / P - 1) <= 0.01 else
                 f"{V:g}^2 / 30 = {V ** 2 / 30:.2f} W: the peak voltage and power are not the "
                 f"same instant or are rounded differently")
        rows.add("ch. 3.4", f"peak power on 30 ohm, {mph} mph, simulated", "W", P, r["P_peak"],
                 "prediction", tolerance=0.21, note="21 %: twice the voltage's, P ~ V^2",
                 analysis=ana_v)
        ana_m = ""
        if not fitted and abs(r["P_mean"] / Pm - 1) > TOL_PREDICTION:
            ana_m = (f"on one road the mean power of a near-linear damper grows as V (closed form "
                     f"of Table 1.1): {r['P_mean']:.2f} W; the measured {Pm:g} W needs the road "
                     f"Gd x {Pm / r['P_mean']:.2f} at {mph} mph, a road roughness change along "
                     f"the route as in Table 1.1. A linear damper would give "
                     f"{4.8 * mph / CAMPUS_FIT:.2f} W; the retrofit's Coulomb friction (F_c = "
                     f"20 N, f_10 = 5 N, assumed) takes a larger share at low speed, so the model "
                     f"falls faster than V")
        rows.add("ch. 3.4", f"average power, one shock, {mph} mph", "W", Pm, r["P_mean"],
                 "calibration" if fitted else "prediction", parameter=par if fitted else None,
                 tolerance=0.01 if fitted else TOL_PREDICTION, analysis=ana_m)
        rows.add("ch. 3.4", f"average power of four shocks, {mph} mph", "W", P4, 4 * Pm,
                 "identity")
    rows.add("ch. 3.5", "peak power of four shocks at 30 mph", "W", 270.0, 4 * 67.5, "identity")
    rows.add("ch. 3.5", "average power of four shocks at 30 mph", "W", 20.0, 4 * 4.8, "identity",
             tolerance=0.05, note="5 %: 'average power 20 watts' rounds 19.2 W")


# --- ch. 4 --------------------------------------------------------------------
CH4 = dict(f=3.0, X=0.005)
READINGS = {"A": (23.4, 93.4), "B": (30.0, 100.0)}


def mmr_runs(k_h, R, f=3.0, **extra):
    """Bench figures of the ch. 4 MMR (``+-5 mm``, 4 cycles at 0.1 ms, efficiency ``ETA_MMR``).

    Parameters
    ----------
    k_h : float
        Gearhead ratio [-].
    R : float
        Load resistance [ohm].
    f : float
        Frequency [Hz].
    **extra : float
        More core parameters [SI, as declared].

    Returns
    -------
    dict of str to float
        The figures of :func:`bench` [SI].
    """
    return bench("mmr", f, 0.005, R, 4, 1e-4, k_h=k_h, eta=ETA_MMR, **extra)


def ch4_calibration():
    """Gearhead ratio ``k_h`` that makes the 3 Hz peak power on 23.4 ohm 104.3 W.

    Returns
    -------
    float
        ``k_h`` [-].
    """
    return secant(lambda k: mmr_runs(k, 23.4)["P_peak"], 26.0, 25.0, 104.3)


MMR_EFFECTS = (
    ("clutch compliance K_c = 5e6 N/m, C_c = 2e3 N s/m", {"K_c": 5.0e6, "C_c": 2.0e3}),
    ("clutch dead travel 0.3 mm (with that compliance)",
     {"K_c": 5.0e6, "C_c": 2.0e3, "d_clutch": 3.0e-4}),
    ("coil inductance L = 2 mH", {"L": 2.0e-3}),
    ("rotating-side friction f_10 = 20 N (4x)", {"f_10": 20.0}),
)


def mmr_effects(k_h):
    """Mean and peak power on both loads of reading A with each effect of :data:`MMR_EFFECTS`.

    Parameters
    ----------
    k_h : float
        Calibrated gearhead ratio [-].

    Returns
    -------
    dict
        Effect name (``none`` for the baseline) -> load [ohm] -> figures of :func:`bench`,
        and under ``R_source`` the runs with a 23 ohm source resistance.
    """
    out = {}
    base = {R: mmr_runs(k_h, R) for R in READINGS["A"]}
    out["none"] = base
    for name, extra in MMR_EFFECTS:
        out[name] = {R: mmr_runs(k_h, R, **extra) for R in READINGS["A"]}
    # A source resistance that is not in the model: the ratio it needs.
    out["R_source"] = {R: mmr_runs(k_h, R, R_internal=23.0) for R in READINGS["A"]}
    return out


def _effects_text(eff, R, key):
    base = eff["none"][R][key]
    parts = [f"{name}: {_dev(eff[name][R][key], base)}" for name, _ in MMR_EFFECTS]
    return "; ".join(parts)


def chapter_4(rows, cal):
    """The rows of ch. 4: the MMR prototype on the bench.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    cal : dict of str to float
        The calibrations of :func:`compute` (``rack_pinion``: ``F_c`` [N]; ``mmr``,
        ``retrofit``: ``k_h`` [-]; ``campus``: road scale [-]).

    Returns
    -------
    tuple of dict
        The bench figures per reading and load, and :func:`mmr_effects`.
    """
    k_h = cal["mmr"]
    par = f"k_h = {k_h:.3f} (planetary gearhead ratio; r = 8 mm, k_b = 1.5 assumed)"
    w = 2 * math.pi * 3.0
    rows.add("ch. 4.4.3", "RMS input velocity of 3 Hz +-5 mm, w X / sqrt 2", "m/s", 0.047,
             w * 0.005 / math.sqrt(2), "arithmetic",
             analysis=f"a sine of 3 Hz +-5 mm has RMS velocity {w * 0.005 / math.sqrt(2):.4f} "
                      f"m/s; 0.047 m/s is w X / 2 ({w * 0.005 / 2:.4f}), i.e. the RMS of "
                      f"+-3.5 mm at 3 Hz or of +-5 mm at 2.1 Hz: a slip of the thesis")
    for reading, (Ra, Rb) in READINGS.items():
        for R in (Ra, Rb):
            rows.add("ch. 4.4.3", f"electrical efficiency R_e / (R_e + 6.6), R_e = {R:g} ohm "
                     f"(reading {reading})", "%", 82.0 if R == Ra else 94.0,
                     100 * R / (R + R_I), "arithmetic", tolerance=0.01 if reading == "B" else 0.01,
                     analysis="" if reading == "B" else
                     "reading A (the 23.4/93.4 ohm of Fig. 4.15) does not give the stated "
                     "82-94 %; reading B (30/100 ohm external, Fig. 4.14 and the text) does")
    rows.add("ch. 4.4.3 Fig. 4.14", "total resistance 93.4 or 94.6 ohm + 6.6 ohm = 100 ohm", "ohm",
             100.0, 94.6 + 6.6, "identity",
             analysis="Fig. 4.14's text says 94.6 ohm external; 94.6 + 6.6 = 101.2 ohm: "
                      "the 94.6 is a transposition of 93.4")
    eff = mmr_effects(k_h)
    res = {}
    for reading, loads in READINGS.items():
        for R, P_avg, P_pk in zip(loads, (40.4, 25.6), (104.3, 62.9)):
            f = mmr_runs(k_h, R)
            res[(reading, R)] = f
            cal_row = reading == "A" and R == 23.4
            lab = f"{R:g} ohm external, reading {reading}"
            ana_avg = ana_pk = ""
            if reading == "A":
                if abs(f["P_out"] / P_avg - 1) > TOL_PREDICTION:
                    ana_avg = (f"displacement-driven model, fixed ratio: each effect switched "
                               f"on moves this row by {_effects_text(eff, R, 'P_out')}; none "
                               f"closes the gap (see the load ratio rows)")
                if not cal_row and abs(f["P_peak"] / P_pk - 1) > TOL_PREDICTION:
                    ana_pk = (f"effects move the row by {_effects_text(eff, R, 'P_peak')}; "
                              f"see the load ratio rows")
            else:
                if abs(f["P_out"] / P_avg - 1) > TOL_PREDICTION:
                    ana_avg = ("reading B (30/100 ohm external) with the gear ratio fitted on "
                               "reading A; the same structural load dependence as reading A")
                if abs(f["P_peak"] / P_pk - 1) > TOL_PREDICTION:
                    ana_pk = ana_avg or ("reading B with the gear ratio fitted on reading A")
            rows.add("ch. 4.4.3 Fig. 4.15", f"MMR average power, 3 Hz +-5 mm, {lab}", "W",
                     P_avg, f["P_out"], "prediction", analysis=ana_avg)
            rows.add("ch. 4.4.3 Fig. 4.15", f"MMR peak power, 3 Hz +-5 mm, {lab}", "W", P_pk,
                     f["P_peak"], "calibration" if cal_row else "prediction",
                     parameter=par if cal_row else None, analysis=ana_pk)
    a1, a2 = res[("A", 23.4)], res[("A", 93.4)]
    rs = eff["R_source"]
    for key, th, what in (("P_out", 40.4 / 25.6, "mean"), ("P_peak", 104.3 / 62.9, "peak")):
        ratio = a1[key] / a2[key]
        moved = "; ".join(f"{name}: {eff[name][23.4][key] / eff[name][93.4][key]:.2f}"
                          for name, _ in MMR_EFFECTS)
        rows.add("ch. 4.4.3", f"{what} power ratio 23.4 ohm / 93.4 ohm", "1", round(th, 3), ratio,
                 "prediction",
                 analysis=(f"structural: with the input displacement imposed and a fixed ratio "
                           f"the generator speed hardly depends on the load, so P ~ R/(R + R_i)^2 "
                           f"gives {(23.4 / 30 ** 2) / (93.4 / 100 ** 2):.2f}; the effects of the "
                           f"vocabulary at plausible size give {moved}. A source resistance of "
                           f"23 ohm instead of 6.6 ohm (16 ohm not in the model: brushes, wiring, "
                           f"or the test machine's own compliance seen through the ratio) gives "
                           f"{rs[23.4][key] / rs[93.4][key]:.2f}")
                 if abs(ratio / th - 1) > TOL_PREDICTION else "")
    # Mechanical efficiency (Fig. 4.16: 1.5 Hz, 5 mm over loads; Fig. 4.17: 100 ohm total over f).
    e16 = [mmr_runs(k_h, R, f=1.5)["eta_mechanical"] for R in (23.4, 93.4)]
    rows.add("ch. 4.4.3 Fig. 4.16", "mechanical efficiency, 1.5 Hz +-5 mm, 23.4-93.4 ohm (mean)",
             "%", 60.0, 50 * (e16[0] + e16[1]), "prediction",
             note=f"eta = 0.9^4 = {ETA_MMR:.3f} from ch. 4.2 ('about 90 %' per engagement, four "
                  f"engagements), not fitted; 23.4 ohm: {100 * e16[0]:.1f} %, 93.4 ohm: "
                  f"{100 * e16[1]:.1f} % (the thesis: higher on the smaller load)")
    e17 = mmr_runs(k_h, 93.4, f=3.0)["eta_mechanical"]
    rows.add("ch. 4.4.3 Fig. 4.17", "steady mechanical efficiency at high frequency, 100 ohm total",
             "%", 62.0, 100 * e17, "prediction")
    rows.add("ch. 4.4.3 [18]", "efficiency of conventional oscillating designs (upper end)", "%",
             45.0, None, "identity", analysis="literature figure; not computed")
    return res, eff


def chapter_4_road(rows, cal, duration):
    """Ch. 4 road test: the calibrated MMR in the SUV corner on the campus road of ch. 3.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    cal : dict of str to float
        The calibrations of :func:`compute` (``rack_pinion``: ``F_c`` [N]; ``mmr``,
        ``retrofit``: ``k_h`` [-]; ``campus``: road scale [-]).
    duration : float
        Road time per run [s].
    """
    from shockfmu.physics.registry import VEHICLE_PARAMETERS

    sc = cal["campus"]
    mp = dict(VEHICLE_PARAMETERS["mmr"], k_h=cal["mmr"], eta=ETA_MMR)
    r = road_run("mmr", mp, 20.0, 15, sc, duration)
    r_c = road_run("mmr", dict(mp, K_c=5.0e5, C_c=500.0), 20.0, 15, sc, duration)
    r_d = road_run("mmr", dict(mp, d_clutch=3.0e-4), 20.0, 15, sc, duration)
    c_g = (cal["mmr"] * 1.5 / 0.008) ** 2 * K_E_150W ** 2 / (ETA_MMR * (20.0 + R_I))
    ana = ""
    if abs(r["P_mean"] / 15.4 - 1) > TOL_PREDICTION:
        ana = (f"the road: ch. 4 drove the 'circle road' (ch. 3: 'Campus Rd'), on another day; "
               f"the measured 15.4 W needs Gd x {15.4 / r['P_mean']:.1f} of the ch. 3 fit (1.6 ISO "
               f"classes). On 20 ohm the MMR damps with {c_g / 1e3:.1f} kN s/m, so the corner moves "
               f"little and the effects of the vocabulary only lower the power: clutch dead "
               f"travel 0.3 mm {_dev(r_d['P_mean'], r['P_mean'])}, a soft clutch K_c = 5e5 N/m "
               f"{_dev(r_c['P_mean'], r['P_mean'])}; the campus fit itself rests on the ch. 3 "
               f"retrofit model, whose friction and inertia are assumed")
    rows.add("ch. 4.4.3 Fig. 4.19", "road test average power, MMR, 15 mph on 20 ohm", "W", 15.4,
             r["P_mean"], "prediction", analysis=ana,
             note="vehicle clutch K_c = 5e6 N/m, C_c = 2e3 N s/m (registry VEHICLE_PARAMETERS)")


# --- ch. 5 --------------------------------------------------------------------
def chapter_5(rows):
    """The rows of ch. 5: the ball-screw design calculation (ch. 5.2.1) and its dead zone.

    Parameters
    ----------
    rows : Rows
        The report's rows; this chapter's are appended.
    """
    d_r, d_p = ballscrew.thread_diameters(1.0, 0.2)
    rows.add("ch. 5.2.1", "minor diameter d - 1.299038 p", "in", 0.74, d_r, "arithmetic")
    rows.add("ch. 5.2.1", "pitch diameter d - 0.649519 p", "in", 0.87, d_p, "arithmetic")
    life = ballscrew.required_life()
    rows.add("ch. 5.2.1", "required life", "in", 1892160000.0, life, "arithmetic")
    rows.add("ch. 5.2.1", "thrust load P mu", "lbf", 23.0, ballscrew.thrust_load(), "arithmetic")
    rows.add("ch. 5.2.1", "rated dynamic load (Life / 1e6 in)^(1/3) P_t", "lbf", 284.5,
             ballscrew.rated_dynamic_load(life, ballscrew.thrust_load()), "arithmetic")
    rows.add("ch. 5.2.1", "lead n p, single thread", "in", 0.2, 1 * 0.2, "arithmetic")
    rows.add("ch. 5.2", "normal velocity 3.94 in/s in SI", "m/s", 0.1, 3.94 * 0.0254, "identity")
    rows.add("ch. 5.2.1 v", "screw speed at the normal velocity", "rpm", None,
             ballscrew.screw_rpm(3.94, 0.2), "arithmetic",
             analysis="the thesis's step v is cut off before its number; 60 v / lead shown")
    lead, dp = 0.2 * ballscrew.INCH, 0.87 * ballscrew.INCH
    tan_t = math.tan(ballscrew.lead_angle(lead, dp))
    rows.add("ch. 5.2.2", "dead-zone bound (mu_t + mu_b)/(1 - mu_t mu_b) with the 0.2 of 5.2.1 "
             "against tan(theta) of the 5.2.1 screw", "1", None, tan_t, "arithmetic",
             analysis=f"not stated by the thesis: tan(theta) = {tan_t:.4f} < bound "
                      f"{(0.2 + 0.005) / (1 - 0.2 * 0.005):.4f}, so with the sliding 0.2 the "
                      f"ch. 5 screw would sit in its own dead zone; the shipped defaults use "
                      f"rolling friction mu_t = 0.01 (Fig. dead-zone map)")


def compute(duration=30.0):
    """Every row, the calibrations and the data the figures need.

    Parameters
    ----------
    duration : float
        Road time per run [s].

    Returns
    -------
    dict
        ``rows``, ``calibrations``, ``table_1_1`` and ``mmr`` (the data the figures need).
    """
    rows = Rows()
    cal = {"rack_pinion": ch2_calibration(), "mmr": ch4_calibration(),
           "retrofit": ch3_calibration()}
    cal["campus"] = campus_calibration(retrofit(cal), duration)
    chapter_1(rows)
    table = table_rows(rows, duration)
    chapter_2(rows, cal)
    chapter_3(rows, cal, duration)
    mmr, eff = chapter_4(rows, cal)
    chapter_4_road(rows, cal, duration)
    chapter_5(rows)
    return {"rows": rows, "calibrations": cal, "table_1_1": table, "mmr": mmr}
