"""Streamed results: the Wk filter without scipy.signal, chunked CSV, summary and envelope.

The references here are independent of the code under test: scipy's own
filter design and ``sosfilt``, numpy on the full arrays, ``np.savetxt``.
"""

import math

import numpy as np
import pytest
from scipy.signal import bilinear, sosfilt

from shockfmu.cosim import Master
from shockfmu.cosim.iso2631 import WK, WkFilter, _sections, wk_filter, wk_sos
from shockfmu.cosim.results import CsvWriter, Envelope, Recorder, Result, summarize
from shockfmu.scenarios.builtin import default_system
from shockfmu.scenarios.vehicles import static_tire_load
from shockfmu.errors import ParameterError


def _scipy_wk_sos(fs):
    """The Wk sections as designed with scipy.signal.bilinear (the reference design)."""

    def warped(f):
        return 2.0 * fs * math.tan(math.pi * f / fs)

    rows = []
    for k, (b, a) in enumerate(_sections(warped)):
        if k == 1 and WK["f2"] > 0.45 * fs:
            continue
        bz, az = bilinear(b, a, fs)
        bz = np.concatenate([np.zeros(3 - len(bz)), bz])
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.array(rows)


@pytest.mark.parametrize("fs", [100.0, 500.0, 1000.0, 4000.0], ids=lambda f: f"fs={f:g}")
def test_wk_sections_are_the_scipy_bilinear_design(fs):
    # Closed-form bilinear transform of each second-order section: the same numbers
    # as scipy.signal.bilinear up to rounding.
    np.testing.assert_allclose(wk_sos(fs), _scipy_wk_sos(fs), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("fs", [100.0, 500.0, 1000.0], ids=lambda f: f"fs={f:g}")
def test_block_filter_in_chunks_is_sosfilt(fs):
    rng = np.random.default_rng(13)
    u = rng.standard_normal(20_000) + 3.0  # an offset: the high-pass transient is in it
    ref = sosfilt(_scipy_wk_sos(fs), u)
    f = WkFilter(fs)
    pieces, i = [], 0
    for n in (1, 255, 256, 257, 3000, 7, 10_000):  # shorter, equal and longer than a block
        pieces.append(f(u[i:i + n]))
        i += n
    pieces.append(f(u[i:]))
    y = np.concatenate(pieces)
    # Rounding of a 256-term convolution against the recursion's: about 1e-13 of the
    # signal's scale at these rates (the poles stay well inside the unit circle).
    assert np.max(np.abs(y - ref)) <= 1e-11 * np.max(np.abs(ref))
    np.testing.assert_allclose(wk_filter(u, fs), ref, rtol=0, atol=1e-11 * np.max(np.abs(ref)))


def test_wk_module_does_not_import_scipy_signal():
    import subprocess
    import sys

    code = ("import sys; import shockfmu.cosim.iso2631 as w, shockfmu.cosim.results; "
            "w.wk_filter([0.0] * 1000, 500.0); print('scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ----------------------------------------------------------------------------- CSV
def _rows(n, ncols=3, seed=1):
    rng = np.random.default_rng(seed)
    return np.arange(n) * 0.5, rng.standard_normal((n, ncols))


@pytest.mark.parametrize("every", [1, 3, 7], ids=lambda e: f"every={e}")
def test_csv_in_chunks_is_savetxt_of_the_whole_thinned_and_keeps_the_last_row(tmp_path, every):
    t, y = _rows(50)
    w = CsvWriter(tmp_path / "r.csv", ["a.x", "a.y", "b.z"], {"a.x": "m"}, every=every)
    for i in range(0, 50, 6):  # chunk boundaries that do not fall on the thinning
        w.write(t[i:i + 6], y[i:i + 6])
    assert not (tmp_path / "r.csv").exists()  # only the temporary file until close()
    path = w.close()
    keep = list(range(0, 50, every))
    if keep[-1] != 49:
        keep.append(49)
    ref = tmp_path / "ref.csv"
    np.savetxt(ref, np.column_stack([t, y])[keep], delimiter=",", fmt="%.10g", comments="",
               header="time [s],a.x [m],a.y [-],b.z [-]")
    assert path.read_text() == ref.read_text()
    assert [p.name for p in tmp_path.iterdir()] != [] and \
        not any(p.name.endswith(".tmp") for p in tmp_path.iterdir())


@pytest.mark.parametrize("every", [0, -1, 2.5, "x"])
def test_csv_every_must_be_a_positive_integer(tmp_path, every):
    with pytest.raises(ParameterError, match="every"):
        CsvWriter(tmp_path / "r.csv", ["a.x"], {}, every=every)


def test_discarded_csv_leaves_the_previous_file(tmp_path):
    (tmp_path / "r.csv").write_text("old\n")
    w = CsvWriter(tmp_path / "r.csv", ["a.x"], {}, every=1)
    w.write(*_rows(5, 1))
    w.discard()
    assert (tmp_path / "r.csv").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv"]


def test_envelope_holds_each_slices_extremes():
    t, y = _rows(1000, 2, seed=3)
    env = Envelope(2, t[0], t[-1], buckets=10)
    for i in range(0, 1000, 77):
        env.feed(t[i:i + 77], y[i:i + 77])
    te, ye = env.series()
    b = np.minimum((t / ((t[-1] - t[0]) / 10)).astype(int), 9)
    for k in range(10):
        np.testing.assert_array_equal(ye[2 * k], y[b == k].min(axis=0))
        np.testing.assert_array_equal(ye[2 * k + 1], y[b == k].max(axis=0))
        assert te[2 * k] == t[b == k][0]


# ------------------------------------------------------------------ summary figures
@pytest.fixture(scope="module")
def default_run():
    """The built-in scenario (60 s), streamed in small chunks while the arrays are kept."""
    rec = Recorder(keep=True, chunk_rows=777, envelope=0)  # 777: boundaries anywhere
    r = Master(default_system()).run(60.0, progress=False, recorder=rec)
    return r, rec


def _full_array_summary(r, settle):
    """The summary figures from the full arrays, with numpy and scipy.signal.sosfilt."""
    t = r.time
    n0 = int(np.searchsorted(t, t[0] + settle))
    T = t[-1] - t[0]
    e = r["absorber.E_harvested"]
    W = (float(r.parameters["car"]["m_s"]) + float(r.parameters["car"]["m_u"])) * 9.80665
    aw = sosfilt(_scipy_wk_sos(1.0 / r.step), r["car.a_s"][n0:])

    def rms(x):
        return math.sqrt(np.mean(x * x))

    return {
        "duration": T,
        "P_avg": (e[-1] - e[0]) / T,
        "P_peak": np.max(r["absorber.P_load"]),
        "v_rms": rms(r["absorber.v"][n0:]),
        "x_rms": rms(r["absorber.x"][n0:]),
        "x_peak": np.max(np.abs(r["absorber.x"])),
        "a_w": rms(aw),
        "tire": rms(r["car.F_tire_dyn"][n0:]) / W,
        "E_mech": r["absorber.E_mech"][-1] - r["absorber.E_mech"][0],
    }


@pytest.mark.parametrize("settle", [0.0, 1.0], ids=lambda s: f"settle={s:g}")
def test_streamed_summary_of_the_default_scenario_is_the_full_array_one(default_run, settle):
    r, rec = default_run
    assert rec.count == 30_001  # 60 s at 2 ms and the start
    ref = _full_array_summary(r, settle)
    # The same run summarised while it went on (chunks of 777 rows) and from the
    # full arrays afterwards.
    if settle == rec.settle:  # the run's own recorder, its arrays put aside
        streamed = Result(**{**r.__dict__, "time": np.zeros(0), "values": {}})
    else:  # the same run again, streamed with this settle and nothing kept
        rec2 = Recorder(keep=False, chunk_rows=777, envelope=0, settle=settle)
        streamed = Master(default_system()).run(60.0, progress=False, recorder=rec2)
        assert not streamed.values
    s = streamed.summary(static_load=static_tire_load)
    m = s.absorbers["absorber"]
    got = {"duration": s.duration, "P_avg": m["P_avg"], "P_peak": m["P_peak"],
           "v_rms": m["v_rms"], "x_rms": m["x_rms"], "x_peak": m["x_peak"],
           "a_w": s.a_w["car.a_s"], "tire": s.tire_load["car.F_tire_dyn"],
           "E_mech": s.ledger.entries[0].E_mech}
    for k, v in ref.items():
        assert got[k] == pytest.approx(v, rel=1e-9), k
    # ... and summarize() of the kept arrays gives the same
    full = summarize(r, settle=settle)
    assert full.absorbers["absorber"]["v_rms"] == pytest.approx(ref["v_rms"], rel=1e-9)
    assert full.a_w["car.a_s"] == pytest.approx(ref["a_w"], rel=1e-9)


def test_a_result_without_its_arrays_refuses_another_settle(default_run):
    r, rec = default_run
    streamed = Result(**{**r.__dict__, "time": np.zeros(0), "values": {}})
    with pytest.raises(ParameterError, match="settle"):
        streamed.summary(settle=rec.settle + 2.0)


def test_stop_request_ends_the_run_after_the_step_with_a_partial_result():
    master = Master(default_system())

    class StopAfterFirstChunk(Recorder):
        def write(self, times, rows):
            super().write(times, rows)
            master.request_stop()

    rec = StopAfterFirstChunk(keep=True, chunk_rows=100, envelope=0)
    r = master.run(60.0, progress=False, recorder=rec)
    assert r.partial and "interrupted at t = 0.198" in r.partial
    assert r.accepted_steps == 99 == len(r.time) - 1  # every step done is recorded
    np.testing.assert_allclose(np.diff(r.time), 2e-3, rtol=1e-9)
    assert "PARTIAL" in r.summary().format()
    assert master.instances and all(i.phase == "freed" for i in master.instances.values())
    # the flag is cleared: the next run goes to the end
    assert master.run(0.1, progress=False).partial is None


def test_plot_of_a_streamed_run_draws_every_panel(tmp_path):
    from PIL import Image

    from shockfmu.cosim.results import plot_result

    rec = Recorder(keep=False, envelope=1000)
    streamed = Master(default_system()).run(2.0, progress=False, recorder=rec)
    path = plot_result(streamed, tmp_path)["signals"]
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape[1] == 990
    # six panels (road, body acceleration, force, power, travel, tire load), each with
    # pixels of the first line colour in it
    blue = np.all(img == (31, 119, 180), axis=2)
    rows = np.flatnonzero(blue.any(axis=1))
    bands = np.split(rows, np.flatnonzero(np.diff(rows) > 5) + 1)
    assert len(bands) == 6
    assert not list(tmp_path.glob(".*.tmp"))
