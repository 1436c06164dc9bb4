"""Implausible scales warn, what cannot be right is refused, bad values get a message.

Issue 10 item 8: displacement in mm read as m, a velocity beyond any absorber,
``smoothing_window`` of "abc", NaN or 1e300 in a sidecar, unknown sidecar keys,
an all-zero force, a bad ``--out`` or ``--penalty``: each ends in one line
naming the thing and the value (exit status 2), never a traceback. So does a force
or a voltage of the opposite sign (``shockfmu.identify.check_signs``), which before
ran to "no effect pays" with every model at an NRMSE of 1.
"""

import json
import math

import numpy as np
import pytest

from shockfmu.identify.cli import main


def write(folder, name="bench", scale=1.0, force=None, meta=None, velocity=None, T=4.0):
    t = np.arange(0.0, T, 2e-3)
    x = 0.01 * np.sin(2 * math.pi * 1.5 * t)
    v = 0.01 * 2 * math.pi * 1.5 * np.cos(2 * math.pi * 1.5 * t)
    F = 3000.0 * v + 30.0 * np.sign(v) if force is None else force(t)
    cols = [t, scale * x, F]
    header = "time,displacement,force"
    if velocity is not None:
        cols.insert(2, velocity * v)
        header = "time,displacement,velocity,force"
    path = folder / f"{name}.csv"
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="",
               fmt="%.10g")
    (folder / f"{name}.json").write_text(json.dumps(meta if meta is not None
                                                    else {"variant": "viscous"}))
    return str(path)


def run(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    return rc, cap.err


def test_displacement_in_mm_warns_and_names_the_column(tmp_path, capsys):
    # 0.6 m half range: no absorber of the thesis moves that far, but it is not impossible
    p = write(tmp_path, scale=60.0)
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"))
    assert rc == 0
    line = [x for x in err.splitlines() if x.startswith("warning:")]
    assert any("'displacement'" in x and "0.6 m" in x for x in line), err
    assert len(line) == len(set(line)), err  # printed once, as the data are loaded
    assert not any("'velocity'" in x for x in line), err  # 5.7 m/s: below 10 m/s


def test_velocity_over_10_m_per_s_warns(tmp_path, capsys):
    p = write(tmp_path, velocity=200.0)
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"))
    assert rc == 0
    assert any(x.startswith("warning:") and "column 'velocity'" in x and "10 m/s" in x
               for x in err.splitlines()), err


def test_displacement_in_mm_as_m_is_refused(tmp_path, capsys):
    # +-10 mm written in mm: 10 "m" of travel cannot be right
    rc, err = run(capsys, write(tmp_path, scale=1000.0), "--out", str(tmp_path / "o"))
    assert rc == 2
    assert err.startswith("error:") and "'displacement'" in err and "mm" in err


def test_all_zero_force_is_refused(tmp_path, capsys):
    p = write(tmp_path, force=lambda t: np.zeros_like(t))
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"))
    assert rc == 2
    assert "column 'force' is 0 in every row" in err


@pytest.mark.parametrize("value,message", [
    ("abc", "smoothing_window = 'abc': must be a number"),
    (float("nan"), "smoothing_window = nan: must be finite"),
    (1e300, "smoothing_window = 1e+300 s: must be at most half the record"),
    (-0.01, "smoothing_window = -0.01 s: must be > 0"),
], ids=["abc", "nan", "1e300", "negative"])
def test_bad_smoothing_window_in_sidecar(tmp_path, capsys, value, message):
    p = write(tmp_path, meta={"variant": "viscous", "smoothing_window": value})
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"))
    assert rc == 2
    assert message in err, err


def test_unknown_sidecar_key_is_refused(tmp_path, capsys):
    p = write(tmp_path, meta={"variant": "viscous", "R_extrenal": 10.0})
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"))
    assert rc == 2
    assert "unknown key 'R_extrenal'" in err


def test_parameter_outside_the_fmu_range_is_refused(tmp_path, capsys):
    meta = {"variant": "rack_pinion", "eta": 1.5, "R_external": 1.0}
    rc, err = run(capsys, write(tmp_path, meta=meta), "--out", str(tmp_path / "o"))
    assert rc == 2
    assert "eta" in err and "1.5" in err


def test_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    rc, err = run(capsys, write(tmp_path), "--out", str(f))
    assert rc == 2
    assert "is a file" in err


@pytest.mark.parametrize("value", ["nan", "-1"])
def test_bad_penalty(tmp_path, capsys, value):
    rc, err = run(capsys, write(tmp_path), "--out", str(tmp_path / "o"), "--penalty", value)
    assert rc == 2
    assert "--penalty" in err


def test_set_unknown_name_and_non_number(tmp_path, capsys):
    p = write(tmp_path)
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"), "--set", "smoothing_window=abc")
    assert rc == 2 and "NAME=NUMBER" in err
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"), "--set", "c_damp=3")
    assert rc == 2 and "unknown key 'c_damp'" in err
    rc, err = run(capsys, p, "--out", str(tmp_path / "o"), "--set", "smoothing_window=nan")
    assert rc == 2 and "must be finite" in err


def _negated(folder, column):
    """The README's bench example with one column's sign turned."""
    import csv
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "docs" / "examples" / "rack_pinion_bench.csv"
    rows = list(csv.reader(src.open()))
    j = rows[0].index(column)
    path = folder / f"neg_{column}.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(rows[0])
        w.writerows(r[:j] + [repr(-float(r[j]))] + r[j + 1:] for r in rows[1:])
    shutil.copy(src.with_suffix(".json"), path.with_suffix(".json"))
    return str(path)


def test_a_force_of_the_opposite_sign_is_refused(tmp_path, capsys):
    # Before: "the baseline is enough; no effect pays" (force NRMSE 1.0), and an .ssv.
    rc, err = run(capsys, _negated(tmp_path, "force"), "--out", str(tmp_path / "o"))
    assert rc == 2 and not list((tmp_path / "o").glob("*.ssv"))
    assert err.startswith("error: neg_force.csv: column 'force': the absorber gives out 22 J")
    assert "(100% of the power that flows through it)" in err and "negate the column" in err


def test_a_voltage_of_the_opposite_polarity_is_refused(tmp_path, capsys):
    # Before: voltage NRMSE 1.0 for every model, and the force's backlash found weakly
    # (score 0.034 against 3.135, held-out force NRMSE 0.17 against 0.022).
    rc, err = run(capsys, _negated(tmp_path, "voltage"), "--out", str(tmp_path / "o"))
    assert rc == 2 and not list((tmp_path / "o").glob("*.ssv"))
    assert err.startswith("error: neg_voltage.csv: column 'voltage': correlation -1.00 with "
                          "the voltage the shipped rack_pinion FMU gives for this motion")


def test_a_slow_bench_test_is_identified(tmp_path, capsys):
    # A 0.1 Hz stroke (period 10 s): 3000 N s/m with 30 N of Coulomb friction, 1 N of noise.
    # Before: "error: t_delay = 1.125 s: must be <= 1", the sensor delay's search range (0.15
    # of the period) running past the FMU's bound.
    t = np.arange(0.0, 40.0, 0.02)
    v = 0.02 * 2 * math.pi * 0.1 * np.cos(2 * math.pi * 0.1 * t)
    F = 3000.0 * v + 30.0 * np.sign(v) + np.random.default_rng(0).normal(0.0, 1.0, len(t))
    path = tmp_path / "slow.csv"
    np.savetxt(path, np.column_stack([t, 0.02 * np.sin(2 * math.pi * 0.1 * t), F]),
               delimiter=",", header="time,displacement,force", comments="", fmt="%.10g")
    (tmp_path / "slow.json").write_text(json.dumps({"variant": "viscous"}))
    rc, err = run(capsys, str(path), "--out", str(tmp_path / "o"))
    assert rc == 0, err
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert rep["verdict"] == "coulomb_friction"


def test_time_in_ms_is_refused_before_the_fit(tmp_path, capsys):
    # The README's 1 kHz bench example with its time in ms: 1 s between samples. Before, it
    # ran into the same t_delay error; with that fixed, into core runs of 10^4 substeps a
    # sample (minutes for one candidate).
    import csv
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "docs" / "examples" / "rack_pinion_bench.csv"
    rows = list(csv.reader(src.open()))
    path = tmp_path / "ms.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(rows[0])
        w.writerows([repr(1000.0 * float(r[0]))] + r[1:] for r in rows[1:])
    shutil.copy(src.with_suffix(".json"), path.with_suffix(".json"))
    rc, err = run(capsys, str(path), "--out", str(tmp_path / "o"))
    assert rc == 2
    assert err == ("error: ms.csv: column 'time': the motion's peak speed is 6.35e-05 m/s with "
                   "1 s between samples; no bench test of a shock absorber is that slow (if "
                   "time is in ms, say so in its header: 'time [ms]')\n")


def test_of_several_files_the_one_with_the_opposite_sign_is_named(tmp_path, capsys):
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "docs" / "examples" / "rack_pinion_bench.csv"
    good = tmp_path / "good.csv"
    shutil.copy(src, good)
    shutil.copy(src.with_suffix(".json"), good.with_suffix(".json"))
    rc, err = run(capsys, str(good), _negated(tmp_path, "voltage"), "--out", str(tmp_path / "o"))
    assert rc == 2
    assert err.startswith("error: neg_voltage.csv: column 'voltage'") and "good.csv" not in err
