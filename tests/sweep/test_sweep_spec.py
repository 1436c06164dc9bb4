"""Sweep files: runs, units, sampling, stable run ids, and bad input."""

from pathlib import Path

import numpy as np
import pytest

from shockfmu.errors import ParameterError
from shockfmu.sweep.spec import load_sweep, run_id

SWEEPS = Path(__file__).parents[2] / "ssp" / "sweeps"
SYSTEM = (Path(__file__).parents[2] / "ssp" / "quarter_car_mmr.ssd").as_posix()
MPH = 0.44704  # [m/s] per mile per hour (exact, international mile and hour)


def write(tmp_path, body, name="s.toml"):
    path = tmp_path / name
    path.write_text(f'[sweep]\nsystem = "{SYSTEM}"\nstop_time = 1.0\nstep = 2e-3\n' + body)
    return path


def test_smoke_sweep_is_small():
    # The tests' sweep: at most 12 runs of at most 5 s (issue 15).
    spec = load_sweep(SWEEPS / "smoke.toml")
    assert len(spec.runs()) <= 12 and spec.stop_time <= 5.0


@pytest.mark.parametrize("name", ["mmr_resistance", "rack_pinion_gear", "semiactive_skyhook"])
def test_example_sweeps_load(name):
    spec = load_sweep(SWEEPS / f"{name}.toml")
    runs = spec.runs()
    assert len({r.run_id for r in runs}) == len(runs)


def test_grid_is_the_product_and_units_convert(tmp_path):
    spec = load_sweep(write(tmp_path, """
[parameters."absorber.R_load"]
start = 1
stop = 100
num = 3
scale = "log"
unit = "ohm"
[parameters."road.V"]
values = [20, 30]
unit = "mph"
"""))
    runs = spec.runs()
    assert len(runs) == 6
    assert [r.values["absorber.R_load"] for r in runs[::2]] == pytest.approx([1, 10, 100])
    assert runs[1].values["road.V"] == 30.0  # the column keeps the file's unit
    assert runs[1].start_values["road.V"] == pytest.approx(30 * MPH, rel=1e-15)


def test_run_id_is_the_start_values_not_their_spelling(tmp_path):
    in_mph = load_sweep(write(tmp_path, '[parameters."road.V"]\nvalues = [30]\nunit = "mph"\n',
                              "a.toml")).runs()[0]
    in_kmh = load_sweep(write(tmp_path, '[parameters."road.V"]\nvalues = [48.28032]\n'
                                        'unit = "km/h"\n', "b.toml")).runs()[0]
    assert in_mph.start_values["road.V"] == pytest.approx(in_kmh.start_values["road.V"],
                                                           rel=1e-15)
    assert run_id({"a.x": 1.0, "b.y": 2.0}) == run_id({"b.y": 2, "a.x": 1})
    assert run_id({"a.x": 1.0}) != run_id({"a.x": 1.0 + 1e-12})


@pytest.mark.parametrize("method", ["lhs", "random"])
def test_sampling_is_seeded_and_in_range(tmp_path, method):
    body = f"""
[parameters."controller.c_sky"]
min = 500
max = 8000
scale = "log"
[parameters."absorber.R_load"]
min = 10
max = 20
[sampling]
method = "{method}"
samples = 8
seed = 4
"""
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nsystem = "{SYSTEM.replace("mmr", "semiactive")}"\n'
                    'stop_time = 1.0\nstep = 2e-3\n' + body)
    a, b = load_sweep(path).runs(), load_sweep(path).runs()
    assert [r.run_id for r in a] == [r.run_id for r in b]
    c = np.array([r.values["controller.c_sky"] for r in a])
    r = np.array([r.values["absorber.R_load"] for r in a])
    assert np.all((c >= 500) & (c <= 8000)) and np.all((r >= 10) & (r <= 20))
    if method == "lhs":
        # Latin hypercube: each of the 8 equal strata of each range holds one sample.
        assert sorted(np.floor((r - 10) / 10 * 8).astype(int)) == list(range(8))
        assert sorted(np.floor(np.log(c / 500) / np.log(16) * 8).astype(int)) == list(range(8))


@pytest.mark.parametrize("body, message", [
    ('[parameters."shock.R_load"]\nvalues = [1]\n', "no component 'shock'"),
    ('[parameters."absorber.R_laod"]\nvalues = [1]\n', "no variable 'R_laod'"),
    ('[parameters."absorber.F"]\nvalues = [1]\n', "absorber.F is an output"),
    ('[parameters."absorber.R_load"]\nvalues = [1]\nunit = "m/s"\n', "unit 'm/s' does not"),
    ('[parameters."absorber.R_load"]\nmin = 5\nmax = 1\n', "min = 5, max = 1"),
    ('[parameters."absorber.R_load"]\nmin = 1\nmax = 5\n', "need a [sampling] table"),
    ('[parameters."absorber.R_load"]\nvalues = []\n', "non-empty list"),
    ('[parameters."absorber.R_load"]\nvalues = [1]\n[sampling]\nmethod = "lhs"\n'
     'samples = 4\n', "seed = None"),
    ('metrics = ["P_avg", "power"]\n', "unknown metrics ['power']"),
    ('stop = 3\n', "unknown keys ['stop']"),
    ('time_limit = -1\n', "time_limit = -1 s: must be a number > 0 (wall time per run)"),
    ('time_limit = "1 h"\n', "time_limit = '1 h' s: must be a number > 0"),
    # Outside the range the FMU declares: before, the sweep ran and each of those runs was a
    # failed row with fmi2SetReal's error (a typo found the morning after an overnight sweep).
    ('[parameters."absorber.R_load"]\nvalues = [5, -20, 80]\n',
     "-20 ohm outside what the FMU declares for absorber.R_load (min = 0.0 ohm): every run "
     "there would fail"),
    ('[parameters."absorber.R_load"]\nvalues = [-0.02, 0.08]\nunit = "kohm"\n',
     "-0.02 kohm outside what the FMU declares for absorber.R_load (min = 0.0 ohm)"),
    ('[parameters."absorber.R_load"]\nmin = -5\nmax = 80\n[sampling]\nmethod = "lhs"\n'
     'samples = 4\nseed = 1\n', "-5 ohm outside what the FMU declares for absorber.R_load"),
    ('[fixed]\n"absorber.k_e" = -0.5\n', "[fixed]: -0.5 V.s/rad outside what the FMU "
                                         "declares for absorber.k_e (min = 0.0 V.s/rad)"),
])
def test_bad_sweep_files_name_the_problem(tmp_path, body, message):
    with pytest.raises(ParameterError) as err:
        load_sweep(write(tmp_path, body))
    assert message in str(err.value)


def test_missing_times_and_system(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nsystem = "nowhere.ssd"\nstep = 0\n')
    with pytest.raises(ParameterError) as err:
        load_sweep(path)
    text = str(err.value)
    assert "nowhere.ssd': no such file" in text
    assert "'stop_time' [s] is missing" in text and "step = 0 s" in text
