"""The whole ``shockfmu cosim`` command, next to its own loop: wall time per phase and memory.

Runs the default command (built-in scenario, 60 s, plots and CSV included)
as a separate process, as a user runs it, ``--repeat`` times, and prints the
best run's phases:

* ``process``: the whole process, interpreter start to exit (measured here);
* the phases the command measures itself (``--timings``): ``load`` (build
  the system), ``run`` (the master: unzip, instantiate, initialise, step;
  the recording, i.e. CSV rows and summary figures streamed while the run
  goes on, is inside it and also shown on its own), ``summary``, ``csv``
  (closing the file), ``plots``;
* ``start, imports, exit``: the process minus what the command measured.

Then the ratio of the whole command to the master's own run time (the
``run in ... s`` of the summary) and the real-time factor. Last, the peak
resident memory of a ``--stop-time 60`` and a ``--stop-time 600`` process
(``--long``), whose ratio shows whether memory grows with the run.

Run with one core, as the issue measures it::

    taskset -c 0 python benchmarks/bench_cli.py [--repeat 3] [--long 600]
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time


def run_command(out, stop_time=None, extra=()):
    """One ``shockfmu cosim`` process: (wall [s], its --timings, CPU seconds, its stdout)."""
    argv = [sys.executable, "-m", "shockfmu.cli", "cosim", "--out", str(out), "--no-progress",
            "--timings", *extra]
    if stop_time is not None:
        argv += ["--stop-time", str(stop_time)]
    t = time.perf_counter()
    with tempfile.TemporaryFile("w+") as so, tempfile.TemporaryFile("w+") as se:
        proc = subprocess.Popen(argv, stdout=so, stderr=se, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t
        proc.returncode = os.waitstatus_to_exitcode(status)
        so.seek(0)
        se.seek(0)
        stdout, stderr = so.read(), se.read()
    if proc.returncode != 0:
        raise SystemExit(f"shockfmu cosim failed ({proc.returncode}):\n{stderr}")

    def parse(tag):
        line = [x for x in stderr.splitlines() if x.startswith(tag)][-1]
        return {k.strip(): float(v) for k, v in
                re.findall(r"([a-z ,()]+?) (\d+\.\d+)(?:,|$)", line.split(":", 1)[1])}

    cpu = parse("cpu [s]:")
    cpu["process"] = usage.ru_utime + usage.ru_stime
    return wall, parse("timings [s]:"), cpu, stdout


def peak_rss_mb(out, stop_time):
    """Peak resident memory [MB] of one ``shockfmu cosim --stop-time stop_time`` process."""
    argv = [sys.executable, "-m", "shockfmu.cli", "cosim", "--out", str(out), "--no-progress",
            "--stop-time", str(stop_time)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"shockfmu cosim --stop-time {stop_time} failed: "
                         f"{proc.stderr.read().decode()}")
    proc.stderr.close()
    return usage.ru_maxrss / 1024.0  # kB on Linux


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--long", type=float, default=600.0,
                    help="stop time of the long run of the memory test [s] (0: skip it)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        runs = [run_command(os.path.join(tmp, f"r{i}")) for i in range(args.repeat)]
        wall, timings, cpu, stdout = min(runs, key=lambda r: r[0])
        duration = float(re.search(r"summary \(([\d.]+) s;", stdout).group(1))
        print(f"shockfmu cosim (built-in scenario, {duration:g} s simulated), best of "
              f"{args.repeat}: walls {', '.join(f'{r[0]:.3f}' for r in runs)} s")
        phases = ("imports", "load", "run", "summary", "csv", "plots")
        inside = sum(timings.get(k, 0.0) for k in phases)
        inside_cpu = sum(cpu.get(k, 0.0) for k in phases)
        print(f"  {'phase':32s} {'wall s':>7s} {'cpu s':>7s}")
        print(f"  {'process (whole)':32s} {wall:7.3f} {cpu['process']:7.3f}")
        print(f"  {'start, imports, exit':32s} {wall - inside:7.3f} "
              f"{cpu['process'] - inside_cpu:7.3f}")
        for k in ("load", "run", "recording (in master)", "summary", "csv", "plots"):
            if k in timings:
                print(f"  {k:32s} {timings[k]:7.3f} {cpu.get(k, float('nan')):7.3f}")
        master = timings["master"]
        print(f"  {'master (its own run time)':32s} {master:7.3f}")
        print(f"command / master: {wall / master:.2f}   "
              f"real-time factor: command {duration / wall:.1f}x, master {duration / master:.1f}x")
        best_cpu = min(r[2]["process"] for r in runs)
        print(f"least CPU time of the process: {best_cpu:.3f} s "
              f"({duration / best_cpu:.1f}x real time)")
        if args.long > 0:
            short = peak_rss_mb(os.path.join(tmp, "short"), 60.0)
            long = peak_rss_mb(os.path.join(tmp, "long"), args.long)
            print(f"peak RSS: 60 s run {short:.0f} MB, {args.long:g} s run {long:.0f} MB "
                  f"(ratio {long / short:.2f})")


if __name__ == "__main__":
    main()
