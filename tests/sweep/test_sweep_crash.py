"""An FMU that crashes its process: the run is recorded as failed and the sweep goes on."""

import sys
from pathlib import Path

from shockfmu.ssp.model import Component, System
from shockfmu.ssp.write import write_ssd
from shockfmu.sweep.run import run_sweep
from shockfmu.sweep.spec import load_sweep
from shockfmu.sweep.store import read_runs

# A test-only unit: SIGKILLs its own process in the step that reaches 50 ms when crash > 0,
# as a segfaulting FMU would (no Python exception, the worker process is gone).
CRASHER = '''
import os
import signal

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class SweepCrasher(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.crash = 0.0
        self.y = 0.0
        self.register_variable(Real("crash", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, t, h):
        if self.crash > 0 and t + h >= 0.05:
            os.kill(os.getpid(), signal.SIGKILL)
        self.y = t + h
        return True
'''


def build_system(tmp_path):
    from pythonfmu.builder import FmuBuilder

    script = tmp_path / "src" / "sweep_crasher.py"
    script.parent.mkdir()
    script.write_text(CRASHER)
    before = list(sys.path)
    try:
        fmu = FmuBuilder.build_FMU(script, dest=tmp_path)
    finally:
        sys.path[:] = before
        sys.modules.pop("sweep_crasher", None)
    ssd = tmp_path / "crasher.ssd"
    write_ssd(System("crasher", [Component("unit", str(fmu))], [], stop_time=0.1,
                     step_size=0.01), ssd)
    return ssd


def test_crashing_fmu_is_a_failed_row_and_the_sweep_goes_on(tmp_path):
    ssd = build_system(tmp_path)
    sweep = tmp_path / "crash.toml"
    sweep.write_text(f'[sweep]\nsystem = "{ssd.as_posix()}"\nstop_time = 0.1\nstep = 0.01\n'
                     'metrics = ["P_avg"]\n[parameters."unit.crash"]\nvalues = [0, 1, 2]\n')
    spec = load_sweep(sweep)
    outcome = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    rows = read_runs(tmp_path / "out").to_pylist()
    assert [r["status"] for r in rows] == ["ok", "failed", "failed"]
    assert outcome.ok == 1 and outcome.failed == 2
    for r in rows[1:]:
        assert r["error"].startswith("the worker process died each time it ran this run")
        assert "KilledWorker" in r["error"]
