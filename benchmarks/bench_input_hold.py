"""Error and cost of the zero-order input hold at a data record's sample interval.

``shockfmu identify`` drives the physics cores over measured samples as an
FMU host drives the FMU (:func:`shockfmu.physics.trajectory.drive`): each
sample's ``x`` and ``v`` are held over the interval before it.  A state that
lags its input (a coil's current, a flywheel, a compliant contact) then leads
by about half a sample interval.  This script measures that error on one core
and motion, against the same core driven at ``--fine`` steps per sample with
the exact motion (the continuous limit), for

* ``n`` steps per sample interval, ``n = 1 .. 4``, the inputs taken from the
  motion at the end of each step (``n = 1`` is the hold identify uses);
* one step per interval holding the interval's midpoint input (a
  second-order hold of the state; the force's feed-through terms then lag
  half a sample, so it is printed for the voltage only).

Printed per row: the RMS error of the voltage ``V_gen`` and of the force ``F``
as a share of their RMS (the error of ``n`` steps should fall as ``1 / n``:
first order), and the CPU time relative to ``n = 1`` (the core's own substeps
of ``h_max`` make a step per interval cost more than ``1 / n`` of ``n``).
Default: the thesis Table 2.1 rack-pinion, rigid and without friction, with a
40 mH coil on 1 ohm (:data:`RIGID_COIL`), the two-tone motion of
``bench_identify.py`` (10 mm at 1 Hz and 3 mm at 3.3 Hz), 4 s sampled every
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


def run(variant, params, R_load, t, n, held=None, sampled=False):
    """``(F, V)`` at the samples ``t``, ``n`` steps per interval; ``held``: the velocity held."""
    tf = refine(t, n)
    x, v = motion(tf)
    if held is not None:
        v = held
    t0 = time.process_time()
    out = drive(registry.make(variant, **params), tf, x, v, R_load=R_load, sampled=sampled)
    cpu = time.process_time() - t0
    return np.asarray(out["F"])[::n], np.asarray(out["V_gen"])[::n], cpu


def table(variant, params, R_load, rate, jitter, seconds, fine, steps=(1, 2, 3, 4),
          sampled=False):
    """Rows ``(label, V_gen error, F error, CPU relative to one step)`` of the printed table.

    Errors are RMS shares of the reference's RMS after 0.5 s [-]; the
    midpoint row's force error is ``None``.
    """
    dt = 1.0 / rate
    rng = np.random.default_rng(11)
    t = np.arange(0.0, seconds, dt)
    t = np.sort(t + rng.uniform(-jitter, jitter, len(t)) * dt)
    t[0] = 0.0
    F_ref, V_ref, _ = run(variant, params, R_load, t, fine, sampled=True)
    settle = t > 0.5  # past the start-up transient
    rms_F = float(np.sqrt(np.mean(F_ref[settle] ** 2)))
    rms_V = float(np.sqrt(np.mean(V_ref[settle] ** 2)))

    def err(y, ref, rms):
        return float(np.sqrt(np.mean((y[settle] - ref[settle]) ** 2))) / rms if rms else 0.0

    rows = []
    base = None
    for n in steps:
        F, V, cpu = run(variant, params, R_load, t, n, sampled=sampled)
        base = base or cpu
        rows.append((f"{n} step(s) per interval", err(V, V_ref, rms_V), err(F, F_ref, rms_F),
                     cpu / base))
    _, v_mid = motion(np.r_[t[0], 0.5 * (t[1:] + t[:-1])])
    _, V, cpu = run(variant, params, R_load, t, 1, held=v_mid, sampled=sampled)
    rows.append(("1 step, midpoint velocity held", err(V, V_ref, rms_V), None, cpu / base))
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
    ap.add_argument("--host", action="store_true",
                    help="inertia reported for a host's hold (drive(sampled=False)), as an FMU "
                         "host reads it, instead of for samples (identify's drive)")
    a = ap.parse_args(argv)
    params = dict(RIGID_COIL) if a.variant == "rack_pinion" else {}
    params.update((k, float(v)) for k, v in (kv.split("=", 1) for kv in a.param))
    rows = table(a.variant, params, a.R_load, a.rate, a.jitter, a.seconds, a.fine,
                 sampled=not a.host)
    print(f"{a.variant} {params}, R_load = {a.R_load:g} ohm, {a.seconds:g} s at {a.rate:g} Hz "
          f"(jitter +-{100 * a.jitter:g} %), inertia reported for "
          f"{'a host' if a.host else 'samples'}; reference: {a.fine} steps per interval, "
          "exact motion; errors as a share of the reference's RMS after 0.5 s")
    print(f"{'hold':34s} {'V_gen error':>12s} {'F error':>10s} {'CPU':>6s}")
    for label, eV, eF, cpu in rows:
        f = f"{100 * eF:9.3f}%" if eF is not None else f"{'-':>10s}"
        print(f"{label:34s} {100 * eV:11.3f}% {f} {cpu:5.2f}x")


if __name__ == "__main__":
    main()
