"""Error and cost of the input hold at a data record's sample interval.

``shockfmu identify`` drives the physics cores over measured samples
(:func:`shockfmu.physics.trajectory.drive`) with the parameter ``sampled = 1``:
the velocity ramps from one sample to the next, the states advance with the
ramp's mean held (second order), the outputs are those at the sample. An FMU
host's zero-order hold (``sampled = 0``) holds each sample's ``x`` and ``v``
over the interval before it, so a state that lags its input (a coil's
current, a flywheel, a compliant contact) leads by about half a sample
interval: first order. This script measures both on one core and motion,
against the same core sampled at ``--fine`` steps per interval with the exact
motion (the continuous limit), with ``n = 1, 2, 4`` steps per sample interval
(the inputs taken from the motion at the end of each step; ``n = 1`` is what
identify does).

Printed per row: the RMS error of the voltage ``V_gen`` and of the force ``F``
as a share of their RMS (the hold's error falls as ``1 / n``, the ramp's as
``1 / n^2`` where no event intervenes), and the CPU time relative to the first
row. With jittered samples the hold's force also carries a host's inertia
report, which divides each velocity jump by the interval before (see
:attr:`shockfmu.physics.absorber.AbsorberBase.sampled`); ``--jitter 0`` shows
the hold alone. Default: the thesis Table 2.1 rack-pinion, rigid and without
friction, with a 40 mH coil on 1 ohm (:data:`RIGID_COIL`), the two-tone motion
of ``bench_identify.py`` (10 mm at 1 Hz and 3 mm at 3.3 Hz), 4 s sampled every
2 ms with +-30 % jitter (the case of
``tests/identify/test_identify_hidden.py::test_uneven_sampling_and_voltage_only``).

Run::

    python benchmarks/bench_input_hold.py [--variant rack_pinion] [--param L=0.04]
                                          [--rate 500] [--jitter 0.3] [--fine 64]
"""

import argparse
import time

import numpy as np

from shockfmu.physics import registry
from shockfmu.physics.trajectory import drive


#: the default rack-pinion: rigid (no backlash, ``K_b = 0``), no friction, a 40 mH coil
RIGID_COIL = {"L": 0.04, "B": 0.0, "K_b": 0.0, "C_b": 0.0, "F_c": 0.0, "F_s": 0.0}


def motion(t):
    """Extension [m] and rate [m/s] of the two-tone test motion at times ``t`` [s]."""
    w1, w2 = 2 * np.pi * 1.0, 2 * np.pi * 3.3
    x = 0.010 * np.sin(w1 * t) + 0.003 * np.sin(w2 * t + 1.0)
    v = 0.010 * w1 * np.cos(w1 * t) + 0.003 * w2 * np.cos(w2 * t + 1.0)
    return x, v


def refine(t, n):
    """The sample times ``t`` with ``n`` equal steps per interval (``t[0]`` first)."""
    frac = np.arange(1, n + 1) / n
    return np.r_[t[0], (t[:-1, None] + np.diff(t)[:, None] * frac).ravel()]


def run(variant, params, R_load, t, n, sampled):
    """``(F, V, cpu)`` at the samples ``t``, ``n`` steps per interval."""
    tf = refine(t, n)
    x, v = motion(tf)
    t0 = time.process_time()
    out = drive(registry.make(variant, **params), tf, x, v, R_load=R_load, sampled=sampled)
    cpu = time.process_time() - t0
    return np.asarray(out["F"])[::n], np.asarray(out["V_gen"])[::n], cpu


def table(variant, params, R_load, rate, jitter, seconds, fine, steps=(1, 2, 4)):
    """Rows ``(label, V_gen error, F error, CPU relative to the first row)`` of the table.

    Errors are RMS shares of the reference's RMS after 0.5 s [-].
    """
    dt = 1.0 / rate
    rng = np.random.default_rng(11)
    t = np.arange(0.0, seconds, dt)
    t = np.sort(t + rng.uniform(-jitter, jitter, len(t)) * dt)
    t[0] = 0.0
    F_ref, V_ref, _ = run(variant, params, R_load, t, fine, True)
    settle = t > 0.5  # past the start-up transient
    rms_F = float(np.sqrt(np.mean(F_ref[settle] ** 2)))
    rms_V = float(np.sqrt(np.mean(V_ref[settle] ** 2)))

    def err(y, ref, rms):
        return float(np.sqrt(np.mean((y[settle] - ref[settle]) ** 2))) / rms if rms else 0.0

    rows = []
    base = None
    for label, sampled in (("ramp (sampled = 1)", True), ("hold (sampled = 0)", False)):
        for n in steps:
            F, V, cpu = run(variant, params, R_load, t, n, sampled)
            base = base or cpu
            rows.append((f"{label}, {n} step(s)", err(V, V_ref, rms_V), err(F, F_ref, rms_F),
                         cpu / base))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variant", default="rack_pinion")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="core parameter over the defaults (rack-pinion: RIGID_COIL)")
    ap.add_argument("--R-load", type=float, default=1.0, help="load [ohm]")
    ap.add_argument("--rate", type=float, default=500.0, help="mean sample rate [Hz]")
    ap.add_argument("--jitter", type=float, default=0.3,
                    help="sample time jitter, share of the interval (uniform +-)")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--fine", type=int, default=64, help="steps per interval of the reference")
    a = ap.parse_args(argv)
    params = dict(RIGID_COIL) if a.variant == "rack_pinion" else {}
    params.update((k, float(v)) for k, v in (kv.split("=", 1) for kv in a.param))
    rows = table(a.variant, params, a.R_load, a.rate, a.jitter, a.seconds, a.fine)
    print(f"{a.variant} {params}, R_load = {a.R_load:g} ohm, {a.seconds:g} s at {a.rate:g} Hz "
          f"(jitter +-{100 * a.jitter:g} %); reference: the ramp at {a.fine} steps per "
          "interval, exact motion; errors as a share of the reference's RMS after 0.5 s")
    print(f"{'hold':34s} {'V_gen error':>12s} {'F error':>10s} {'CPU':>6s}")
    for label, eV, eF, cpu in rows:
        print(f"{label:34s} {100 * eV:11.3f}% {100 * eF:9.3f}% {cpu:5.2f}x")


if __name__ == "__main__":
    main()
