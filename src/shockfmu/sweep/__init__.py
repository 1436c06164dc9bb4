"""Design sweeps: many co-simulations of one system on a dask cluster.

* :mod:`shockfmu.sweep.spec`: the sweep file (TOML) and its runs;
* :mod:`shockfmu.sweep.run`: the runs on dask.distributed, the cosim adapter;
* :mod:`shockfmu.sweep.store`: ``runs.parquet``, written as runs finish;
* :mod:`shockfmu.sweep.plot`: Pareto fronts, parameter plots, best designs;
* :mod:`shockfmu.sweep.cli`: ``shockfmu sweep``.
"""

from shockfmu.sweep.spec import METRICS, SweepSpec, load_sweep, run_id
from shockfmu.sweep.store import read_runs

__all__ = ["METRICS", "SweepSpec", "load_sweep", "read_runs", "run_id"]
