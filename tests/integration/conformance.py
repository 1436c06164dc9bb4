"""The conformance matrix: every shipped system in every importer at hand.

Importers (all at the system file's declared step and stop time):

* ``shockfmu gs``: shockfmu's master, Gauss-Seidel (``shockfmu cosim``'s default);
* ``shockfmu jacobi``: the master's Jacobi with zero-order hold and no feed-through
  re-reads (``--algorithm jacobi --no-feedthrough``): the fixed-step scheme of libcosim
  and ecos;
* ``libcosim``: ``CosimExecution.from_ssp_file`` on the packed ``.ssp``, in a process of
  its own;
* ``ecos``: the ``ecos simulate`` command of the ``ecospy`` package on the packed
  ``.ssp``, started with ``PATH=/usr/bin:/bin`` only (when its binary runs here).

Every run's series go through the same :func:`shockfmu.cosim.results.summarize`, which
gives the figures compared: total harvested power ``P`` [W], RMS absorber velocity
``v_rms`` [m/s] (the largest over the absorbers) and the ISO 2631-1 Wk-weighted RMS body
acceleration ``a_w`` [m/s^2] (vehicle systems).

``python tests/integration/conformance.py`` prints the matrix as the README's table.
"""

import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

from shockfmu.cosim.master import Master
from shockfmu.cosim.results import BODY_ACCELERATIONS, Result, summarize
from shockfmu.ssp.pack import pack_system
from shockfmu.ssp.ssd import fmu_info, read_ssd

ROOT = Path(__file__).resolve().parents[2]
SSD_FILES = sorted((ROOT / "ssp").glob("*.ssd"))
SAME_ALGORITHM = ("shockfmu jacobi", "libcosim", "ecos")
#: Seconds of every run of the matrix (the road's first bumps), at the declared step.
STOP_TIME = 0.5
IMPORTERS = ("shockfmu gs", "shockfmu jacobi", "libcosim", "ecos")
FIGURES = (("P", "W"), ("v_rms", "m/s"), ("a_w", "m/s^2"))
#: Signals of a component that the figures need.
_NEEDED = ("P_load", "E_harvested", "F", "v", "x", *BODY_ACCELERATIONS)

_LIBCOSIM = textwrap.dedent('''\
    import json, sys
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    path, n, wanted = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
    ex = CosimExecution.from_ssp_file(path)
    series = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(series)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {}
    for comp, var in wanted:
        i = index[comp]
        ref = [v.reference for v in ex.slave_variables(i) if v.name.decode() == var]
        if ref:
            refs[(comp, var)] = (i, ref[0])
            assert series.start_time_series(i, ref[0], CosimVariableType.REAL)
    assert ex.step(n), "libcosim step failed"
    out = {}
    for (comp, var), (i, ref) in refs.items():
        t0, s0, v0 = series.time_series_real_samples(i, ref, 0, 2)
        t, s, v = series.time_series_real_samples(i, ref, 1, n)
        out[comp + "." + var] = v0[:1] + v
    print("RESULT " + json.dumps(out))
''')


def ecos_command():
    """The ``ecos`` executable of ``ecospy``, or ``(None, reason)`` when it cannot run here."""
    try:
        import ecospy
    except ImportError:
        return None, "ecospy is not installed (pip install -e \".[interop]\")"
    except OSError as exc:  # its library loads at import and needs libtbb12
        return None, (f"ecospy is installed but its library does not load ({exc}); it needs "
                      "the system library libtbb12 (apt-get install libtbb12)")
    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not exe.is_file():
        return None, f"ecospy has no ecos binary at {exe}"
    if not os.access(exe, os.X_OK):
        exe.chmod(exe.stat().st_mode | 0o111)  # wheels drop the executable bit
    proc = subprocess.run([str(exe), "--version"], capture_output=True, text=True)
    if proc.returncode != 0:
        why = (proc.stderr or proc.stdout).strip().splitlines()
        return None, (f"the ecos binary does not run here ({why[-1] if why else proc.returncode}"
                      "); it needs the system library libtbb12 (apt-get install libtbb12)")
    return exe, None


def _wanted(system):
    out = []
    for comp in system.components:
        names = fmu_info(comp.source).variables
        out += [(comp.name, var) for var in _NEEDED if var in names]
    return out


def _figures(system, time, values):
    h = system.step_size
    res = Result(system=system.name, time=np.asarray(time, dtype=float),
                 values={k: np.asarray(v, dtype=float) for k, v in values.items()}, units={},
                 algorithm="fixed", step=h, extrapolation=0, tol=0.0,
                 accepted_steps=len(time) - 1, rejected_steps=0, step_sizes=np.diff(time))
    s = summarize(res)
    return {"P": s.P_avg_total,
            "v_rms": max(m["v_rms"] for m in s.absorbers.values()) if s.absorbers else None,
            "a_w": max(s.a_w.values()) if s.a_w else None}


def run_master(system, algorithm):
    kw = {"extrapolation": 0, "feedthrough": False} if algorithm == "jacobi" else {}
    res = Master(system, algorithm, **kw).run(progress=False)
    wanted = {f"{c}.{v}" for c, v in _wanted(system)}
    return _figures(system, res.time, {k: v for k, v in res.values.items() if k in wanted})


def run_libcosim(ssp, system, stop_time=None):
    stop = system.stop_time if stop_time is None else stop_time
    n = round((stop - system.start_time) / system.step_size)
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(ssp), str(n),
                           json.dumps([list(w) for w in _wanted(system)])],
                          capture_output=True, text=True, timeout=600)
    line = next((x for x in proc.stdout.splitlines() if x.startswith("RESULT ")), None)
    if proc.returncode != 0 or line is None:
        raise RuntimeError(f"libcosim failed on {ssp}: {proc.stderr[-3000:]}")
    values = json.loads(line[7:])
    time = system.start_time + system.step_size * np.arange(n + 1)
    return _figures(system, time, values)


def run_ecos(ssp, system, exe, stop_time=None):
    stop = system.stop_time if stop_time is None else stop_time
    with tempfile.TemporaryDirectory(prefix="shockfmu-ecos-") as tmp:
        proc = subprocess.run(
            [str(exe), "simulate", "--path", str(ssp), "--stopTime", repr(stop),
             "--stepSize", repr(system.step_size), "--logLevel", "err",
             # every parameter set of a shipped system bears the system's name
             "--parameterSet", system.name],
            # TMPDIR: ecos unpacks the archive into a folder of its own there and leaves
            # it behind (1.6 MB a run); inside ``tmp`` it goes with it.
            cwd=tmp, env={"PATH": "/usr/bin:/bin", "TMPDIR": tmp}, capture_output=True,
            text=True, timeout=600)
        csvs = list(Path(tmp).glob("*.csv"))
        if proc.returncode != 0 or not csvs:
            raise RuntimeError(f"ecos failed on {ssp} (rc {proc.returncode}): "
                               f"{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
        with open(csvs[0]) as f:
            header = [h.strip() for h in f.readline().split(",")]
        # "component::variable[TYPE]"; only time and the Real columns are numbers
        use = [j for j, h in enumerate(header) if h == "time" or h.endswith("[REAL]")]
        data = np.loadtxt(csvs[0], delimiter=",", skiprows=1, ndmin=2, usecols=use)
    cols = {}
    for k, j in enumerate(use):
        name = header[j].split("[")[0].replace("::", ".")
        cols[name] = data[:, k]
    wanted = {f"{c}.{v}" for c, v in _wanted(system)}
    return _figures(system, cols["time"], {k: v for k, v in cols.items() if k in wanted})


def matrix(ssd_files=SSD_FILES, with_ecos=True, stop_time=None):
    """System stem -> importer -> figures (``P``, ``v_rms``, ``a_w``)."""
    import dataclasses

    exe, _ = ecos_command() if with_ecos else (None, None)
    out = {}
    with tempfile.TemporaryDirectory(prefix="shockfmu-conformance-") as tmp:
        for ssd in ssd_files:
            system = read_ssd(ssd)
            if stop_time is not None:
                system = dataclasses.replace(system, stop_time=min(system.stop_time, stop_time))
            ssp = pack_system(ssd, Path(tmp) / f"{ssd.stem}.ssp")
            row = {"shockfmu gs": run_master(system, "gauss-seidel"),
                   "shockfmu jacobi": run_master(system, "jacobi"),
                   "libcosim": run_libcosim(ssp, system, system.stop_time)}
            if exe is not None:
                row["ecos"] = run_ecos(ssp, system, exe, system.stop_time)
            out[ssd.stem] = row
    return out


def relative_spread(values):
    """``(max - min) / |mean|`` of the values that are not None (0 when all are equal).

    A passive absorber harvests exactly 0 W in every importer: spread 0, not 0/0.
    """
    v = [x for x in values if x is not None]
    if len(v) < 2 or max(v) == min(v):
        return 0.0
    mean = abs(float(np.mean(v)))
    return (max(v) - min(v)) / mean if mean > 0 else float("inf")


def table(m):
    """The matrix as a Markdown table (4 significant digits)."""
    lines = ["| system | figure | " + " | ".join(IMPORTERS) + " |",
             "|---|---|" + "---:|" * len(IMPORTERS)]
    for stem, row in m.items():
        for fig, unit in FIGURES:
            if row["shockfmu gs"][fig] is None:
                continue
            cells = [f"{row[k][fig]:.4g}" if k in row else "n/a" for k in IMPORTERS]
            lines.append(f"| {stem} | {fig} [{unit}] | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def parse_table(text):
    """``{(system, figure): {importer: value}}`` of a :func:`table` inside ``text``."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 + len(IMPORTERS) or cells[0] in ("system", "---"):
            continue
        fig = cells[1].split(" ")[0]
        if fig not in dict(FIGURES):
            continue
        out[(cells[0], fig)] = {k: float(v) for k, v in zip(IMPORTERS, cells[2:])
                                if v != "n/a"}
    return out


if __name__ == "__main__":
    print(table(matrix(stop_time=STOP_TIME)))
