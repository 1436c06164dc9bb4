"""``shockfmu cosim`` as a process: Ctrl-C and SIGTERM, concurrent runs on one --out, fmi2Fatal."""

import os
import re
import signal
import sys
import time

import numpy as np
import pytest

from shockfmu.cosim.fmi import FMUInstance, FMUPool

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def _cosim(start_command, out, tmpdir, *args, **popen_kwargs):
    env = dict(os.environ, TMPDIR=str(tmpdir))
    return start_command(
        [sys.executable, "-m", "shockfmu.cli", "cosim", "--out", str(out), "--no-progress",
         *args], env=env, **popen_kwargs)


def _wait_for_rows(proc, out, min_bytes=20_000, timeout=120.0):
    """Wait until the run has streamed some rows to its temporary CSV file."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the run ended early: {proc.communicate()}")
        tmps = list(out.glob(".results.csv.*.tmp")) if out.is_dir() else []
        if tmps and tmps[0].stat().st_size > min_bytes:
            return
        time.sleep(0.02)
    proc.kill()
    pytest.fail("no rows streamed in time")


# Three Ctrl-C in a row and one SIGTERM, each on a fresh long run (the issue: rc 139 in
# 9 of 11 tries, no partial results).
@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130)] * 3 + [(signal.SIGTERM, 143)],
                         ids=["INT-1", "INT-2", "INT-3", "TERM"])
def test_a_signal_stops_the_run_after_its_step_and_keeps_every_step_done(tmp_path, sig, status,
                                                                          start_command):
    out, tmpdir = tmp_path / "out", tmp_path / "tmp"
    tmpdir.mkdir()
    proc = _cosim(start_command, out, tmpdir, "--stop-time", "600")
    _wait_for_rows(proc, out)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == status, stderr
    assert "Traceback" not in stderr
    summary = (out / "summary.txt").read_text()
    m = re.search(r"PARTIAL RESULTS: interrupted at t = ([\d.e+-]+) s of 600 s", summary)
    assert m, summary
    t_stop = float(m.group(1))
    steps = int(re.search(r"gauss-seidel, (\d+) accepted steps", summary).group(1))
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    t = data[:, 0]
    # every step up to the interrupt, in order, none missing: 0, h, 2h, ..., t_stop
    assert len(t) == steps + 1 and steps > 1000
    np.testing.assert_allclose(t, 2e-3 * np.arange(len(t)), rtol=0, atol=1e-9)
    assert t[-1] == pytest.approx(t_stop, rel=1e-5)
    assert (out / "cosim_signals.png").is_file()
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))
    assert list(tmpdir.iterdir()) == []  # the unpacked FMUs are gone


def test_a_run_started_with_sigint_ignored_keeps_ignoring_it(tmp_path, start_command):
    # A shell starts a background job ("shockfmu cosim &" in a script) with SIGINT
    # ignored, so that a Ctrl-C meant for the script does not reach it; as every other
    # command, cosim keeps it so. SIGTERM still stops it cleanly.
    out, tmpdir = tmp_path / "out", tmp_path / "tmp"
    tmpdir.mkdir()
    proc = _cosim(start_command, out, tmpdir, "--stop-time", "600", sigint=signal.SIG_IGN)
    _wait_for_rows(proc, out)
    proc.send_signal(signal.SIGINT)
    time.sleep(1.0)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGTERM)
    _stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr
    assert "PARTIAL RESULTS: interrupted" in (out / "summary.txt").read_text()


def test_four_concurrent_runs_on_one_out_never_mix_their_files(tmp_path, start_command):
    out, tmpdir = tmp_path / "out", tmp_path / "tmp"
    tmpdir.mkdir()
    loads = [5.0, 10.0, 20.0, 40.0]  # a different run each: its own harvested power
    procs = [_cosim(start_command, out, tmpdir, "--stop-time", "3", "--param",
                    f"absorber.R_load={r}") for r in loads]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    done = [r for r in results if r[0] == 0]
    assert done
    for status, _stdout, stderr in results:
        assert status in (0, 1), stderr
        if status == 1:
            assert "another shockfmu cosim run" in stderr and "is writing to this folder" in stderr
    # The files in the folder are one run's, complete: the CSV's harvested energy gives
    # the summary's average power, and the CSV has every row.
    data = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    assert len(data) == 1501
    e = data["absorberE_harvested_J"]
    p_avg = (e[-1] - e[0]) / (data["time_s"][-1] - data["time_s"][0])
    summary = (out / "summary.txt").read_text()
    assert f"P_avg = {p_avg:.4g} W" in summary
    assert [f"P_avg = {p_avg:.4g} W" in s for _st, s, _e in done].count(True) >= 1
    assert not list(out.glob(".*.tmp"))


class _FakeLibrary:
    """Records the FMI calls made on an instance."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        def call(*args):
            self.calls.append(name)
            return 0

        return call


class _FakeSlave:
    def __init__(self):
        self.unloaded = False

    def freeLibrary(self):  # noqa: N802 (fmpy's name)
        self.unloaded = True


def _instance(name="u", source="a.fmu"):
    inst = FMUInstance.__new__(FMUInstance)
    inst.name, inst.messages, inst.phase = name, [], "initialized"
    inst.interface = type("I", (), {"source": source})()
    inst._fn, inst.fmu, inst.component = _FakeLibrary(), _FakeSlave(), 1
    return inst


def test_no_fmi_call_after_fmi2fatal_not_even_free_instance():
    # FMI 2.0 (2.1.3): after fmi2Fatal no function of the FMU may be called, on any of its
    # instances; fmi2Error still allows fmi2FreeInstance.
    fatal, sibling, other, failed = (_instance("f"), _instance("s"), _instance("o", "b.fmu"),
                                     _instance("e", "c.fmu"))
    with pytest.raises(Exception, match="fmi2Fatal"):
        fatal.check("fmi2DoStep", 4, 1.0)
    with pytest.raises(Exception, match="fmi2Error"):
        failed.check("fmi2DoStep", 3, 1.0)
    pool = FMUPool.__new__(FMUPool)
    pool.instances = {i.name: i for i in (fatal, sibling, other, failed)}
    pool.shutdown_errors, pool._dirs, pool._path_before = [], {}, list(sys.path)
    pool._kept = {}
    pool.close()
    for inst in (fatal, sibling):
        assert inst._fn.calls == [] and not inst.fmu.unloaded and inst.phase == "abandoned"
    assert other._fn.calls == ["fmi2Terminate", "fmi2FreeInstance"] and other.fmu.unloaded
    assert failed._fn.calls == ["fmi2FreeInstance"] and failed.fmu.unloaded
    assert pool.all_freed
