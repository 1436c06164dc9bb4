"""Figures side by side with the thesis values they check (matplotlib object API, Agg)."""

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from shockfmu.validation import rows as R


def _save(fig, path):
    FigureCanvasAgg(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # No date or software stamp: the files are regenerated and compared. (PNG named: the
    # path may be a temporary name.)
    fig.savefig(path, dpi=90, format="png", metadata={"Software": None})
    return path


def ch2_loop(F_c, path):
    """Ch. 2 damping loop (Fig. 2.14) with backlash; the thesis's quoted loop as points.

    The thesis quotes the measured loop by its area (67.14 J, i.e. C_eq = 5448
    N s/m) and its slope (K_eq = -619.6 N/m): the points are the ellipse
    ``F = K_eq x + C_eq v`` with those two numbers.

    Parameters
    ----------
    F_c : float
        Calibrated guide friction [N].
    path : str or path-like
        The PNG file (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    res = R._bench("rack_pinion", 0.25, 0.05, 1.0, 3, 1e-3, (("F_c", F_c),))
    res0 = R._bench("rack_pinion", 0.25, 0.05, 1.0, 3, 1e-3,
                    tuple(sorted((("F_c", F_c), ("B", 0.0), ("K_b", 0.0)))))
    keep = res.t >= 1.0 / 0.25
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    ax.plot(1e3 * res.x[keep], res.signals["F"][keep], lw=1.0, label="shockfmu, backlash 2B = 1 mm")
    ax.plot(1e3 * res0.x[keep], res0.signals["F"][keep], lw=0.8, ls="--",
            label="shockfmu, no backlash")
    w, X = 2 * math.pi * 0.25, 0.05
    ph = np.linspace(0, 2 * math.pi, 17)[:-1]
    x, v = X * np.sin(ph), X * w * np.cos(ph)
    ax.plot(1e3 * x, -619.6 * x + 5448.0 * v, "ko", ms=4,
            label="thesis: C_eq 5448 N s/m, K_eq -619.6 N/m")
    ax.set_xlabel("displacement [mm]")
    ax.set_ylabel("force [N]")
    ax.set_title("ch. 2 damping loop, 0.25 Hz +-50 mm, 1 ohm (Fig. 2.14)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def ch4_efficiency(k_h, path):
    """Ch. 4 mechanical efficiency against frequency (Fig. 4.17) and load (Fig. 4.16).

    Parameters
    ----------
    k_h : float
        Calibrated gearhead ratio [-].
    path : str or path-like
        The PNG file (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    freqs = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    eta = [100 * R.mmr_runs(k_h, 93.4, f=f)["eta_mechanical"] for f in freqs]
    loads = (23.4, 43.4, 63.4, 93.4)
    eta_r = [100 * R.mmr_runs(k_h, r, f=1.5)["eta_mechanical"] for r in loads]
    fig = Figure(figsize=(9.0, 3.8))
    a1, a2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    a1.plot(freqs, eta, "-s", label="shockfmu, 100 ohm total, +-5 mm")
    a1.plot([2.5, 3.0], [62.0, 62.0], "ko", label="thesis: steady about 62 % (Fig. 4.17)")
    a1.plot([1.5], [60.0], "k^", label="thesis: about 60 % at 1.5 Hz (Fig. 4.16)")
    a1.axhspan(30, 45, color="0.85", label="thesis: conventional design 30-45 % [18]")
    a1.set_xlabel("frequency [Hz]")
    a1.set_ylabel("mechanical efficiency [%]")
    a1.set_ylim(0, 80)
    a1.legend(fontsize=7, loc="lower right")
    a1.grid(alpha=0.3)
    a2.plot([r + 6.6 for r in loads], eta_r, "-s", label="shockfmu, 1.5 Hz +-5 mm")
    a2.plot([30.0, 100.0], [60.0, 60.0], "ko", label="thesis: around 60 % (Fig. 4.16)")
    a2.set_xlabel("total resistance R_i + R_e [ohm]")
    a2.set_ylim(0, 80)
    a2.legend(fontsize=7, loc="lower right")
    a2.grid(alpha=0.3)
    fig.suptitle(f"ch. 4 MMR mechanical efficiency (eta = 0.9^4, k_h = {k_h:.2f} calibrated)")
    fig.tight_layout()
    return _save(fig, path)


def ch5_dead_zone(path):
    """Ch. 5.2.2 dead-zone map over lead angle and screw friction (mu_b = 0.005).

    Parameters
    ----------
    path : str or path-like
        The PNG file (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    theta = np.linspace(0.5, 20.0, 200)
    mu_b = 0.005
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    # Boundary: tan(theta) = (mu_t + mu_b)/(1 - mu_t mu_b)  ->  mu_t = (tan - mu_b)/(1 + tan mu_b)
    t = np.tan(np.radians(theta))
    mu_t = (t - mu_b) / (1 + t * mu_b)
    ax.fill_between(theta, mu_t, 0.3, color="0.8", label="dead zone (locks)")
    ax.plot(theta, mu_t, "k-", lw=1)
    th0 = math.degrees(math.atan(0.2 / (math.pi * 0.87)))
    ax.plot([th0], [0.01], "bs", label="shipped default (mu_t 0.01)")
    ax.plot([th0], [0.2], "rx", ms=8, label="ch. 5.2.1 screw with its sliding mu = 0.2")
    ax.set_xlabel("lead angle theta [deg]")
    ax.set_ylabel("screw friction mu_t")
    ax.set_ylim(0, 0.3)
    ax.set_title("ch. 5.2.2 dead zone, mu_b = 0.005")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def ch3_efficiency_damping(k_h, path):
    """Ch. 3 retrofit: efficiency against frequency (Fig. 3.8) and damping against load (Fig. 3.10).

    Parameters
    ----------
    k_h : float
        Calibrated gearhead ratio [-].
    path : str or path-like
        The PNG file (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    rp = dict(R.PRESETS["retrofit_ch3"], k_h=k_h)
    freqs = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    eta = [100 * R.bench("rack_pinion", f, 0.01, 100.0, **rp)["eta_mechanical"] for f in freqs]
    loads = (10.0, 20.0, 50.0, 100.0)
    c_model = [R.bench("rack_pinion", 0.5, 0.03, r, **rp)["C_eq"] for r in loads]
    r_line = np.linspace(8.0, 110.0, 100)
    c_eq10 = (k_h ** 2 * R.K_E_150W ** 2 / (rp["r_pinion"] ** 2 * rp["eta"] * (r_line + 6.6))
              + rp["k_v"])
    fig = Figure(figsize=(9.0, 3.8))
    a1, a2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    a1.plot(freqs, eta, "-s", label="shockfmu, 100 ohm, +-10 mm")
    a1.plot([2.0], [60.0], "ko", label="thesis: highest, about 60 % near 2 Hz (calibrated)")
    a1.axhline(46.0, color="k", ls=":", label="thesis: lowest of the tests, 46 %")
    a1.set_xlabel("frequency [Hz]")
    a1.set_ylabel("mechanical efficiency [%]")
    a1.set_ylim(0, 80)
    a1.legend(fontsize=7, loc="lower right")
    a1.grid(alpha=0.3)
    a2.plot(loads, c_model, "s", label="shockfmu bench, 0.5 Hz +-30 mm")
    a2.plot(r_line, c_eq10, "k-", lw=1, label="thesis eq. (10) with the same parameters")
    a2.set_xlabel("external load [ohm]")
    a2.set_ylabel("equivalent damping C_eq [N s/m]")
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    fig.suptitle(f"ch. 3 retrofit (k_h = {k_h:.2f} calibrated; Fig. 3.8, 3.10)")
    fig.tight_layout()
    return _save(fig, path)


def ch4_voltage(k_h, path):
    """Ch. 4 MMR voltage on both loads at 3 Hz +-5 mm (Fig. 4.14); thesis peaks as points.

    The thesis quotes peak powers, 104.3 W on 23.4 ohm and 62.9 W on 93.4 ohm
    (Fig. 4.15): the points are the peak voltages ``sqrt(P R)`` they imply.

    Parameters
    ----------
    k_h : float
        Calibrated gearhead ratio [-].
    path : str or path-like
        The PNG file (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    for R_e, P_pk, col in ((23.4, 104.3, "C0"), (93.4, 62.9, "C1")):
        res = R._bench("mmr", 3.0, 0.005, R_e, 4, 1e-4,
                       tuple(sorted((("k_h", k_h), ("eta", R.ETA_MMR)))))
        keep = res.t >= 2.0 / 3.0
        t = res.t[keep] - res.t[keep][0]
        ax.plot(t, res.signals["V_gen"][keep], color=col, lw=1,
                label=f"shockfmu, {R_e:g} ohm")
        ax.plot([0.02, 0.35], [math.sqrt(P_pk * R_e)] * 2, "o", color=col, mec="k",
                label=f"thesis peak sqrt({P_pk:g} W x {R_e:g} ohm)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("load voltage [V]")
    ax.set_title("ch. 4 MMR voltage, 3 Hz +-5 mm (Fig. 4.14, 4.15)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)
