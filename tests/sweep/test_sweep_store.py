"""The results table: parts written as runs finish, read back as one dataset."""

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from shockfmu.errors import ParameterError
from shockfmu.sweep.plot import pareto_front
from shockfmu.sweep.spec import load_sweep
from shockfmu.sweep.store import RunStore, read_runs

SMOKE = Path(__file__).parents[2] / "ssp" / "sweeps" / "smoke.toml"


def rows(spec, runs, status="ok", wall=1.0):
    return [{"run_id": r.run_id, "index": r.index, **r.values,
             **{m: float(r.index) for m in spec.metrics}, "status": status,
             "error": None if status == "ok" else "boom", "wall_time": wall, "worker": "w"}
            for r in runs]


def test_parts_read_as_one_table_and_consolidate(tmp_path):
    spec = load_sweep(SMOKE)
    runs = spec.runs()
    store = RunStore(tmp_path, spec)
    store.append(rows(spec, runs[5:7]))
    store.append(rows(spec, runs[0:2], status="failed"))
    table = read_runs(tmp_path)  # before consolidation: the parts
    assert table.column("index").to_pylist() == [0, 1, 5, 6]
    assert table.schema.field("road.V").metadata[b"unit"] == b"mph"
    # A retried run: the row written last wins.
    store.append(rows(spec, runs[0:1], wall=2.0))
    store.consolidate()
    assert not list((tmp_path / "runs.parts").glob("*.parquet"))
    table = pq.read_table(tmp_path / "runs.parquet")
    assert table.column("status").to_pylist() == ["ok", "failed", "ok", "ok"]
    assert table.column("wall_time").to_pylist()[0] == 2.0
    assert RunStore(tmp_path, spec).finished() == dict(
        zip(table.column("run_id").to_pylist(), table.column("status").to_pylist()))


def test_a_write_that_fails_leaves_the_results_as_they_were(tmp_path, monkeypatch):
    # A full disk while runs.parquet is merged: the earlier table and the parts stay, and
    # no half-written file is left (the write goes through a temporary name).
    spec = load_sweep(SMOKE)
    runs = spec.runs()
    store = RunStore(tmp_path, spec)
    store.append(rows(spec, runs[0:2]))
    store.consolidate()
    before = (tmp_path / "runs.parquet").read_bytes()
    store.append(rows(spec, runs[2:4]))
    real = pq.write_table

    def full_disk(table, where, **kwargs):
        Path(where).write_bytes(b"PAR1 half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full_disk)
    with pytest.raises(OSError, match="No space left"):
        store.consolidate()
    with pytest.raises(OSError, match="No space left"):
        store.append(rows(spec, runs[4:5]))
    monkeypatch.setattr(pq, "write_table", real)
    assert (tmp_path / "runs.parquet").read_bytes() == before
    assert sorted(p.name for p in (tmp_path / "runs.parts").iterdir()) == ["part-000001.parquet"]
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    assert read_runs(tmp_path).column("index").to_pylist() == [0, 1, 2, 3]


def test_rerun_with_other_settings_is_refused(tmp_path):
    spec = load_sweep(SMOKE)
    RunStore(tmp_path, spec).append(rows(spec, spec.runs()[:1]))
    spec.stop_time = 3.0
    with pytest.raises(ParameterError, match="stop_time"):
        RunStore(tmp_path, spec)


def test_no_results_is_a_clear_error(tmp_path):
    with pytest.raises(ParameterError, match="no runs.parquet"):
        read_runs(tmp_path)


def test_pareto_front_against_the_definition():
    # Brute force: a point is on the front when no other is at least as good in both
    # objectives (more power, less acceleration) and better in one.
    import numpy as np

    rng = np.random.default_rng(3)
    pts = rng.random((60, 2))
    mask = pareto_front(pts, [True, False])
    for i, (p, a) in enumerate(pts):
        dominated = any(q >= p and b <= a and (q > p or b < a) for q, b in pts)
        assert mask[i] == (not dominated)
    assert mask.sum() >= 1
