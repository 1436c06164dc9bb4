"""Benchmark of ``shockfmu identify`` on 60 s of 1 kHz data.

Synthesises a rack-pinion absorber record (thesis Table 2.1 constants:
m_eq = 253 kg, C_eq = 3623 N s/m, two-tone motion, 60 N of Coulomb
friction hidden in it, seeded noise), then times in one process

* a baseline-only screening fit (the rigid rack-pinion core, ``F = m_eq a + C_eq v`` as
  the core steps it, held-out evaluation), and
* the full identification (noise estimate, spectral derivatives, the default
  FMU's error, every candidate, the extended model, both calibrated through
  the FMU's physics core, no files).

Prints both CPU times and their ratio. Issue 9 asks for the full run on
60 s of 1 kHz data to take under 60 s on one core
(``taskset -c 0 python benchmarks/bench_identify.py``).

Run: ``python benchmarks/bench_identify.py [--seconds 60] [--rate 1000]``
"""

import argparse
import os
import tempfile
import time

import numpy as np


def synthesise(folder, seconds, rate, seed=5):
    t = np.arange(0.0, seconds, 1.0 / rate)
    w1, w2 = 2 * np.pi * 1.0, 2 * np.pi * 3.3
    x = 0.010 * np.sin(w1 * t) + 0.003 * np.sin(w2 * t + 1.0)
    v = 0.010 * w1 * np.cos(w1 * t) + 0.003 * w2 * np.cos(w2 * t + 1.0)
    a = -0.010 * w1 ** 2 * np.sin(w1 * t) - 0.003 * w2 ** 2 * np.sin(w2 * t + 1.0)
    F = 253.0 * a + 3623.0 * v + 60.0 * np.sign(v)
    V = 46.7 * v
    rng = np.random.default_rng(seed)
    x = x + rng.normal(0, 2e-6, len(t))
    F = F + rng.normal(0, 2.0, len(t))
    V = V + rng.normal(0, 0.01, len(t))
    path = os.path.join(folder, "bench.csv")
    np.savetxt(path, np.column_stack([t, x, F, V]), delimiter=",",
               header="time,displacement,force,voltage", comments="", fmt="%.10g")
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    args = ap.parse_args(argv)
    from shockfmu.identify import identify
    from shockfmu.identify.data import load
    from shockfmu.identify.fit import evaluate
    from shockfmu.identify.models import Context, Model

    with tempfile.TemporaryDirectory() as folder:
        path = synthesise(folder, args.seconds, args.rate)
        t0 = time.process_time()
        w0 = time.perf_counter()
        records = load([path], variant="rack_pinion")
        evaluate(Model("rack_pinion", (), Context(records, records[0].meta)), records)
        t_base = time.process_time() - t0
        w_base = time.perf_counter() - w0
        t0 = time.process_time()
        w0 = time.perf_counter()
        rep = identify([path], variant="rack_pinion")
        t_full = time.process_time() - t0
        w_full = time.perf_counter() - w0
    n = int(args.seconds * args.rate)
    print(f"{n} samples ({args.seconds:g} s at {args.rate:g} Hz)")
    print(f"baseline-only fit : {t_base:7.2f} s CPU ({w_base:.2f} s wall)")
    print(f"full identify     : {t_full:7.2f} s CPU ({w_full:.2f} s wall)")
    print(f"ratio full / baseline: {t_full / t_base:.1f}")
    print(f"verdict: {rep.verdict}; extended: baseline + {' + '.join(rep.effects) or 'nothing'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
