"""A sweep left running overnight: SIGTERM and Ctrl-C end it cleanly, and one folder has one sweep.

Through the command line, as a batch scheduler or a second terminal meets it.
Before: SIGTERM (what a job scheduler sends at its time limit, and ``kill``'s
default) ended ``shockfmu sweep`` at once with rc 143, without the
interruption message and without merging the finished runs into
``runs.parquet`` (they stayed as part files); two sweeps on one ``--out`` both
ran every run and wrote part files of the same names, each replacing the
other's.
"""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

ROOT = Path(__file__).parents[2]
SYSTEM = ROOT / "ssp" / "quarter_car_mmr.ssd"


def _sweep_file(tmp_path, stop_time):
    """The smoke sweep's 12 runs, ``stop_time`` long each."""
    text = (ROOT / "ssp" / "sweeps" / "smoke.toml").read_text()
    text = text.replace('"../quarter_car_mmr.ssd"', repr(SYSTEM.as_posix()).replace("'", '"'))
    text = text.replace("stop_time = 2.0", f"stop_time = {stop_time!r}")
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def _start(start_command, toml, out, *extra):
    return start_command(
        [sys.executable, "-m", "shockfmu", "sweep", str(toml), "--out", str(out), "--workers",
         "1", "--no-progress", "--no-plots", *extra])


def _wait_for_a_finished_run(wait_until, proc, out):
    wait_until(proc, lambda: bool(list((out / "runs.parts").glob("part-*.parquet"))),
               "a run of the sweep finished")


@pytest.mark.parametrize("sig, rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["SIGTERM", "SIGINT"])
def test_a_signal_keeps_every_finished_run_and_the_rerun_does_the_rest(tmp_path, sig, rc,
                                                                        wait_until,
                                                                        start_command):
    toml, out = _sweep_file(tmp_path, 20.0), tmp_path / "out"
    proc = _start(start_command, toml, out)
    _wait_for_a_finished_run(wait_until, proc, out)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == rc, stderr
    assert "Traceback" not in stderr, stderr
    assert "interrupted: every finished run is kept; run the same command again" in stderr
    assert "sweep interrupted:" in stdout
    table = pq.read_table(out / "runs.parquet")  # merged: no part file left behind
    parts = out / "runs.parts"
    assert not parts.exists() or not any(parts.iterdir())
    kept = table.column("run_id").to_pylist()
    assert 1 <= len(kept) < 12 and len(set(kept)) == len(kept)
    assert set(table.column("status").to_pylist()) == {"ok"}
    # Nothing of the sweep is left running.
    assert not [p for p in _children_of(proc.pid)], "a worker process outlived the sweep"
    # The same command (with two workers) runs the rest.
    again = subprocess.run(
        [sys.executable, "-m", "shockfmu", "sweep", str(toml), "--out", str(out), "--workers",
         "2", "--no-progress", "--no-plots"], capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr
    assert f"{len(kept)} already done, 12 in the sweep" in again.stdout
    final = pq.read_table(out / "runs.parquet").column("run_id").to_pylist()
    assert len(final) == 12 and set(kept) <= set(final)


def _children_of(pid):
    """Processes whose parent is ``pid`` (Linux ``/proc``; empty elsewhere)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(entry.name))
    return found


def test_a_second_sweep_on_the_same_folder_refuses_and_the_first_completes(
        tmp_path, wait_until, start_command):
    toml, out = _sweep_file(tmp_path, 4.0), tmp_path / "out"
    first = _start(start_command, toml, out)
    _wait_for_a_finished_run(wait_until, first, out)
    second = subprocess.run(
        [sys.executable, "-m", "shockfmu", "sweep", str(toml), "--out", str(out),
         "--no-progress", "--no-plots"], capture_output=True, text=True, timeout=300)
    assert second.returncode == 1, second.stdout + second.stderr
    assert (f"--out {out}: another shockfmu sweep (pid {first.pid}) is writing to this "
            "folder") in second.stderr
    assert "Traceback" not in second.stderr
    stdout, stderr = first.communicate(timeout=600)
    assert first.returncode == 0, stderr
    assert "sweep done: 12 runs (12 ok, 0 failed)" in stdout
    table = pq.read_table(out / "runs.parquet")
    assert sorted(table.column("index").to_pylist()) == list(range(12))
    # The folder is free again: a rerun has nothing left to do.
    again = subprocess.run(
        [sys.executable, "-m", "shockfmu", "sweep", str(toml), "--out", str(out),
         "--no-progress", "--no-plots"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "12 already done" in again.stdout, again.stderr


@pytest.mark.skipif(os.name != "posix", reason="process groups")
def test_sigterm_to_the_whole_process_group_ends_the_sweep_cleanly(tmp_path, wait_until):
    # A batch scheduler signals the job's process group: the local workers get it too.
    toml, out = _sweep_file(tmp_path, 20.0), tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "shockfmu", "sweep", str(toml), "--out", str(out), "--workers",
         "2", "--no-progress", "--no-plots"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _wait_for_a_finished_run(wait_until, proc, out)
    os.killpg(proc.pid, signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr, stderr
    assert "interrupted: every finished run is kept" in stderr
    table = pq.read_table(out / "runs.parquet")
    # A run cut short by its worker's end is not a failed run: it is simply not there.
    assert set(table.column("status").to_pylist()) == {"ok"}
    assert 1 <= table.num_rows < 12
