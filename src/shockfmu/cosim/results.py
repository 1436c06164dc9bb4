"""Results of a co-simulation run: CSV with units, summary, plots, progress bar.

Summary metrics
---------------
* average and peak harvested power per absorber and in total: the average
  is ``(E_harvested(T) - E_harvested(0)) / T`` when the absorber has that
  output (else the time average of ``P_load``), the peak is ``max P_load``;
* RMS absorber velocity ``v`` and RMS / peak suspension travel ``x`` (the
  absorber's inputs, i.e. the connected vehicle outputs after the
  connection's ``factor``/``offset``);
* ISO 2631-1 Wk-weighted RMS body acceleration (:mod:`shockfmu.cosim.iso2631`)
  of the vehicle's ``a_s`` (or ``a_heave``);
* RMS dynamic tire load over the static load: ``(m_s + m_u) g`` for a
  quarter car (parameters ``m_s``, ``m_u``), each corner's share for a full
  car (``m_s``, ``a``, ``b``, ``m_u_f``, ``m_u_r``).

Signals are resampled on a uniform grid when the run had variable steps
(linear interpolation at the median step, at most 2 ms).
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quarter_car.full_car import CORNERS, static_tire_loads
from shockfmu.cosim.iso2631 import wk_rms

__all__ = ["ProgressBar", "Result", "Summary", "plot_result", "summarize", "write_csv"]

G_N = 9.80665  # standard gravity [m/s^2]

_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz

#: Names of body-acceleration outputs, most specific first.
BODY_ACCELERATIONS = ("a_s", "a_heave", "a_body", "a_z")


@dataclass
class Result:
    """What :meth:`shockfmu.cosim.Master.run` returns.

    Attributes
    ----------
    system : str
        System name.
    time : ndarray
        Communication points [s]; for ``"adaptive"`` the accepted ones (with
        step doubling also the midpoint of each accepted step).
    values : dict
        ``"component.variable"`` -> ndarray, one value per time: every Real
        output, and every connected input (``factor * start + offset``).
    units : dict
        ``"component.variable"`` -> unit symbol or ``None``.
    accepted_steps, rejected_steps : int
        Macro steps taken and steps rolled back.
    step_sizes : ndarray
        Differences of ``time`` [s].
    ledger : shockfmu.cosim.ledger.LedgerReport or None
        Energy ledger of the absorbers (``None`` without power bonds).
    order : list of str
        Gauss-Seidel order of the components.
    loops : list of str
        Algebraic loops found (descriptions).
    loop_stats : dict
        Loop solves, fixed-point and Newton iterations, FMU evaluations.
    wall_time : float
        Seconds spent in the run (setup to last step).
    messages : dict
        Component -> log messages the FMUs sent (warnings and worse).
    parameters : dict
        Component -> {name: value}: start values of the parameters as given
        to the FMUs (the modelDescription's, overridden by the system's).
    """

    system: str
    time: np.ndarray
    values: dict
    units: dict
    algorithm: str
    step: float
    extrapolation: int
    tol: float
    accepted_steps: int
    rejected_steps: int
    step_sizes: np.ndarray
    ledger: object = None
    order: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    loop_stats: dict = field(default_factory=dict)
    wall_time: float = 0.0
    messages: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    def __getitem__(self, name):
        return self.values[name]

    def __contains__(self, name):
        return name in self.values

    @property
    def names(self):
        """Signal names in column order."""
        return list(self.values)

    def to_csv(self, path, every=1):
        """Write the signals as CSV with units in the header; see :func:`write_csv`."""
        return write_csv(self, path, every)

    def summary(self, **kwargs):
        """The :class:`Summary` of the run; see :func:`summarize`."""
        return summarize(self, **kwargs)


def _unit_label(unit):
    return unit if unit else "-"


def write_csv(result, path, every=1):
    """Write a :class:`Result` as CSV: ``time [s],<component>.<var> [unit],...``.

    Parameters
    ----------
    result : Result
    path : path-like
        File to write (parent directories are created).
    every : int
        Write every ``every``-th communication point (1: all).

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = result.names
    header = ",".join(["time [s]"] + [f"{n} [{_unit_label(result.units.get(n))}]" for n in names])
    cols = [result.time] + [result.values[n] for n in names]
    data = np.column_stack(cols)[:: max(1, int(every))]
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def _uniform(result):
    """``(t, values, fs)`` on a uniform grid (the run's own when it is uniform)."""
    t = np.asarray(result.time, dtype=float)
    if len(t) < 2:
        return t, result.values, float("nan")
    dt = np.diff(t)
    h = float(np.median(dt))
    if np.allclose(dt, h, rtol=1e-6, atol=1e-12):
        return t, result.values, 1.0 / h
    h = min(h, 2e-3)
    n = int(math.floor((t[-1] - t[0]) / h + 1e-9)) + 1
    tu = t[0] + h * np.arange(n)
    return tu, {k: np.interp(tu, t, v) for k, v in result.values.items()}, 1.0 / h


def _rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if len(x) else float("nan")


@dataclass
class Summary:
    """Key figures of a run (SI units).

    Attributes
    ----------
    duration : float
        Simulated time [s].
    absorbers : dict
        Absorber -> {"P_avg" [W], "P_peak" [W], "v_rms" [m/s], "x_rms" [m],
        "x_peak" [m]}.
    P_avg_total, P_peak_total : float
        Sum over the absorbers of the average power; peak of the summed power [W].
    a_w : dict
        Signal -> Wk-weighted RMS acceleration [m/s^2].
    tire_load : dict
        Signal -> RMS dynamic tire load / static load [-] (``None`` when the
        static load is unknown) .
    steps : str
        Accepted and rejected steps, and the algorithm.
    ledger : LedgerReport or None
    system : str
        Name of the system.
    wall_time : float or None
        Wall time of the run [s] (loading the FMUs included).
    """

    duration: float
    absorbers: dict
    P_avg_total: float
    P_peak_total: float
    a_w: dict
    tire_load: dict
    steps: str
    ledger: object = None
    system: str = ""
    wall_time: float | None = None

    def as_dict(self):
        """Plain data."""
        return {"duration": self.duration, "absorbers": self.absorbers,
                "P_avg_total": self.P_avg_total, "P_peak_total": self.P_peak_total,
                "a_w": self.a_w, "tire_load": self.tire_load, "steps": self.steps}

    def format(self):
        """A readable text block."""
        lines = [f"co-simulation summary ({self.duration:g} s; {self.steps})"]
        if self.system:
            speed = ""
            if self.wall_time:
                speed = (f" (run in {self.wall_time:.3g} s, "
                         f"{self.duration / self.wall_time:.3g} x real time)")
            lines.append(f"  system: {self.system}{speed}")
        for name, m in self.absorbers.items():
            lines.append(
                f"  {name}: P_avg = {m['P_avg']:.4g} W, P_peak = {m['P_peak']:.4g} W, "
                f"v_rms = {m['v_rms']:.4g} m/s, travel rms = {1e3 * m['x_rms']:.4g} mm, "
                f"peak = {1e3 * m['x_peak']:.4g} mm")
        if self.absorbers:
            lines.append(f"  total harvested: P_avg = {self.P_avg_total:.4g} W, "
                         f"P_peak = {self.P_peak_total:.4g} W")
        for name, aw in self.a_w.items():
            lines.append(f"  ISO 2631-1 Wk-weighted RMS acceleration {name}: {aw:.4g} m/s^2")
        for name, r in self.tire_load.items():
            text = "n/a (static load unknown)" if r is None else f"{r:.4g}"
            lines.append(f"  RMS dynamic tire load / static load {name}: {text}")
        if self.ledger is not None:
            lines.append(self.ledger.format())
        return "\n".join(lines)


def _static_tire_load(par, var):
    """Static load [N] of the tire whose dynamic force is output ``var``, or ``None``.

    A quarter car (``m_s``, ``m_u``) carries ``(m_s + m_u) g``; a full car
    (``m_s``, ``a``, ``b``, ``m_u_f``, ``m_u_r``; outputs ``F_tire_dyn_fl``
    ... ``_rr``) carries on each tire what the full car unit computes
    (:func:`quarter_car.full_car.static_tire_loads`).
    """
    try:
        if "m_s" in par and "m_u" in par:
            return (float(par["m_s"]) + float(par["m_u"])) * G_N
        corner = var.rpartition("_")[2]
        keys = ("m_s", "a", "b", "m_u_f", "m_u_r")
        if corner in CORNERS and all(k in par for k in keys):
            loads = static_tire_loads(*(float(par[k]) for k in keys))
            return loads[CORNERS.index(corner)]
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    return None


def summarize(result, settle=0.0, static_load=None):
    """Compute the :class:`Summary` of a :class:`Result`.

    Parameters
    ----------
    result : Result
    settle : float
        Seconds at the start left out of the RMS figures (transients).
    static_load : float or dict, optional
        Static tire load [N] (or vehicle component -> load) when it cannot
        be computed from the parameters ``m_s`` and ``m_u``.

    Returns
    -------
    Summary
    """
    t, vals, fs = _uniform(result)
    T = float(t[-1] - t[0]) if len(t) else 0.0
    n0 = int(np.searchsorted(t, t[0] + settle)) if len(t) else 0
    comps = {}
    for name in vals:
        comp, _, var = name.partition(".")
        comps.setdefault(comp, set()).add(var)
    absorbers = {}
    power_sum = np.zeros(len(t))
    p_total = 0.0
    for comp, vars_ in comps.items():
        if "P_load" not in vars_ or "F" not in vars_:
            continue
        p = np.asarray(vals[f"{comp}.P_load"])
        if "E_harvested" in vars_ and T > 0:
            e = vals[f"{comp}.E_harvested"]
            p_avg = float(e[-1] - e[0]) / T
        else:
            p_avg = float(_trapezoid(p, t) / T) if T > 0 else float("nan")
        v = vals.get(f"{comp}.v")
        x = vals.get(f"{comp}.x")
        absorbers[comp] = {
            "P_avg": p_avg,
            "P_peak": float(np.max(p)) if len(p) else float("nan"),
            "v_rms": _rms(v[n0:]) if v is not None else float("nan"),
            "x_rms": _rms(x[n0:]) if x is not None else float("nan"),
            "x_peak": float(np.max(np.abs(x))) if x is not None and len(x) else float("nan"),
        }
        power_sum = power_sum + p
        p_total += p_avg
    a_w = {}
    tire = {}
    for comp, vars_ in comps.items():
        if comp in absorbers:
            continue
        for name in BODY_ACCELERATIONS:
            if name in vars_ and math.isfinite(fs) and fs > 2.0 * 12.5 / 0.45:
                a_w[f"{comp}.{name}"] = wk_rms(vals[f"{comp}.{name}"][n0:], fs)
                break
        for var in sorted(vars_):
            if not var.startswith("F_tire_dyn"):
                continue
            W = None
            if isinstance(static_load, dict):
                W = static_load.get(comp)
            elif static_load is not None:
                W = float(static_load)
            else:
                W = _static_tire_load(result.parameters.get(comp, {}), var)
            r = _rms(vals[f"{comp}.{var}"][n0:])
            tire[f"{comp}.{var}"] = r / W if W else None
    steps = f"{result.algorithm}, {result.accepted_steps} accepted"
    if result.algorithm == "adaptive":
        steps += f" / {result.rejected_steps} rejected steps"
    else:
        steps += f" steps of {result.step:g} s"
    stats = result.loop_stats or {}
    if "coupling_evaluations" in stats:
        steps += (f"; implicit coupling, {stats['coupling_evaluations']} evaluations, "
                  f"{stats['coupling_unconverged']} steps not converged")
    return Summary(duration=T, absorbers=absorbers, P_avg_total=p_total,
                   P_peak_total=float(np.max(power_sum)) if absorbers and len(t) else 0.0,
                   a_w=a_w, tire_load=tire, steps=steps, ledger=result.ledger,
                   system=result.system, wall_time=result.wall_time)


def plot_result(result, out_dir, prefix="cosim"):
    """Plot the main signals as PNG files (matplotlib's Agg backend).

    Parameters
    ----------
    result : Result
    out_dir : path-like
        Directory for the files (created).
    prefix : str
        File name prefix.

    Returns
    -------
    dict
        ``{"signals": Path}``: road and body acceleration, absorber velocity
        and force, harvested power, suspension travel and tire load.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = result.time
    v = result.values

    def pick(suffixes):
        return [n for n in v if n.rpartition(".")[2] in suffixes]

    panels = [
        ("road height [m]", pick(("z_r",))[:4]),
        ("body acceleration [m/s^2]", pick(BODY_ACCELERATIONS)[:4]),
        ("absorber force [N]", [n for n in pick(("F",)) if f"{n[:-2]}.P_load" in v][:4]),
        ("harvested power [W]", pick(("P_load",))[:4]),
        ("suspension travel [m]", [n for n in pick(("x",)) if f"{n[:-2]}.P_load" in v][:4]),
        ("dynamic tire load [N]",
         [n for n in v if n.rpartition(".")[2].startswith("F_tire_dyn")][:4]),
    ]
    panels = [p for p in panels if p[1]]
    fig, axes = plt.subplots(len(panels) or 1, 1, figsize=(9, 1.9 * max(len(panels), 1) + 0.6),
                             sharex=True, squeeze=False)
    for ax, (label, names) in zip(axes[:, 0], panels):
        for n in names:
            ax.plot(t, v[n], lw=0.7, label=n)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{result.system}: {result.algorithm}, h = {result.step:g} s", fontsize=10)
    fig.tight_layout()
    path = out_dir / f"{prefix}_signals.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {"signals": path}


class ProgressBar:
    """A one-line progress bar on stderr that appears only for long runs.

    Parameters
    ----------
    t0, t1 : float
        Start and end of the simulated interval [s].
    enabled : bool
        False: never draw.
    delay : float
        Wall-clock seconds before the bar is first drawn.
    stream : file, optional
        Default ``sys.stderr``.
    """

    def __init__(self, t0, t1, enabled=True, delay=2.0, stream=None, width=30):
        self.t0, self.t1 = float(t0), float(t1)
        self.enabled = enabled
        self.delay = delay
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.start = _time.perf_counter()
        self.last = 0.0
        self.drawn = False

    def update(self, t):
        """Report that the simulation reached time ``t``."""
        if not self.enabled:
            return
        now = _time.perf_counter()
        if now - self.start < self.delay or now - self.last < 0.2:
            return
        self.last = now
        frac = min(1.0, max(0.0, (t - self.t0) / (self.t1 - self.t0)))
        n = int(round(frac * self.width))
        elapsed = now - self.start
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * n + "-" * (self.width - n)
        self.stream.write(f"\r[{bar}] {100 * frac:5.1f}%  t = {t:.4g} / {self.t1:.4g} s  "
                          f"elapsed {elapsed:.0f} s  eta {eta:.0f} s ")
        self.stream.flush()
        self.drawn = True

    def close(self):
        """End the line if the bar was drawn."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False
