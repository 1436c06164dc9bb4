"""``shockfmu identify`` left running: Ctrl-C, SIGTERM, a second identify on the same folder,
and what it shows meanwhile.

Before: Ctrl-C ended it with a KeyboardInterrupt traceback from inside a core
step; a second identify on the same ``--out`` ran beside the first, so the
folder could end with the ``report.json`` of one fit and the ``.ssv`` of the
other; the files were written in place, one after the other; and for the
minutes it took nothing showed where it was.
"""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest


def _rig_csv(folder, seconds):
    """``seconds`` at 1 kHz of a rack-pinion absorber with Coulomb friction."""
    t = np.arange(0.0, seconds, 1e-3)
    w1, w2 = 2 * np.pi * 1.0, 2 * np.pi * 3.3
    x = 0.010 * np.sin(w1 * t) + 0.003 * np.sin(w2 * t + 1.0)
    v = 0.010 * w1 * np.cos(w1 * t) + 0.003 * w2 * np.cos(w2 * t + 1.0)
    a = -0.010 * w1 ** 2 * np.sin(w1 * t) - 0.003 * w2 ** 2 * np.sin(w2 * t + 1.0)
    rng = np.random.default_rng(3)
    F = 253.0 * a + 3623.0 * v + 60.0 * np.sign(v) + rng.normal(0, 2.0, len(t))
    V = 46.7 * v + rng.normal(0, 0.01, len(t))
    path = folder / f"rig_{seconds:g}s.csv"
    np.savetxt(path, np.column_stack([t, x + rng.normal(0, 2e-6, len(t)), F, V]),
               delimiter=",", header="time,displacement,force,voltage", comments="",
               fmt="%.10g")
    return path


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """20 s of data: an identify of about 30 s, long enough to interrupt."""
    return _rig_csv(tmp_path_factory.mktemp("data"), 20.0)


def _start(start_command, data, out):
    return start_command(
        [sys.executable, "-m", "shockfmu", "identify", str(data), "--variant", "rack_pinion",
         "--out", str(out)])


def _wait_until_fitting(wait_until, proc, out):
    """Until the process holds the folder's lock (it writes its pid there), plus a moment."""
    lock = out / ".shockfmu-identify.lock"
    wait_until(proc, lambda: lock.is_file() and lock.read_text().strip() == str(proc.pid),
               "identify held the folder", timeout=120.0)
    time.sleep(1.5)  # into the fits
    assert proc.poll() is None, proc.communicate()


@pytest.mark.parametrize("sig, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)],
                         ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_identify_with_a_message_and_the_earlier_report_stays(
        tmp_path, data, sig, rc, wait_until, start_command):
    out = tmp_path / "out"
    out.mkdir()
    earlier = {"report.json": '{"earlier": true}\n', "rack_pinion.ssv": "<earlier/>\n"}
    for name, text in earlier.items():
        (out / name).write_text(text)
    proc = _start(start_command, data, out)
    _wait_until_fitting(wait_until, proc, out)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == rc, stderr
    assert "Traceback" not in stderr, stderr
    assert f"interrupted: the identification did not finish; no new report was written to " \
           f"{out}" in stderr
    assert "\r" not in stderr and "effects ranked" not in stderr  # no status line in a pipe
    for name, text in earlier.items():
        assert (out / name).read_text() == text
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))


def test_a_second_identify_on_the_same_folder_refuses(tmp_path, data, wait_until,
                                                      start_command):
    out = tmp_path / "out"
    first = _start(start_command, data, out)
    try:
        _wait_until_fitting(wait_until, first, out)
        second = subprocess.run(
            [sys.executable, "-m", "shockfmu", "identify", str(data), "--variant",
             "rack_pinion", "--out", str(out)], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stdout + second.stderr
        assert (f"--out {out}: another shockfmu identify (pid {first.pid}) is writing to this "
                "folder; wait for it to finish or choose another --out") in second.stderr
        assert "Traceback" not in second.stderr
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert first.returncode == 130


def test_a_terminal_shows_the_stage_and_a_pipe_gets_no_status_line(tmp_path):
    # (The pipe: the interrupt tests above read stderr through one.)
    import os
    import pty
    import re

    data = _rig_csv(tmp_path, 4.0)

    main, sub = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "shockfmu", "identify", str(data),
                             "--variant", "rack_pinion", "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=sub, text=True)
    os.close(sub)
    chunks = []
    while True:
        try:
            chunk = os.read(main, 4096)
        except OSError:  # the terminal closed with the process
            break
        if not chunk:
            break
        chunks.append(chunk)
    proc.wait(timeout=300)
    os.close(main)
    shown = b"".join(chunks).decode()
    assert proc.returncode == 0, shown
    # One line, redrawn in place: the stages in order, every candidate counted, then cleared.
    lines = re.findall(r"\r\x1b\[Kidentify: (.+?) \((\d+)/(\d+) effects ranked\), \d+ s", shown)
    stages = [s for s, _, _ in lines]
    total = int(lines[0][2])
    assert stages[0] == "baseline" and stages[-1] == "writing", stages
    ranking = [int(d) for s, d, _ in lines if s.startswith("ranking ")]
    assert ranking == list(range(total)) and total >= 5
    assert "ranking coulomb_friction" in stages
    assert stages[len(ranking) + 1:] == ["extending", "calibrating with the core", "writing"]
    assert shown.rpartition("effects ranked), ")[2].split("\r\x1b[K", 1)[1] == ""
