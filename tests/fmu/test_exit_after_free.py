"""A Python host that frees its FMUs and exits reads no freed memory (issue 10, item 7).

pythonfmu's export library drops its shared interpreter state in
``finalizePythonInterpreter``, which its own library destructor calls. At
process exit that destructor runs from ``_dl_fini``, after ``exit()`` has
destroyed the static that held the state: valgrind showed "Invalid read of
size 4 at finalizePythonInterpreter ... inside a block free'd", and some
Python hosts aborted at exit with "corrupted double-linked list". The C front
of the FMU now calls it when the last instance is freed, while every static is
alive; the late call then has nothing to read.

The host here is fmpy on one FMU, instantiated, stepped and freed twice (the
second instance after the release makes a new state). Run under valgrind when
the machine has it.
"""

import shutil
import subprocess
import sys
import textwrap

import pytest

from shockfmu.fmu.build import ensure_built

HOST = textwrap.dedent("""
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = sys.argv[1]
    md = read_model_description(path)
    where = extract(path, unzipdir=sys.argv[2])
    for k in range(2):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=where,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"u{k}")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)
        fmu.terminate()
        fmu.freeInstance()
    print("freed")
""")


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_host_exit_reads_no_freed_memory_of_pythonfmu(tmp_path):
    fmu = ensure_built(["viscous"])["viscous"]
    script = tmp_path / "host.py"
    script.write_text(HOST)
    run = subprocess.run(["valgrind", "--error-limit=no", sys.executable, str(script), str(fmu),
                          str(tmp_path / "unzipped")],
                         capture_output=True, text=True, timeout=300,
                         env={"PYTHONMALLOC": "malloc", "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr[-3000:]
    assert "freed" in run.stdout
    assert "ERROR SUMMARY" in run.stderr  # valgrind ran and reported
    bad = [b for b in run.stderr.split("Invalid ")[1:] if "finalizePythonInterpreter" in
           b.split("Address")[0]]
    assert not bad, "Invalid " + bad[0][:1500]
