"""The example sweeps: each runs, and the resistance sweep shows what the README says."""

import re
from pathlib import Path

import numpy as np
import pytest

from shockfmu.ssp.ssd import read_ssd
from shockfmu.sweep.plot import designs, plot_sweep
from shockfmu.sweep.run import SweepPlugin, run_sweep
from shockfmu.sweep.spec import load_sweep
from shockfmu.sweep.store import read_runs

ROOT = Path(__file__).parents[2]
SWEEPS = ROOT / "ssp" / "sweeps"


@pytest.mark.parametrize("name", ["rack_pinion_gear", "semiactive_skyhook"])
def test_example_sweep_runs_its_first_and_last_point(name):
    # In this process, 1 s instead of 10 s: the systems, parameter names and units work.
    spec = load_sweep(SWEEPS / f"{name}.toml")
    spec.stop_time = 1.0
    spec.settle = 0.2
    plugin = SweepPlugin(read_ssd(spec.system), spec)
    plugin.setup(None)
    for r in (spec.runs()[0], spec.runs()[-1]):
        row = plugin.run(r.index, r.run_id, r.values, r.start_values)
        assert row["status"] == "ok", row["error"]
        assert row["P_avg"] > 0 and row["a_w"] > 0


def test_resistance_sweep_has_a_power_maximum_and_the_readme_table(tmp_path):
    spec = load_sweep(SWEEPS / "mmr_resistance.toml")
    out = tmp_path / "res"
    outcome = run_sweep(spec, out, workers=2, progress=False)
    assert outcome.ok == 32
    table = read_runs(out)
    ds = sorted(designs(table, [p.name for p in spec.parameters],
                        [p.name for p in spec.parameters if p.condition], spec.metrics),
                key=lambda d: d["absorber.R_load"])
    power = np.array([d["P_avg"] for d in ds])
    a_w = np.array([d["a_w"] for d in ds])
    # The power maximum lies inside the swept range, and comfort improves with R_load.
    assert 0 < int(np.argmax(power)) < len(ds) - 1
    assert np.all(np.diff(a_w) < 0)
    paths = plot_sweep(out)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    shown = re.search(r"\| absorber.R_load \[ohm\].*?\n```", readme, re.S).group(0)
    shown = [line for line in shown.splitlines() if line.startswith("|")]
    printed = [line for line in paths["table"].splitlines() if line.startswith("|")]
    assert printed == shown
