"""Master + FMI overhead per unit per macro step, on do-nothing pass-through units.

A ring of ``N`` pass-through pythonfmu units (``do_step`` copies ``u`` to
``y``; no direct feed-through, so no algebraic loop; each connection adds 1
so that every input changes at every step) is run by
:class:`shockfmu.cosim.Master` with fixed-step Gauss-Seidel and Jacobi.  The
same slave classes are then called directly in Python, in the same process
and the same sequence (set the input, ``do_step``, get the output), which is
the cost a unit has without FMI and without a master; and the bare ctypes FMI
calls are timed without any master logic, to separate what pythonfmu's C
bridge costs from what the master adds.

The per-step cost is the slope between a short and a long run, so loading
and instantiating the FMUs does not count.  Run::

    python benchmarks/bench_master_overhead.py [--units 4] [--steps 20000]
"""

import argparse
import importlib
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from shockfmu.cosim import Master

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "cosim"))
from unit_fmus import build_test_fmus  # noqa: E402  (test FMU sources live with the tests)
from shockfmu.ssp.model import Component, Connection, System


def ring(fmu, n):
    """``n`` pass-through units, each fed by the previous one plus 1 (values always change)."""
    comps = [Component(f"p{i}", str(fmu)) for i in range(n)]
    conns = [Connection(f"p{i}", "y", f"p{(i + 1) % n}", "u", offset=1.0) for i in range(n)]
    return System(f"ring of {n}", comps, conns)


def time_master(system, algorithm, steps, h=1e-3, repeat=5):
    """Seconds per macro step (slope between a short and a long run, best of ``repeat``)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        Master(system, algorithm=algorithm, step=h).run(steps // 10 * h, progress=False)
        t1 = time.perf_counter()
        Master(system, algorithm=algorithm, step=h).run(steps * h, progress=False)
        t2 = time.perf_counter()
        best = min(best, ((t2 - t1) - (t1 - t0)) / (steps - steps // 10))
    return best


def time_direct(fmu, n, steps, h=1e-3, repeat=5):
    """Seconds per macro step calling the slave classes directly (no FMI, no master)."""
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(fmu) as z:
        z.extractall(tmp)
        resources = Path(tmp) / "resources"
        module_name = (resources / "slavemodule.txt").read_text().strip()
        sys.path.insert(0, str(resources))
        try:
            module = importlib.import_module(module_name)
            cls = next(v for k, v in vars(module).items()
                       if k.startswith("CosimTest") and isinstance(v, type))
            slaves = [cls(instance_name=f"p{i}", resources=str(resources)) for i in range(n)]
            vr_u = [next(v.value_reference for v in s.vars.values() if v.name == "u")
                    for s in slaves]
            vr_y = [next(v.value_reference for v in s.vars.values() if v.name == "y")
                    for s in slaves]
            best = float("inf")
            for _ in range(repeat):
                t0 = time.perf_counter()
                y = [0.0] * n
                for k in range(steps):
                    t = k * h
                    for i, s in enumerate(slaves):
                        s.set_real([vr_u[i]], [y[i - 1] + 1.0])
                        s.do_step(t, h)
                        y[i] = s.get_real([vr_y[i]])[0]
                best = min(best, (time.perf_counter() - t0) / steps)
        finally:
            sys.path.remove(str(resources))
            sys.modules.pop(module_name, None)
    return best


def time_raw_fmi(system, steps, h=1e-3, repeat=5):
    """Seconds per macro step of bare ctypes FMI calls (set, step, get), no master logic."""
    import ctypes

    from shockfmu.cosim.fmi import FMUPool
    from shockfmu.cosim.graph import read_interface

    n = len(system.components)
    with FMUPool() as pool:
        insts = [pool.instantiate(read_interface(c)) for c in system.components]
        for inst in insts:
            inst.setup(0.0)
            inst.enter_initialization()
            inst.exit_initialization()
        calls = [(i.component, i.set_real, i.do_step, i.get_real, i.vrs(["u"]), i.vrs(["y"]),
                  (ctypes.c_double * 1)(), (ctypes.c_double * 1)()) for i in insts]
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            for k in range(steps):
                t = k * h
                for i, (c, set_real, do_step, get_real, vu, vy, u, y) in enumerate(calls):
                    u[0] = calls[i - 1][7][0] + 1.0
                    set_real(c, vu, 1, u)
                    do_step(c, t, h, 1)
                    get_real(c, vy, 1, y)
            best = min(best, (time.perf_counter() - t0) / steps)
    assert n == len(calls)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--units", type=int, default=4)
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_test_fmus(tmp, ["passthrough"])["passthrough"]
        system = ring(fmu, args.units)
        direct = time_direct(fmu, args.units, args.steps)
        print(f"{args.units} pass-through units, {args.steps} macro steps")
        raw = time_raw_fmi(system, args.steps)
        print(f"  direct Python calls      : {1e6 * direct / args.units:7.2f} us per unit per step")
        print(f"  bare FMI calls (ctypes)  : {1e6 * raw / args.units:7.2f} us per unit per step, "
              f"ratio {raw / direct:5.2f} x direct")
        for alg in ("gauss-seidel", "jacobi"):
            per_step = time_master(system, alg, args.steps)
            per_unit = per_step / args.units
            print(f"  master ({alg:<12}) : {1e6 * per_unit:7.2f} us per unit per step, "
                  f"master+FMI overhead {1e6 * (per_step - direct) / args.units:6.2f} us "
                  f"(master logic {1e6 * (per_step - raw) / args.units:5.2f} us), "
                  f"ratio {per_step / direct:5.2f} x direct")
    return 0


if __name__ == "__main__":
    sys.exit(main())
