"""Memory per instantiate/free cycle of a pythonfmu unit on one loaded library (issue 10, 7).

300 cycles of fmi2Instantiate, SetupExperiment, Enter/ExitInitializationMode,
DoStep, Terminate and FreeInstance through fmpy, with the library loaded once,
after 50 cycles of warm-up; Python's allocations traced with tracemalloc. It
runs in a child process: a regression of the over-release that
``shockfmu.fmu.slave._hold_module_globals`` compensates crashes the process within
the first few instantiations.

Measured (300 cycles; viscous and mmr FMUs): before the fix 5.17 and 5.27 KB
per cycle, of which 2.59 KB allocated in the class statement of the slave
script, and one more live slave class per cycle; after it 1.18-1.25 KB per
cycle (six runs), under 1 B of it from the FMU's Python files, and no new
class. What remains is pythonfmu 0.7's own loader, which never frees the
``repr`` strings, their UTF-8 copies and the ``__mro__`` list it makes for
each class it finds in the script's namespace, nor the resources path it
inserts into ``sys.path``: about 16 objects per cycle, allocated inside
``fmi2Instantiate`` (attributed to fmpy's call), the same in every run.
"""

import json
import subprocess
import sys
import textwrap


from shockfmu.fmu.build import ensure_built

CYCLES = 300
#: Bytes per cycle that pythonfmu's loader keeps (measured 1.18-1.25 KB in all); a new
#: class per cycle adds 2.6 KB and fails this.
MAX_BYTES_PER_CYCLE = 1500
#: Bytes per cycle allocated from the FMU's own Python files: 0-0.96 measured (a one-off
#: 288 B over the 300 cycles); 8 would be one pointer per instance (a list that grows).
MAX_SLAVE_BYTES_PER_CYCLE = 4

_SCRIPT = textwrap.dedent("""
    import gc, json, sys, tracemalloc
    from pathlib import Path
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path, cycles, unzipdir = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    md = read_model_description(path)
    d = extract(path, unzipdir=unzipdir)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, instanceName="leak",
                    modelIdentifier=md.coSimulation.modelIdentifier)
    ident = md.coSimulation.modelIdentifier

    def cycle():
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)
        fmu.terminate()
        fmu.fmi2FreeInstance(fmu.component)  # fmpy's freeInstance also unloads the library

    def classes():
        return sum(1 for o in gc.get_objects() if isinstance(o, type) and o.__name__ == ident)

    for _ in range(50):
        cycle()
    gc.collect()
    n0 = classes()
    tracemalloc.start(6)
    s0 = tracemalloc.take_snapshot()
    for _ in range(cycles):
        cycle()
    gc.collect()
    s1 = tracemalloc.take_snapshot()
    n1 = classes()
    tracemalloc.stop()
    # The FMU's own Python: its files, and the script as pythonfmu compiles it (named by
    # its module name).
    resources = Path(d, "resources").resolve()
    script = (resources / "slavemodule.txt").read_text().strip()
    stats = s1.compare_to(s0, "traceback")
    total = sum(s.size_diff for s in stats)
    slave = sum(s.size_diff for s in stats
                if any(f.filename == script or Path(f.filename).resolve().is_relative_to(resources)
                       for f in s.traceback))
    fmu.freeLibrary()
    print(json.dumps({"classes": n1 - n0, "total": total / cycles, "slave": slave / cycles}))
""")


def test_instantiate_free_cycles_do_not_grow(tmp_path):
    # One unit stands for all: every pythonfmu unit has the same generated script and
    # loader (mmr measured the same: 5.27 KB before, 1.18 KB after).
    path = ensure_built(["viscous"])["viscous"]
    run = subprocess.run([sys.executable, "-c", _SCRIPT, str(path), str(CYCLES),
                          str(tmp_path / "x")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    m = json.loads(run.stdout.strip().splitlines()[-1])
    assert m["classes"] == 0, m  # every instance is of the class the import defined
    assert m["slave"] <= MAX_SLAVE_BYTES_PER_CYCLE, m
    assert m["total"] <= MAX_BYTES_PER_CYCLE, m
