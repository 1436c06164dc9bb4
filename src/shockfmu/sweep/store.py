"""The results table of a sweep: ``DIR/runs.parquet``, written as runs finish.

While a sweep runs, every finished batch of runs becomes one small Parquet
file ``DIR/runs.parts/part-NNNNNN.parquet`` (written under a temporary name
and renamed, so a killed process leaves either the whole part or none).  At
the end the parts are consolidated into ``DIR/runs.parquet``.  An
interrupted sweep leaves parts behind; :func:`read_runs` reads the
consolidated file and the parts as one dataset, and a rerun continues from
them.  When a run appears more than once (``--retry-failed``), the row
written last wins.

``DIR/sweep.json`` holds the sweep's fingerprint (system file, FMU builds,
times, fixed values): a rerun into the same folder with different settings is
refused instead of mixing results.
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from shockfmu.errors import ParameterError
from shockfmu.outputs import replaced_atomically

__all__ = ["RUNS_FILE", "RunStore", "read_runs"]

RUNS_FILE = "runs.parquet"
PARTS_DIR = "runs.parts"
SPEC_FILE = "sweep.json"

#: Columns every row has, besides the parameters and metrics.
BOOK_COLUMNS = (("run_id", pa.string()), ("index", pa.int64()), ("status", pa.string()),
                ("error", pa.string()), ("wall_time", pa.float64()), ("worker", pa.string()))


def _files(out_dir):
    out_dir = Path(out_dir)
    files = [out_dir / RUNS_FILE] if (out_dir / RUNS_FILE).is_file() else []
    parts = out_dir / PARTS_DIR
    if parts.is_dir():
        files += sorted(p for p in parts.glob("part-*.parquet"))
    return files


def read_runs(out_dir):
    """All finished rows of the sweep in ``out_dir`` as one table.

    Parameters
    ----------
    out_dir : str or Path
        The sweep's ``--out`` folder.

    Returns
    -------
    pyarrow.Table
        One row per run (the last one written when a run was retried), in
        the sweep's run order (column ``index``).

    Raises
    ------
    ParameterError
        When the folder holds no results.
    """
    files = _files(out_dir)
    if not files:
        raise ParameterError(f"{out_dir}: no {RUNS_FILE} and no parts: not a sweep folder, "
                             "or no run has finished yet")
    tables = [pq.read_table(f) for f in files]
    table = pa.concat_tables(tables, promote_options="default") if len(tables) > 1 \
        else tables[0]
    last = {}
    for i, rid in enumerate(table.column("run_id").to_pylist()):
        last[rid] = i
    index = table.column("index").to_pylist()
    keep = sorted(last.values(), key=lambda i: index[i])
    table = table.take(pa.array(keep, type=pa.int64()))
    return table.replace_schema_metadata(tables[-1].schema.metadata)


class RunStore:
    """Write the rows of one sweep into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
    spec : shockfmu.sweep.spec.SweepSpec

    Raises
    ------
    ParameterError
        When ``out_dir`` holds a sweep with another fingerprint.
    """

    def __init__(self, out_dir, spec):
        self.out_dir = Path(out_dir)
        self.parts = self.out_dir / PARTS_DIR
        self.parts.mkdir(parents=True, exist_ok=True)
        fingerprint = spec.fingerprint()
        spec_file = self.out_dir / SPEC_FILE
        if spec_file.is_file():
            old = json.loads(spec_file.read_text(encoding="utf-8")).get("fingerprint", {})
            diff = sorted(k for k in set(old) | set(fingerprint)
                          if old.get(k) != fingerprint.get(k))
            if diff and _files(self.out_dir):
                raise ParameterError(
                    f"{self.out_dir} holds results of a sweep with other settings "
                    f"({', '.join(diff)} differ): use another --out, or delete the folder")
        spec_file.write_text(json.dumps(
            {"name": spec.name, "sweep_file": str(spec.path), "system": str(spec.system),
             "units": spec.units(), "parameters": [p.name for p in spec.parameters],
             "conditions": [p.name for p in spec.parameters if p.condition],
             "metrics": spec.metrics, "fingerprint": fingerprint}, indent=2) + "\n",
            encoding="utf-8")
        units = spec.units()
        fields = [pa.field(n, t) for n, t in BOOK_COLUMNS[:2]]
        fields += [pa.field(p.name, pa.float64(), metadata={"unit": units[p.name]})
                   for p in spec.parameters]
        fields += [pa.field(m, pa.float64(), metadata={"unit": units[m]}) for m in spec.metrics]
        fields += [pa.field(n, t) for n, t in BOOK_COLUMNS[2:]]
        self.schema = pa.schema(fields, metadata={"sweep": spec.name,
                                                  "conditions": json.dumps(
                                                      [p.name for p in spec.parameters
                                                       if p.condition])})
        existing = [int(p.stem.split("-")[1]) for p in self.parts.glob("part-*.parquet")]
        self._seq = max(existing, default=-1) + 1
        for tmp in self.parts.glob("*.tmp"):  # a part a killed process did not finish
            tmp.unlink(missing_ok=True)

    def finished(self):
        """``run_id -> status`` of every row already written.

        Returns
        -------
        dict
            ``run_id`` -> ``"ok"`` or ``"failed"`` (empty when nothing is written yet).
        """
        try:
            table = read_runs(self.out_dir)
        except ParameterError:
            return {}
        return dict(zip(table.column("run_id").to_pylist(), table.column("status").to_pylist()))

    def append(self, rows):
        """Write ``rows`` (dicts with the schema's columns) as one part file, atomically.

        Parameters
        ----------
        rows : list of dict
            Rows as :meth:`SweepPlugin.run <shockfmu.sweep.run.SweepPlugin.run>`
            returns them; missing columns are null.

        Returns
        -------
        Path or None
            The part file written (``None`` for no rows).
        """
        if not rows:
            return None
        self.parts.mkdir(parents=True, exist_ok=True)
        cols = {f.name: [r.get(f.name) for r in rows] for f in self.schema}
        table = pa.Table.from_pydict(cols, schema=self.schema)
        path = self.parts / f"part-{self._seq:06d}.parquet"
        with replaced_atomically(path) as tmp:
            pq.write_table(table, tmp)
        self._seq += 1
        return path

    def consolidate(self):
        """Merge ``runs.parquet`` and the parts into ``runs.parquet``; remove the parts.

        Returns
        -------
        Path or None
            ``DIR/runs.parquet`` (``None`` when there is nothing to merge).
        """
        files = _files(self.out_dir)
        if not files:
            return None
        table = read_runs(self.out_dir)
        dest = self.out_dir / RUNS_FILE
        with replaced_atomically(dest) as tmp:
            pq.write_table(table, tmp)
        for f in files:
            if f.parent == self.parts:
                f.unlink(missing_ok=True)
        try:
            self.parts.rmdir()  # empty now, unless another process is writing into it
        except OSError:
            pass
        return dest
