"""Results: Wk weighting, CSV with units, summary, plots, progress bar."""

import io
import math

import numpy as np
import pytest
from scipy.signal import sosfreqz

from unit_fmus import build_test_fmus

from shockfmu.cosim import Master, write_csv
from shockfmu.cosim.iso2631 import wk_gain, wk_rms, wk_sos
from shockfmu.cosim.results import ProgressBar, plot_result, summarize
from shockfmu.fmu.build import ensure_built
from shockfmu.scenarios.vehicles import static_tire_load
from shockfmu.ssp.model import Component, Connection, System

# ISO 2631-1:1997 Table 3, frequency weighting Wk (factor / 1000 in the table),
# at one-third-octave band centres [Hz].
WK_TABLE = {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 5.0: 1.039, 6.3: 1.054,
            8.0: 1.036, 12.5: 0.902, 16.0: 0.768, 31.5: 0.405, 63.0: 0.186}


@pytest.mark.parametrize("f", list(WK_TABLE), ids=lambda f: f"{f:g}Hz")
def test_analog_wk_matches_the_standard_table(f):
    assert wk_gain(f) == pytest.approx(WK_TABLE[f], rel=0.01)


@pytest.mark.parametrize("fs", [1000.0, 500.0], ids=lambda fs: f"fs={fs:g}")
def test_digital_wk_matches_the_table_within_3_percent(fs):
    freqs = [f for f in WK_TABLE if f < 0.1 * fs]
    _, h = sosfreqz(wk_sos(fs), worN=freqs, fs=fs)
    assert np.abs(h) == pytest.approx([WK_TABLE[f] for f in freqs], rel=0.03)


def test_wk_rms_of_a_sine():
    # a = sin(2 pi 4 t): a_w = Wk(4 Hz) / sqrt(2) once the filter has settled.
    fs, f = 1000.0, 4.0
    t = np.arange(0.0, 30.0, 1.0 / fs)
    aw = wk_rms(np.sin(2.0 * math.pi * f * t), fs, settle=10.0)
    assert aw == pytest.approx(WK_TABLE[f] / math.sqrt(2.0), rel=0.01)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    fmus = build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")
    rack = ensure_built(["rack_pinion"])["rack_pinion"]
    system = System("ring-down", [
        Component("absorber", str(rack)),
        Component("mass", str(fmus["mass_spring"]), parameters={"x0": 0.05}),
    ], [Connection("mass", "x", "absorber", "x"), Connection("mass", "v", "absorber", "v"),
        Connection("absorber", "F", "mass", "F")])
    return Master(system, step=1e-3).run(1.0, progress=False)


def test_csv_header_has_units(result, tmp_path):
    path = write_csv(result, tmp_path / "r.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[0] == "time [s]"
    for col in ("absorber.F [N]", "absorber.P_load [W]", "absorber.E_harvested [J]",
                "mass.x [m]", "mass.a [m/s2]", "absorber.v [m/s]"):
        assert col in header
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (len(result.time), len(header))
    assert data[:, header.index("absorber.F [N]")] == pytest.approx(result["absorber.F"],
                                                                    rel=1e-9, abs=1e-9)


def test_summary_figures(result):
    s = summarize(result)
    m = s.absorbers["absorber"]
    e = result["absorber.E_harvested"]
    assert m["P_avg"] == pytest.approx((e[-1] - e[0]) / 1.0)
    assert m["P_peak"] == pytest.approx(np.max(result["absorber.P_load"]))
    assert m["v_rms"] == pytest.approx(np.sqrt(np.mean(result["mass.v"] ** 2)))
    assert m["x_peak"] == pytest.approx(0.05)
    assert s.P_avg_total == pytest.approx(m["P_avg"])
    text = s.format()
    assert "P_avg" in text and "energy ledger" in text


def test_tire_load_and_wk_figures_of_a_vehicle():
    # A hand-made result: a_s = sin(2 pi 4 t), F_tire_dyn = 0.1 W sin(...).
    fs = 500.0
    t = np.arange(0.0, 20.0, 1.0 / fs)
    a = np.sin(2.0 * math.pi * 4.0 * t)
    W = (250.0 + 37.5) * 9.80665
    from shockfmu.cosim.results import Result

    r = Result("hand-made", t, {"car.a_s": a, "car.F_tire_dyn": 0.1 * W * a}, {},
               "gauss-seidel", 1.0 / fs, 0, 1e-3, len(t) - 1, 0, np.diff(t),
               parameters={"car": {"m_s": 250.0, "m_u": 37.5}})
    s = summarize(r, settle=5.0, static_load=static_tire_load)
    assert s.a_w["car.a_s"] == pytest.approx(WK_TABLE[4.0] / math.sqrt(2.0), rel=0.02)
    assert s.tire_load["car.F_tire_dyn"] == pytest.approx(0.1 / math.sqrt(2.0), rel=1e-3)
    # The master knows no vehicle: without a rule (or a load) the ratio is unknown, and a
    # number or a dict given instead is used as it is.
    assert summarize(r, settle=5.0).tire_load["car.F_tire_dyn"] is None
    assert "n/a (static load unknown)" in summarize(r, settle=5.0).format()
    assert summarize(r, settle=5.0, static_load=W / 2).tire_load["car.F_tire_dyn"] == \
        pytest.approx(0.2 / math.sqrt(2.0), rel=1e-3)
    assert summarize(r, settle=5.0, static_load={"car": W}).tire_load["car.F_tire_dyn"] == \
        pytest.approx(0.1 / math.sqrt(2.0), rel=1e-3)


def test_tire_load_of_a_full_car_uses_each_corners_static_load():
    # Each corner's static load as the full car unit computes it (its lift-off bound);
    # together they carry the whole car: (m_s + 2 m_u_f + 2 m_u_r) g.
    from quarter_car.full_car import CORNERS, FullCar
    from shockfmu.cosim.results import Result

    car = FullCar()
    p = car.p
    assert sum(car.W) == pytest.approx((p["m_s"] + 2 * p["m_u_f"] + 2 * p["m_u_r"]) * 9.80665)
    fs = 500.0
    t = np.arange(0.0, 10.0, 1.0 / fs)
    a = np.sin(2.0 * math.pi * 3.0 * t)
    values = {f"car.F_tire_dyn_{c}": 0.2 * W * a for c, W in zip(CORNERS, car.W)}
    r = Result("hand-made", t, values, {}, "gauss-seidel", 1.0 / fs, 0, 1e-3, len(t) - 1, 0,
               np.diff(t), parameters={"car": dict(p)})
    s = summarize(r, static_load=static_tire_load)
    for c in CORNERS:
        assert s.tire_load[f"car.F_tire_dyn_{c}"] == pytest.approx(0.2 / math.sqrt(2.0), rel=1e-3)
    assert "n/a" not in s.format()


def test_plot_writes_a_png(result, tmp_path):
    paths = plot_result(result, tmp_path)
    assert paths["signals"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_progress_bar_only_after_the_delay():
    out = io.StringIO()
    bar = ProgressBar(0.0, 10.0, delay=0.0, stream=out)
    bar.update(5.0)
    bar.close()
    assert "50.0%" in out.getvalue() and out.getvalue().endswith("\n")
    quiet = io.StringIO()
    bar = ProgressBar(0.0, 10.0, delay=60.0, stream=quiet)
    bar.update(5.0)
    bar.close()
    assert quiet.getvalue() == ""


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _drive(stream, wall=600.0, tick=0.05):
    """A run of ``wall`` seconds reporting every ``tick`` s of a fake clock."""
    clock = [0.0]
    bar = ProgressBar(0.0, 600.0, stream=stream, clock=lambda: clock[0])
    while clock[0] < wall:
        clock[0] += tick
        bar.update(clock[0])
    bar.close()
    return stream.getvalue()


def test_progress_bar_in_a_log_file_is_a_line_every_ten_seconds():
    # Before: a run logged to a file (a batch job's ``> log 2>&1``) wrote a redraw every
    # 0.2 s joined by carriage returns: here 2800 of them, one line of 239 kB, for ten
    # minutes of wall time.
    text = _drive(io.StringIO())
    lines = text.splitlines()
    assert "\r" not in text
    assert 59 <= len(lines) <= 61, len(lines)  # (600 - 2 s delay) / 10 s, and the last
    assert lines[-1] == "[" + "#" * 30 + "] 100.0%  t = 600 / 600 s  elapsed 600 s  eta 0 s"
    on_a_terminal = _drive(_Terminal())
    assert on_a_terminal.count("\r") > 2000  # at most every 0.2 s
    assert on_a_terminal.endswith("] 100.0%  t = 600 / 600 s  elapsed 600 s  eta 0 s \n")
