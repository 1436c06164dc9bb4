"""Measured tables in the dialects that benches, loggers and spreadsheets write.

Before, the three readers of measured tables (identify's data, the bench rig's stroke
replay, the road profile) each read their own CSV.
- A spreadsheet's "CSV UTF-8" starts with a byte-order mark: identify said "missing column
  'time' (header: \\ufefftime, ...)".
- A ``;``-separated export said "missing column 'time' (header: time;displacement;force)".
- A header with units, ``time [s]``, was not recognised either.
- The road profile split ``1,0;0,020`` (a decimal comma) into the four numbers 1, 0, 0, 020
  and took the first two: a profile sampled at whole seconds replayed a flat road without a
  word. It also passed over a line that did not parse in the middle of its data.
- A time that did not increase was reported as ``np.float64(0.002) s``, once per row.

Now all three go through :mod:`shockfmu.tables`. The same motion written in every dialect
loads to the same numbers. A header's unit scales the column to SI, and one that is not the
column's is refused with the units it may take.
"""

import numpy as np
import pytest

from quarter_car.road import KINDS, RoadProfile
from shockfmu.errors import DataError, ParameterError
from shockfmu.identify.data import load
from shockfmu.physics.rig import BenchRig
from shockfmu.tables import read_rows, scale_of, sniff, to_float

N = 1500
T = np.arange(N) * 1e-3  # 1 kHz
X = 0.012 * np.sin(2 * np.pi * 3.0 * T)  # m
F = 1500.0 * np.cos(2 * np.pi * 3.0 * T) + 7.25  # N


def _write(path, text, encoding="utf-8"):
    path.write_bytes(text.encode(encoding))
    return str(path)


def _table(sep=",", names=("time", "displacement", "force"), scale=(1.0, 1.0, 1.0),
           comma=False, eol="\n", bom=False, preamble=""):
    def cell(v):
        s = repr(float(v))
        return s.replace(".", ",") if comma else s
    lines = [sep.join(names)]
    lines += [sep.join(cell(v / k) for v, k in zip(row, scale)) for row in zip(T, X, F)]
    return ("\ufeff" if bom else "") + preamble + eol.join(lines) + eol


DIALECTS = {
    "bom_crlf": dict(bom=True, eol="\r\n"),
    "semicolon_decimal_comma": dict(sep=";", comma=True),
    "tab_decimal_comma": dict(sep="\t", comma=True),
    "tab_point": dict(sep="\t"),
    "units_in_header": dict(names=("Time [ms]", "Displacement [mm]", "Force (kN)"),
                            scale=(1e-3, 1e-3, 1e3)),
    "si_units_and_comments": dict(names=("time [s]", "displacement [m]", "FORCE [N]"),
                                  preamble="# logger v2\n# channel map: ...\n"),
}


@pytest.mark.parametrize("dialect", DIALECTS)
def test_every_dialect_loads_to_the_same_numbers(tmp_path, dialect):
    ref = load(_write(tmp_path / "si.csv", _table()), variant="viscous")[0]
    rec = load(_write(tmp_path / "d.csv", _table(**DIALECTS[dialect])), variant="viscous")[0]
    # The scaled columns are the SI numbers to within the rounding of the scaling (a unit
    # in the last place of a double), and so is the velocity derived from them (to 1e-12
    # of its range: the differentiator's filter spreads those roundings).
    for a, b in ((rec.t, ref.t), (rec.x, ref.x), (rec.force, ref.force)):
        np.testing.assert_allclose(a, b, rtol=4.5e-16, atol=0.0)
    np.testing.assert_allclose(rec.v, ref.v, rtol=0.0, atol=1e-12 * np.max(np.abs(ref.v)))
    assert np.array_equal(ref.x, X) and np.array_equal(ref.force, F)


@pytest.mark.parametrize("header, match", [
    ("time,displacement [N],force", r"column 'displacement': unit 'N' is not one of m, km, "
                                    r"cm, mm, um"),
    ("time,displacement [inch],force", r"unit 'inch' is not one of m,"),
    ("time,displacement,force,Displacement [mm]", r"column 'displacement' appears twice"),
    ("time,position,force", r"missing column 'displacement' \(header: time, position, force; "
                            r"expected time, displacement and force and/or voltage\)"),
], ids=["wrong_dimension", "unknown_unit", "twice", "missing"])
def test_a_header_that_cannot_be_read_is_named(tmp_path, header, match):
    body = "".join(f"{k * 1e-3},{0.01 * k},{k}\n" for k in range(20))
    p = _write(tmp_path / "bad.csv", header + "\n" + body)
    with pytest.raises(DataError, match=match):
        load(p, variant="viscous")


def test_time_that_does_not_increase_is_named_once_with_its_value(tmp_path):
    t = list(T)
    t[50:60] = [t[49]] * 10  # ten repeated stamps
    body = "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(t, X, F))
    p = _write(tmp_path / "dup.csv", "time,displacement,force\n" + body)
    with pytest.raises(DataError) as exc:
        load(p, variant="viscous")
    lines = str(exc.value).splitlines()
    assert lines[0] == ("dup.csv: row 52, column 'time': 0.049 s does not increase (previous "
                        "row 0.049 s); time must be strictly increasing")
    assert lines[-1] == "... (5 more rows where time does not increase)"
    assert len(lines) == 6 and "np.float64" not in str(exc.value)


def test_a_decimal_comma_is_read_only_beside_another_delimiter():
    assert to_float("-0,25", decimal_comma=True) == -0.25
    assert to_float("1,5e-3", decimal_comma=True) == 1.5e-3
    with pytest.raises(ValueError):
        to_float("0,25")  # in a comma-separated file it cannot be one number
    with pytest.raises(ValueError):
        to_float("1,234,5", decimal_comma=True)
    assert sniff("a\tb\tc") == "\t" and sniff("a;b,c;d") == ";" and sniff("abc") == ","


def test_rows_keep_their_line_numbers(tmp_path):
    p = _write(tmp_path / "a.csv", "\ufeff# note\n\ntime;x\n0;1\n\n1;2\n")
    numbers, rows, delimiter = read_rows(p)
    assert delimiter == ";"
    assert list(numbers) == [3, 4, 6] and rows == [["time", "x"], ["0", "1"], ["1", "2"]]
    assert scale_of(None, "m") == 1.0 and scale_of("mm/s", "m/s") == 1e-3
    assert scale_of("mm", "s") is None


def test_bench_rig_replays_a_stroke_in_millimetres(tmp_path):
    si = _write(tmp_path / "si.csv", "time,displacement\n0,0\n1,0.01\n2,-0.01\n")
    mm = _write(tmp_path / "mm.csv", "Time [ms];Displacement [mm]\n0;0\n1000;10\n2000;-10\n")
    a, b = BenchRig(waveform=3, profile_file=si), BenchRig(waveform=3, profile_file=mm)
    for t in (0.25, 0.5, 1.5):
        assert b.motion(t) == pytest.approx(a.motion(t), rel=1e-12)
    bad = _write(tmp_path / "bad.csv", "time,displacement [N]\n0,0\n1,1\n")
    with pytest.raises(ParameterError, match="column 'displacement': unit 'N' is not one of m"):
        BenchRig(waveform=3, profile_file=bad)


def test_road_profile_with_a_decimal_comma(tmp_path):
    # Before: "1,0;0,020" was split into 1, 0, 0, 020 and read as (1, 0): a flat road.
    p = _write(tmp_path / "road.csv", "time_s;height_m\n0,0;0,012\n1,0;0,020\n2,0;-0,015\n")
    road = RoadProfile(kind=KINDS["csv"], profile_file=p)
    assert road.at(0.5)[0] == pytest.approx(0.016)
    assert road.at(1.5) == (pytest.approx(0.0025), pytest.approx(-0.035))


def test_road_profile_separated_by_blanks_still_reads(tmp_path):
    p = _write(tmp_path / "road.txt", "0.0 0.0\n0.5   0.01\n1.5\t-0.01\n")
    road = RoadProfile(kind=KINDS["csv"], profile_file=p)
    assert road.at(0.25)[0] == pytest.approx(0.005)


def test_road_profile_line_that_does_not_parse_is_named(tmp_path):
    p = _write(tmp_path / "road.csv", "x,z\n0,0\n1,0.01\n2,oops\n3,0\n")
    with pytest.raises(DataError, match=r"road.csv:4: '2 oops' does not hold two numbers"):
        RoadProfile(kind=KINDS["csv"], profile_file=p)


def test_the_sidecars_units_scale_a_header_without_one(tmp_path):
    # Before, a sidecar's "units" was accepted and ignored: millimetres were read as metres.
    ref = load(_write(tmp_path / "si.csv", _table()), variant="viscous")[0]
    p = _write(tmp_path / "mm.csv", _table(scale=(1.0, 1e-3, 1.0)))
    (tmp_path / "mm.json").write_text('{"variant": "viscous", "units": {"displacement": "mm"}}')
    rec = load(p)[0]
    np.testing.assert_allclose(rec.x, ref.x, rtol=4.5e-16, atol=0.0)


@pytest.mark.parametrize("units, match", [
    ({"displacement": "N"}, "units: displacement = 'N' is not one of m, km, cm, mm"),
    ({"stroke": "mm"}, "units: 'stroke' is not a column"),
    ("mm", "units = 'mm': must be an object of column: unit"),
    ({"displacement": "cm"}, "column 'displacement': the header says 'mm', the sidecar's "
                             "units say 'cm'"),
], ids=["wrong_dimension", "unknown_column", "not_an_object", "disagrees_with_header"])
def test_bad_sidecar_units_are_named(tmp_path, units, match):
    import json

    p = _write(tmp_path / "a.csv", _table(names=("time", "displacement [mm]", "force"),
                                          scale=(1.0, 1e-3, 1.0)))
    (tmp_path / "a.json").write_text(json.dumps({"variant": "viscous", "units": units}))
    with pytest.raises(DataError, match=match):
        load(p)


# The road profile's header. Before, every line ahead of the first numeric one was passed
# over, units and all: "distance [m],height [mm]" replayed a road 1000 times too high, and
# "time [s],..." read with csv_axis = 1 (distance) replayed it at another speed, each
# without a word.
_ROAD_SI = "0,0\n2,0.04\n4,-0.02\n"  # distance [m], height [m]


def _road(tmp_path, text, **params):
    return RoadProfile(kind=KINDS["csv"], profile_file=_write(tmp_path / "road.csv", text),
                       **params)


@pytest.mark.parametrize("text, params", [
    ("distance [m],height [mm]\n0,0\n2,40\n4,-20\n", {"csv_axis": 1}),
    ("Distance (km);Height [cm]\n0;0\n0,002;4\n0,004;-2\n", {"csv_axis": 1}),
    ("# profilometer\ns [m]  z [mm]\n0 0\n2 40\n4 -20\n", {"csv_axis": 1}),
    ("time [ms],height [mm]\n0,0\n500,40\n1000,-20\n", {"csv_axis": 0}),
], ids=["mm", "km_cm_semicolon", "blanks", "time_ms"])
def test_road_profile_header_units_scale_the_columns(tmp_path, text, params):
    ref = _road(tmp_path, "distance_m,height_m\n" + _ROAD_SI, csv_axis=1, V=4.0)
    road = _road(tmp_path, text, V=4.0, **params)
    for t in (0.1, 0.25, 0.6, 0.9):  # 0.4 ... 3.6 m at 4 m/s; time_ms: 0 ... 1 s
        assert road.at(t) == pytest.approx(ref.at(t), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("text, params, match", [
    ("time [s],height [m]\n" + _ROAD_SI, {"csv_axis": 1},
     r"road.csv:1: column 'time' is in 's', a time, but csv_axis = 1 reads the first column "
     r"as distance \[m\]; set csv_axis = 0"),
    ("distance [m],height [m]\n" + _ROAD_SI, {},
     r"column 'distance' is in 'm', a distance, but csv_axis = 0 reads the first column as "
     r"time \[s\]; set csv_axis = 1"),
    ("distance [m],force [N]\n" + _ROAD_SI, {"csv_axis": 1},
     r"road.csv:1, column 'force': unit 'N' is not one of m, km, cm, mm"),
    ("distance [m],height [mm]\n" + _ROAD_SI, {"csv_axis": 1, "csv_scale": 1e-3},
     r"the header gives column 'height' in 'mm' \(read as m\) and csv_scale = 0.001 scales it "
     r"again"),
], ids=["time_read_as_distance", "distance_read_as_time", "not_a_length", "scaled_twice"])
def test_road_profile_header_that_contradicts_the_parameters_is_named(tmp_path, text, params,
                                                                       match):
    with pytest.raises(DataError, match=match):
        _road(tmp_path, text, **params)


def test_road_profile_scale_still_applies_to_a_header_without_units(tmp_path):
    road = _road(tmp_path, "distance,height\n0,0\n2,40\n4,-20\n", csv_axis=1, V=4.0,
                 csv_scale=1e-3)
    assert road.at(0.25)[0] == pytest.approx(0.02)
