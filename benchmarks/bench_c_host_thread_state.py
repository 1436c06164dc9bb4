"""Time per macro step of the quarter car in a plain C host, with the shipped FMUs.

The system is ``ssp/quarter_car_mmr.ssd`` (road, pythonfmu quarter car, MMR absorber
with the file's parameters), stepped Gauss-Seidel at 1 ms by ``c_quarter_car_host.c``
(compiled here), timing the macro steps only. Three ways of running the same FMUs:

* ``front``: the FMUs as shipped, the host started with ``PATH=/usr/bin:/bin`` only; the
  FMU's C front loads Python and keeps one thread state per host thread;
* ``hold``: a C host that loads libpython, starts the interpreter and holds its thread
  state itself before loading the FMUs: the floor;
* ``pythonfmu``: pythonfmu's own library (inside the FMU beside the front), libpython
  loaded globally by the host as ``LD_PRELOAD`` would; pythonfmu makes and destroys a
  Python thread state on every FMI call (the cost before the front).

Runs are interleaved and repeated; medians are printed with the ratios to ``hold``.
The three give the same force sum (checked), so they did the same work.

Run::

    taskset -c 0 python benchmarks/bench_c_host_thread_state.py [--steps 20000] [--repeat 5]
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description

from shockfmu.fmu import hosts
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "c_quarter_car_host.c"
SYSTEM = HERE.parent / "ssp" / "quarter_car_mmr.ssd"
MODES = ("front", "hold", "pythonfmu")


def compile_host(build_dir):
    exe = Path(build_dir) / "c_quarter_car_host"
    cc = hosts.find_c_compiler()
    if cc is None:
        raise SystemExit("no C compiler")
    subprocess.run([*cc, "-std=c99", "-O2", "-Wall", "-o", str(exe), str(SOURCE), "-ldl"],
                   check=True)
    return exe


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    fmus = ensure_built(["road_profile", "quarter_car", "mmr"])
    system = read_ssd(SYSTEM)
    absorber = next(c for c in system.components if c.name == "absorber")
    params = dict(absorber.parameters)
    libpython = str(hosts.find_libpython())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = compile_host(tmp)
        dirs, mds = {}, {}
        for name in ("road_profile", "quarter_car", "mmr"):
            dirs[name] = tmp / name
            with zipfile.ZipFile(fmus[name]) as zf:
                zf.extractall(dirs[name])
            mds[name] = read_model_description(str(fmus[name]))

        def vr(name, var):
            return next(v.valueReference for v in mds[name].modelVariables if v.name == var)

        refs = [vr("road_profile", "z_r"), vr("road_profile", "dz_r"),
                vr("quarter_car", "z_r"), vr("quarter_car", "dz_r"), vr("quarter_car", "F"),
                vr("quarter_car", "x"), vr("quarter_car", "v"),
                vr("mmr", "x"), vr("mmr", "v"), vr("mmr", "F")]
        cmd_tail = [str(args.steps), repr(args.step)]
        for name in ("road_profile", "quarter_car", "mmr"):
            cmd_tail += [str(dirs[name]), mds[name].coSimulation.modelIdentifier]
        cmd_tail += [str(r) for r in refs]
        cmd_tail += [f"{vr('mmr', k)}={v!r}" for k, v in params.items()]

        # pythonfmu starts the interpreter itself and needs PYTHONHOME (the doctor's
        # environment; the host loads libpython globally in place of LD_PRELOAD).
        env = {m: dict(hosts.BARE_ENVIRONMENT) for m in MODES}
        env["pythonfmu"]["PYTHONHOME"] = hosts.host_environment()["PYTHONHOME"]
        times = {m: [] for m in MODES}
        sums = {}
        for _ in range(args.repeat):
            for mode in MODES:
                out = subprocess.run([str(exe), mode, libpython, sys.base_prefix, *cmd_tail],
                                     env=env[mode], capture_output=True,
                                     text=True)
                if out.returncode != 0:
                    raise SystemExit(f"{mode}: exit code {out.returncode}: {out.stderr}")
                out = out.stdout
                fields = dict(f.split("=") for f in out.split())
                times[mode].append(float(fields["us_per_step"]))
                sums.setdefault(mode, fields["checksum"])
    if len(set(sums.values())) != 1:
        raise SystemExit(f"the modes disagree on the force sum: {sums}")
    floor = statistics.median(times["hold"])
    print(f"quarter car ({SYSTEM.name}, parameters {params}), {args.steps} steps of "
          f"{args.step * 1e3:g} ms, median of {args.repeat}:")
    for mode in MODES:
        med = statistics.median(times[mode])
        print(f"  {mode:<10} {med:8.2f} us per macro step   {med / floor:5.2f} x hold")


if __name__ == "__main__":
    main()
