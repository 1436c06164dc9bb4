"""Loading and validating measured data; the differentiator."""

import json

import numpy as np
import pytest

from shockfmu.errors import DataError
from shockfmu.identify.data import find_cycles, load, local_poly_derivatives


def _write(path, header, rows):
    with open(path, "w") as fh:
        fh.write(",".join(header) + "\n")
        for r in rows:
            fh.write(",".join(str(c) for c in r) + "\n")
    return str(path)


def _sine_rows(n=400, f=2.0, fs=100.0):
    t = np.arange(n) / fs
    return [(ti, 0.01 * np.sin(2 * np.pi * f * ti), 100 * np.cos(2 * np.pi * f * ti))
            for ti in t]


HEADER = ("time", "displacement", "force")


def test_missing_column_is_named(tmp_path):
    p = _write(tmp_path / "a.csv", ("time", "force"), [(0, 1), (1, 2)])
    with pytest.raises(DataError, match="missing column 'displacement'"):
        load(p)


def test_needs_force_or_voltage(tmp_path):
    p = _write(tmp_path / "a.csv", ("time", "displacement"), [(0, 1), (1, 2)])
    with pytest.raises(DataError, match="'force' or a 'voltage'"):
        load(p)


def test_non_numeric_cell_names_row_and_column(tmp_path):
    rows = _sine_rows()
    rows[4] = (rows[4][0], "abc", rows[4][2])
    p = _write(tmp_path / "a.csv", HEADER, rows)
    with pytest.raises(DataError, match=r"row 6, column 'displacement': 'abc' is not a number"):
        load(p)


def test_nan_names_row_and_column(tmp_path):
    rows = _sine_rows()
    rows[10] = (rows[10][0], rows[10][1], "nan")
    p = _write(tmp_path / "a.csv", HEADER, rows)
    with pytest.raises(DataError, match=r"row 12, column 'force': nan is not finite"):
        load(p)


def test_time_not_increasing_names_row(tmp_path):
    rows = _sine_rows()
    rows[20] = (rows[19][0],) + rows[20][1:]
    p = _write(tmp_path / "a.csv", HEADER, rows)
    with pytest.raises(DataError, match=r"row 22, column 'time'.*strictly increasing"):
        load(p)


def test_fewer_than_two_cycles(tmp_path):
    p = _write(tmp_path / "a.csv", HEADER, _sine_rows(n=120))  # 1.2 cycles
    with pytest.raises(DataError, match="at least two are needed"):
        load(p)


def test_sidecar_unknown_variant(tmp_path):
    p = _write(tmp_path / "a.csv", HEADER, _sine_rows())
    (tmp_path / "a.json").write_text(json.dumps({"variant": "hydraulic"}))
    with pytest.raises(DataError, match="variant = 'hydraulic'"):
        load(p)


def test_options_override_sidecar(tmp_path):
    p = _write(tmp_path / "a.csv", HEADER, _sine_rows())
    (tmp_path / "a.json").write_text(json.dumps({"variant": "viscous", "R_external": 3.0}))
    (rec,) = load(p, variant="rack_pinion")
    assert rec.meta["variant"] == "rack_pinion"
    assert rec.meta["R_external"] == 3.0
    assert rec.n_cycles == 6  # 8 periods; the first and last are not closed by a start


def test_all_problems_listed(tmp_path):
    rows = _sine_rows()
    rows[3] = (rows[3][0], "x", rows[3][2])
    rows[7] = (rows[7][0], rows[7][1], "y")
    p = _write(tmp_path / "a.csv", HEADER, rows)
    with pytest.raises(DataError) as exc:
        load(p)
    assert "row 5" in str(exc.value) and "row 9" in str(exc.value)


@pytest.mark.parametrize("uneven", [False, True], ids=["uniform", "uneven"])
def test_differentiator_exact_on_cubic(uneven):
    # a cubic is reproduced exactly by the local cubic fit (analytic derivatives)
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 301)
    if uneven:
        t = np.sort(t + rng.uniform(-0.3, 0.3, len(t)) * (t[1] - t[0]))
    x = 2.0 * t ** 3 - t ** 2 + 0.5 * t
    xs, dx, ddx = local_poly_derivatives(t, x, 6)
    assert np.allclose(xs, x, atol=1e-10)
    assert np.allclose(dx, 6 * t ** 2 - 2 * t + 0.5, atol=1e-8)
    assert np.allclose(ddx, 12 * t - 2, atol=1e-6)


def test_derived_velocity_of_noisy_sine(tmp_path):
    # 5 um noise on a 10 mm, 2 Hz sine at 500 Hz: velocity within 2 % RMS
    fs, f = 500.0, 2.0
    t = np.arange(0, 3.0, 1 / fs)
    rng = np.random.default_rng(7)
    x = 0.01 * np.sin(2 * np.pi * f * t) + rng.normal(0, 5e-6, len(t))
    p = _write(tmp_path / "a.csv", HEADER, zip(t, x, 100.0 * np.cos(2 * np.pi * f * t)))
    (rec,) = load(p)
    v_true = 0.01 * 2 * np.pi * f * np.cos(2 * np.pi * f * t)
    err = np.sqrt(np.mean((rec.v - v_true) ** 2)) / np.sqrt(np.mean(v_true ** 2))
    assert err < 0.02


def test_find_cycles_ignores_noise():
    t = np.linspace(0, 5, 5001)
    rng = np.random.default_rng(0)
    x = np.sin(2 * np.pi * t) + rng.normal(0, 0.05, len(t))
    assert len(find_cycles(x)) - 1 == 3  # starts at t = 1, 2, 3, 4 s


def test_acceleration_noise_chosen_from_the_data(tmp_path):
    # Issue 9: +-10 mm at 1.5 Hz, 1 kHz, 5 um RMS noise. A 17-sample Savitzky-Golay second
    # derivative (period / 40) carries about 0.11 m/s^2 of noise, 29 N on 250 kg. The
    # spectral estimate, cut off where the motion leaves the noise (estimated from the data),
    # stays below 0.01 m/s^2 RMS away from the ends (2.5 N on 250 kg, near the 2 N force noise).
    fs, f = 1000.0, 1.5
    t = np.arange(0, 8.0, 1 / fs)
    rng = np.random.default_rng(5)
    w = 2 * np.pi * f
    x = 0.01 * np.sin(w * t) + rng.normal(0, 5e-6, len(t))
    p = _write(tmp_path / "a.csv", HEADER, zip(t, x, 100.0 * np.cos(w * t)))
    (rec,) = load(p)
    a_true = -0.01 * w * w * np.sin(w * t)
    inner = slice(100, -100)
    assert np.sqrt(np.mean((rec.a - a_true)[inner] ** 2)) < 0.01
    _, _, a_sg = local_poly_derivatives(t, x, 8, 3)
    assert np.sqrt(np.mean((a_sg - a_true)[inner] ** 2)) > 0.05  # the old estimator
