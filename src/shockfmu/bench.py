"""Simulated displacement-controlled test machine (like the MTS 858 of the thesis).

The actuator imposes ``x(t) = X sin(2 pi f t)`` on the absorber with a
resistive load and records force, voltage and power, as in ch. 2.3, 3.3 and
4.4. The report gives what the thesis reports for its bench tests:

* input (mechanical) power ``P_in = dW f`` and output power on the external
  load, their ratio (overall efficiency), the electrical efficiency
  ``R_e / (R_e + R_i)`` and the mechanical efficiency (overall / electrical);
* equivalent damping ``C_eq = dW / (pi omega X^2)`` from the loop area
  ``dW`` (ch. 2.3.3) and equivalent stiffness ``K_eq`` (the slope of the
  damping loop, ``-m_eq omega^2`` for an inertia);
* the largest force jump and the impact force: the largest deviation of the
  force from the best fit of ``K x + C v + F_f sign(v) + F_0`` (friction
  steps are explained by the fit, backlash impacts are not).

The absorber runs as its FMU through fmpy (``driver="fmu"``, what
``shockfmu bench`` does) or as the physics core called directly
(``driver="core"``, used by tests that need many runs).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from shockfmu.errors import ParameterError

OUTPUTS = ("F", "P_load", "V_gen", "I_gen", "omega_gen", "E_harvested", "E_mech", "E_loss")


@dataclass
class BenchResult:
    """Samples and figures of a bench run (SI units)."""

    variant: str
    frequency: float
    amplitude: float
    R_load: float
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    signals: dict
    figures: dict = field(default_factory=dict)

    def report(self):
        """The figures as text lines, the way the thesis states its bench results.

        Returns
        -------
        str
            The lines ``shockfmu bench`` prints.
        """
        f = self.figures
        lines = [
            f"bench test: {self.variant}, sine {self.frequency:g} Hz, +-{self.amplitude * 1e3:g} mm, "
            f"R_load = {self.R_load:g} ohm",
            f"  input power (mechanical)   P_in  = {f['P_in']:.3f} W",
            f"  output power (on the load) P_out = {f['P_out']:.3f} W   (peak {f['P_peak']:.2f} W)",
            f"  overall efficiency         {100 * f['eta_total']:.1f} %",
        ]
        if f.get("eta_electrical") is not None:
            lines.append(f"  electrical efficiency      {100 * f['eta_electrical']:.1f} %"
                         f"   mechanical efficiency {100 * f['eta_mechanical']:.1f} %")
        lines += [
            f"  equivalent damping C_eq = {f['C_eq']:.1f} N s/m   (loop area {f['W_cycle']:.3f} J)",
            f"  equivalent stiffness K_eq = {f['K_eq']:.1f} N/m   (damping-loop slope)",
            f"  peak force {f['F_peak']:.1f} N, largest force jump {f['force_jump']:.1f} N, "
            f"impact force {f['impact']:.1f} N",
            f"  peak generator voltage {f['V_peak']:.2f} V",
        ]
        return "\n".join(lines)


def sine_motion(frequency, amplitude, step, cycles):
    """Communication times and the imposed ``x``, ``v`` at each of them.

    Parameters
    ----------
    frequency : float
        Excitation frequency [Hz].
    amplitude : float
        Displacement amplitude [m].
    step : float
        Communication step [s], at most a tenth of the period.
    cycles : float
        Number of cycles [-].

    Returns
    -------
    t, x, v : ndarray
        Times [s], displacement [m] and velocity [m/s].

    Raises
    ------
    ParameterError
        For a non-positive frequency or amplitude, or a step out of range.
    """
    if not frequency > 0:
        raise ParameterError(f"frequency = {frequency!r} Hz: must be > 0")
    if not amplitude > 0:
        raise ParameterError(f"amplitude = {amplitude!r} m: must be > 0")
    if not 0 < step <= 0.1 / frequency:
        raise ParameterError(f"step = {step!r} s: must be in (0, {0.1 / frequency:g}] "
                             f"(at least 10 samples per cycle)")
    n = int(round(cycles / frequency / step))
    t = np.arange(n) * step
    w = 2 * math.pi * frequency
    return t, amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)


def run_bench(variant="rack_pinion", frequency=0.25, amplitude=0.05, R_load=1.0, cycles=3,
              step=1e-3, parameters=None, driver="fmu", fmu_path=None):
    """Run a sine bench test and compute the thesis's bench figures.

    Parameters
    ----------
    variant : str
        Absorber name (``rack_pinion``, ``mmr``, ``ball_screw_mmr``, ``viscous``).
    frequency : float
        Excitation frequency [Hz].
    amplitude : float
        Displacement amplitude X [m].
    R_load : float
        External load [ohm].
    cycles : int
        Number of cycles; the first is discarded as start-up transient.
    step : float
        Communication step [s].
    parameters : dict, optional
        FMU parameters to override.
    driver : {"fmu", "core"}
        Run the FMU in fmpy, or call the physics core directly.
    fmu_path : path-like, optional
        FMU to use with ``driver="fmu"`` (default: the built one, built if stale).

    Returns
    -------
    BenchResult
    """
    if cycles < 2:
        raise ParameterError(f"cycles = {cycles!r}: need at least 2 (the first is transient)")
    if not R_load > 0:
        raise ParameterError(f"R_load = {R_load!r} ohm: must be > 0")
    parameters = dict(parameters or {})
    t, x, v = sine_motion(frequency, amplitude, step, cycles)
    n = len(t)
    if driver == "core":
        signals, E_end = _run_core(variant, parameters, x, v, R_load, step)
    elif driver == "fmu":
        from shockfmu.fmu.hosts import run_fmpy

        if fmu_path is None:
            from shockfmu.fmu.build import ensure_built

            fmu_path = ensure_built([variant])[variant]
        inputs = {"x": list(x), "v": list(v), "R_load": [R_load] * n}
        out = run_fmpy(fmu_path, inputs, list(OUTPUTS), step, parameters=parameters)
        # Outputs after step k belong to t_{k+1}: shift to pair them with the inputs at t_k.
        signals = {k: np.concatenate([[0.0], np.asarray(out[k][:-1])]) for k in OUTPUTS}
        E_end = (out["E_mech"][-1], out["E_harvested"][-1])
    else:
        raise ParameterError(f"driver = {driver!r}: must be 'fmu' or 'core'")
    res = BenchResult(variant, frequency, amplitude, R_load, t, x, v, signals)
    res.figures = _figures(res, parameters, variant, step, E_end)
    return res


def _run_core(variant, parameters, x, v, R_load, step):
    from shockfmu.physics import registry

    core = registry.make(variant, **parameters)
    IN, OUT = core.IN, core.OUT
    inp = core.inputs
    inp[IN.R_load] = R_load
    cols = {k: np.empty(len(x)) for k in OUTPUTS}
    read = [(cols[name], OUT[name]) for name in OUTPUTS]
    for k in range(len(x)):
        inp[IN.x] = x[k]
        inp[IN.v] = v[k]
        core.evaluate()
        o = core.outputs
        for col, j in read:
            col[k] = o[j]
        msg = core.step(k * step, step)
        if msg:
            raise ParameterError(msg)
    return cols, (core.outputs[OUT.E_mech], core.outputs[OUT.E_harvested])


def _figures(res, parameters, variant, step, E_end):
    from shockfmu.physics import registry

    s = res.signals
    T = 1.0 / res.frequency
    keep = res.t >= T - 1e-12  # steady cycles
    k0 = int(np.argmax(keep))
    dur = res.t[-1] + step - res.t[k0]
    # Energies are cumulative: E after the last step minus E at the window start.
    E_mech_end, E_harv_end = E_end
    P_in = (E_mech_end - s["E_mech"][k0]) / dur
    P_out = (E_harv_end - s["E_harvested"][k0]) / dur
    w = 2 * math.pi * res.frequency
    W_cycle = P_in * T
    F = s["F"][keep]
    A = np.column_stack([res.x[keep], res.v[keep], np.sign(res.v[keep]), np.ones(keep.sum())])
    coef, *_ = np.linalg.lstsq(A, F, rcond=None)
    resid = F - A @ coef
    p = registry.parameters(variant, parameters)
    R_i = p.get("R_internal")
    eta_total = P_out / P_in if P_in > 0 else float("nan")
    eta_el = res.R_load / (res.R_load + R_i) if R_i else None
    return {
        "P_in": P_in,
        "P_out": P_out,
        "P_peak": float(np.max(s["P_load"][keep])),
        "eta_total": eta_total,
        "eta_electrical": eta_el,
        "eta_mechanical": eta_total / eta_el if eta_el else None,
        "W_cycle": W_cycle,
        "C_eq": W_cycle / (math.pi * w * res.amplitude ** 2),
        "K_eq": float(coef[0]),
        "C_fit": float(coef[1]),
        "F_peak": float(np.max(np.abs(F))),
        "force_jump": float(np.max(np.abs(np.diff(F)))),
        "impact": float(np.max(np.abs(resid))),
        "V_peak": float(np.max(np.abs(s["V_gen"][keep]))),
    }


def plot_bench(res, out_dir):
    """Write the damping loop, force-velocity loop and power plots; return their paths.

    Parameters
    ----------
    res : BenchResult
        The run.
    out_dir : str or path-like
        Folder of the PNG files (created).

    Returns
    -------
    dict of str to pathlib.Path
        ``damping_loop``, ``force_velocity`` and ``power`` -> the written file.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    T = 1.0 / res.frequency
    keep = res.t >= T - 1e-12
    s = res.signals
    title = (f"{res.variant}: {res.frequency:g} Hz, +-{res.amplitude * 1e3:g} mm, "
             f"{res.R_load:g} ohm")
    paths = {}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(res.x[keep] * 1e3, s["F"][keep], lw=1)
    K = res.figures["K_eq"]
    xs = np.array([-res.amplitude, res.amplitude])
    ax.plot(xs * 1e3, K * xs, "--", lw=1, label=f"slope K_eq = {K:.0f} N/m")
    ax.set_xlabel("displacement x [mm]")
    ax.set_ylabel("force F [N]")
    ax.set_title(f"Damping loop, {title}\nC_eq = {res.figures['C_eq']:.0f} N s/m")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    paths["damping_loop"] = out / f"{res.variant}_damping_loop.png"
    fig.savefig(paths["damping_loop"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(res.v[keep], s["F"][keep], lw=1)
    ax.set_xlabel("velocity v [m/s]")
    ax.set_ylabel("force F [N]")
    ax.set_title(f"Force-velocity loop, {title}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    paths["force_velocity"] = out / f"{res.variant}_force_velocity.png"
    fig.savefig(paths["force_velocity"], dpi=110)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.plot(res.t, s["P_load"], lw=1, label="power on the load")
    a1.axhline(res.figures["P_out"], ls="--", lw=1, color="k",
               label=f"mean {res.figures['P_out']:.2f} W")
    a1.set_ylabel("P_load [W]")
    a1.legend(loc="upper right")
    a1.grid(True, alpha=0.3)
    a2.plot(res.t, s["V_gen"], lw=1, label="load voltage")
    a2b = a2.twinx()
    a2b.plot(res.t, res.v, lw=0.8, color="tab:orange", label="input velocity")
    a2.set_ylabel("V_gen [V]")
    a2b.set_ylabel("v [m/s]")
    a2.set_xlabel("time [s]")
    a2.grid(True, alpha=0.3)
    a1.set_title(f"Output power and voltage, {title}")
    fig.tight_layout()
    paths["power"] = out / f"{res.variant}_power.png"
    fig.savefig(paths["power"], dpi=110)
    plt.close(fig)
    return paths
