"""Sweeps on dask: the smoke sweep, a killed worker, 1 against 2 workers, failed runs,
the time limit of a run.

Every cluster binds to 127.0.0.1 and is closed by the end of its test.
"""

import os
import signal
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from shockfmu.sweep.cli import main as sweep_main
from shockfmu.sweep.run import SweepPlugin, local_cluster, run_scenario, run_sweep
from shockfmu.sweep.spec import load_sweep
from shockfmu.sweep.store import read_runs

ROOT = Path(__file__).parents[2]
SMOKE = ROOT / "ssp" / "sweeps" / "smoke.toml"
#: Columns that must not depend on where and when a run ran.
RESULT_COLUMNS = ("run_id", "index", "absorber.R_load", "road.V", "road.road_class", "P_avg",
                  "a_w", "tire_load", "x_rms", "status", "error")


@pytest.fixture
def client():
    from distributed import Client

    cluster = local_cluster(2)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def result_rows(out):
    table = read_runs(out)
    return {r["run_id"]: {k: r[k] for k in RESULT_COLUMNS} for r in table.to_pylist()}


def test_smoke_sweep_runs_and_plots(tmp_path, capsys):
    out = tmp_path / "smoke"
    assert sweep_main([str(SMOKE), "--workers", "2", "--out", str(out), "--no-progress"]) == 0
    table = pq.read_table(out / "runs.parquet")
    assert table.num_rows == 12
    assert set(table.column("status").to_pylist()) == {"ok"}
    assert len(set(table.column("run_id").to_pylist())) == 12
    for name in ("pareto.png", "parameters.png", "best.md"):
        assert (out / name).stat().st_size > 0
    text = capsys.readouterr().out
    assert "sweep done: 12 runs (12 ok, 0 failed)" in text
    # A rerun has nothing left to do and starts no cluster.
    assert sweep_main([str(SMOKE), "--out", str(out), "--no-progress", "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "0 runs (0 ok, 0 failed)" in text and "12 already done" in text


def test_one_and_two_workers_give_identical_rows(tmp_path):
    # The same FMUs, start values and step sequence give the same floating-point results
    # whichever process runs them and whatever it ran before: exact equality also shows
    # that reusing the extracted FMUs leaks no state from one run into the next.  The two
    # workers are an existing cluster, reached by its address as with --scheduler.
    from shockfmu.ssp.ssd import read_ssd

    spec = load_sweep(SMOKE)
    one = run_sweep(spec, tmp_path / "one", workers=1, progress=False)
    cluster = local_cluster(2)
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        two = run_sweep(spec, tmp_path / "two", scheduler=cluster.scheduler_address,
                        progress=False)
    finally:
        cluster.close()
    assert one.ok == two.ok == 12
    a, b = result_rows(tmp_path / "one"), result_rows(tmp_path / "two")
    assert a == b and len(a) == 12
    # And the same as the scenario run alone in this process by a fresh master.
    run = spec.runs()[7]
    system = read_ssd(spec.system)
    for key, value in run.start_values.items():
        comp, _, var = key.partition(".")
        system.component(comp).parameters[var] = value
    alone = run_scenario(system, spec.stop_time, spec.step, spec.settle, reuse_fmus=False)
    assert {m: a[run.run_id][m] for m in spec.metrics} == {m: alone[m] for m in spec.metrics}


def test_killed_worker_loses_no_finished_row_and_rerun_completes(tmp_path, client):
    assert all(a.startswith("tcp://127.0.0.1:") for a in client.scheduler_info()["workers"])
    spec = load_sweep(SMOKE)
    out = tmp_path / "killed"
    seen = {}

    def hook(rows):
        done = read_runs(out).to_pylist()
        if "killed" not in seen and len(done) >= 3:
            pids = client.run(os.getpid)  # worker address -> process id
            os.kill(next(iter(pids.values())), signal.SIGKILL)
            seen["killed"] = {r["run_id"]: r for r in done}
        elif "killed" in seen:
            seen["interrupted"] = {r["run_id"]: r for r in done}
            raise KeyboardInterrupt  # Ctrl-C after the kill: the sweep stops here

    first = run_sweep(spec, out, client=client, progress=False, on_rows=hook)
    assert first.interrupted
    kept = result_rows(out)
    before_kill, at_stop = seen["killed"], seen["interrupted"]
    assert len(at_stop) < 12  # the rerun has something to do
    # No row finished before the kill is lost or changed, none is there twice.
    assert set(before_kill) <= set(kept) and len(read_runs(out)) == len(kept)
    walls = {r["run_id"]: r["wall_time"] for r in read_runs(out).to_pylist()}
    assert all(walls[rid] == row["wall_time"] for rid, row in before_kill.items())
    assert {r["status"] for r in kept.values()} == {"ok"}
    # The rerun runs only the rest and completes the sweep.
    ran = []
    second = run_sweep(spec, out, client=client, progress=False,
                       on_rows=lambda rows: ran.extend(r["run_id"] for r in rows))
    assert not second.interrupted and second.skipped == len(kept)
    assert set(ran).isdisjoint(kept) and len(ran) == 12 - len(kept)
    final = read_runs(out).to_pylist()
    assert len(final) == 12 and {r["status"] for r in final} == {"ok"}
    assert {r["run_id"] for r in final} == {r.run_id for r in spec.runs()}
    walls = {r["run_id"]: r["wall_time"] for r in final}
    assert all(walls[rid] == row["wall_time"] for rid, row in before_kill.items())


def test_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(f"""
[sweep]
system = "{(ROOT / 'ssp' / 'quarter_car_mmr.ssd').as_posix()}"
stop_time = 0.5
step = 2e-3
[parameters."absorber.R_load"]
values = [0, 20]
unit = "ohm"
""")
    # (0 is inside the declared min = 0, which the sweep file is checked against; the FMU
    # refuses it, as it needs R_load > 0, which a modelDescription cannot declare)
    out = tmp_path / "bad"
    assert sweep_main([str(path), "--workers", "1", "--out", str(out), "--no-progress",
                       "--no-plots"]) == 1
    rows = read_runs(out).to_pylist()
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert "R_load = 0" in rows[0]["error"] and rows[0]["P_avg"] is None
    assert rows[1]["P_avg"] > 0


def test_reused_fmus_give_the_fresh_masters_metrics():
    # In-process, no cluster: two runs through the worker's plugin (extracted FMUs kept)
    # against a run that extracts everything afresh.
    from shockfmu.ssp.ssd import read_ssd

    spec = load_sweep(SMOKE)
    spec.stop_time = 1.0
    plugin = SweepPlugin(read_ssd(spec.system), spec)
    plugin.setup(None)
    runs = spec.runs()
    a = plugin.run(runs[0].index, runs[0].run_id, runs[0].values, runs[0].start_values)
    b = plugin.run(runs[5].index, runs[5].run_id, runs[5].values, runs[5].start_values)
    system = read_ssd(spec.system)
    for key, value in runs[5].start_values.items():
        comp, _, var = key.partition(".")
        system.component(comp).parameters[var] = value
    fresh = run_scenario(system, spec.stop_time, spec.step, spec.settle, reuse_fmus=False)
    assert a["status"] == b["status"] == "ok"
    assert {m: b[m] for m in spec.metrics} == {m: fresh[m] for m in spec.metrics}
    assert a["P_avg"] != b["P_avg"]


def test_kept_fmus_stay_within_the_archive_budget(tmp_path, monkeypatch):
    # The FMU files a process keeps extracted share the archive budget of a run (issue 10
    # item 6): with all but 1000 bytes of it already taken, the next FMU is not kept; the
    # run unpacks it for itself (within its own budget) and removes it when it ends.
    from shockfmu.cosim import fmi
    from shockfmu.ssp import _archive
    from shockfmu.ssp.ssd import read_ssd
    from shockfmu.sweep import run as run_mod

    monkeypatch.setitem(fmi._KEPT, "dirs", {})
    monkeypatch.setitem(fmi._KEPT, "root", None)  # (restored after the test)
    monkeypatch.setitem(fmi._KEPT, "bytes", _archive.MAX_UNPACKED_BYTES - 1000)
    monkeypatch.setitem(run_mod._WORKER_DIR, "tmp", str(tmp_path))  # this process's folder
    spec = load_sweep(SMOKE)
    spec.stop_time = 0.1
    plugin = SweepPlugin(read_ssd(spec.system), spec)
    plugin.setup(None)
    assert fmi._KEPT["root"] == str(tmp_path)
    r = spec.runs()[0]
    row = plugin.run(r.index, r.run_id, r.values, r.start_values)
    assert row["status"] == "ok", row["error"]
    assert fmi._KEPT["dirs"] == {} and not list(tmp_path.glob("shockfmu-cosim-*"))
    # Within the budget, the same run's FMUs are kept, in the worker's folder, and counted.
    monkeypatch.setitem(fmi._KEPT, "bytes", 0)
    again = plugin.run(r.index, r.run_id, r.values, r.start_values)
    assert again["status"] == "ok" and again[spec.metrics[0]] == row[spec.metrics[0]]
    assert fmi._KEPT["bytes"] > 0 and len(fmi._KEPT["dirs"]) == len(plugin.worker_system.components)
    assert sorted(Path(d).parent for d in fmi._KEPT["dirs"].values()) == [tmp_path] * len(
        fmi._KEPT["dirs"])


def test_a_run_beyond_its_time_limit_is_a_failed_row_and_a_rerun_without_it_completes(
        tmp_path, capsys):
    # Before: no limit; one slow point (a stiff parameter, a tiny internal substep) held
    # its worker for as long as it took.
    text = SMOKE.read_text().replace('"../quarter_car_mmr.ssd"',
                                     f'"{(ROOT / "ssp" / "quarter_car_mmr.ssd").as_posix()}"')
    text = text.replace("values = [5, 20, 80]", "values = [20]")
    limited = text.replace("stop_time = 2.0", "stop_time = 30.0\ntime_limit = 0.05")
    path = tmp_path / "limited.toml"
    path.write_text(limited)
    out = tmp_path / "out"
    assert sweep_main([str(path), "--workers", "2", "--out", str(out), "--no-progress",
                       "--no-plots"]) == 1
    rows = read_runs(out).to_pylist()
    assert len(rows) == 4 and {r["status"] for r in rows} == {"failed"}
    for r in rows:
        assert r["error"].startswith("CouplingError: time_limit = 0.05 s of wall time per run "
                                     "reached: stopped at t = "), r["error"]
        assert r["error"].endswith(" of 30 s")
        # stopped, not run to the end: 30 s of road take some seconds on any machine
        assert float(r["error"].split("t = ")[1].split(" s")[0]) < 30.0
    assert "4 runs (0 ok, 4 failed)" in capsys.readouterr().out
    # The limit is not part of the fingerprint: without it, --retry-failed runs them into
    # the same folder.
    path.write_text(text.replace("stop_time = 2.0", "stop_time = 30.0"))
    assert sweep_main([str(path), "--workers", "2", "--out", str(out), "--no-progress",
                       "--no-plots", "--retry-failed"]) == 0
    rows = read_runs(out).to_pylist()
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
