"""The validation report: regenerated files match the committed ones; its rules hold."""

import json
import math
import re
from pathlib import Path

import pytest

from shockfmu.reproduce import C_TABLE, TABLE_1_1, headline, write_validation

ROOT = Path(__file__).parents[2]
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs") / "validation.md"
    write_validation(out)
    return out


@pytest.fixture(scope="module")
def doc():
    return json.loads((DOCS / "validation.json").read_text())


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _same_numbers(a, b, rel=1.01e-4):
    """Equal JSON-like data, numbers within ``rel`` (one unit in the 5th figure written)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_numbers(a[k], b[k], rel) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same_numbers(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and not isinstance(a, bool) and isinstance(b, (int, float)):
        return a == pytest.approx(b, rel=rel, abs=1e-12)
    return a == b


def test_regenerated_files_match_the_committed_ones(regenerated):
    # Both files are written by `shockfmu reproduce`; a stale commit fails here. Byte-equal
    # on the machine that wrote them; another platform's libm may move the last written
    # digit, which the comparison of the numbers allows (and nothing else).
    md_new, md_old = regenerated.read_text(), (DOCS / "validation.md").read_text()
    js_new = regenerated.with_suffix(".json").read_text()
    js_old = (DOCS / "validation.json").read_text()
    if md_new != md_old or js_new != js_old:
        assert NUMBER.sub("#", md_new) == NUMBER.sub("#", md_old)
        assert _same_numbers(json.loads(js_new), json.loads(js_old))
    for name in ("validation_ch2_loop.png", "validation_ch4_efficiency.png",
                 "validation_ch5_dead_zone.png", "validation_ch3_efficiency_damping.png",
                 "validation_ch4_voltage.png"):
        assert (regenerated.parent / "img" / name).stat().st_size > 10_000
        assert (DOCS / "img" / name).exists()


def test_rows_have_the_fields_and_kinds(doc):
    kinds = {"prediction", "calibration", "arithmetic", "identity"}
    for r in doc["rows"]:
        assert {"source", "quantity", "unit", "thesis", "shockfmu", "kind", "tolerance",
                "within", "analysis"} <= set(r)
        assert r["kind"] in kinds
        if r["kind"] == "calibration":
            assert r["parameter"]
        if r["shockfmu"] is None or r["thesis"] is None:
            assert r["analysis"], r["quantity"]  # the row says why


def test_at_least_55_thesis_numbers(doc):
    assert sum(1 for r in doc["rows"] if r["thesis"] is not None) >= 55


def test_every_miss_carries_an_analysis(doc):
    for r in doc["rows"]:
        if r["within"] is False:
            assert len(r["analysis"]) > 40, r["quantity"]
        if r["within"] is not None:
            assert r["within"] == (abs(r["shockfmu"] - r["thesis"])
                                   <= r["tolerance"] * abs(r["thesis"]) * (1 + 1e-4))


def test_one_calibrated_parameter_per_prototype_and_road(doc):
    params = {r["parameter"] for r in doc["rows"] if r["kind"] == "calibration"}
    # ch. 2 prototype, ch. 3 retrofit, ch. 4 MMR; Table 1.1 local road and highway, the
    # campus road of the road tests.
    assert len(params) == 6
    names = sorted(p.split(" ")[0] for p in params)
    assert names == ["F_c", "Gd(n0)", "Gd(n0)", "campus", "k_h", "k_h"]
    assert len(doc["calibrations"]) == 4  # the fitted prototype parameters and the campus road
    assert doc["headline"] == headline(doc["rows"])


def test_both_readings_of_the_ch4_loads_are_rows(doc):
    q = [r["quantity"] for r in doc["rows"]]
    for R in ("23.4", "93.4", "30", "100"):
        assert any(f"power, 3 Hz +-5 mm, {R} ohm external" in s for s in q), R


def test_power_column_is_four_c_v_rms_squared():
    # Thesis Table 1.1 footnote: power of four absorbers; with c = 5000 N s/m it is 4 c v^2.
    for _, _, v, P in TABLE_1_1:
        assert 4 * C_TABLE * v ** 2 == pytest.approx(P, abs=0.05)


def test_table_1_1_fitted_rows_match_and_speed_dependence_is_sqrt_v(doc):
    rows = [r for r in doc["rows"] if r["source"] == "Table 1.1"
            and r["quantity"].startswith("RMS suspension velocity")]
    assert len(rows) == 5
    for r in rows:
        if r["kind"] == "calibration":
            assert r["shockfmu"] == pytest.approx(r["thesis"], rel=0.05)
    v30 = next(r["shockfmu"] for r in rows if "30 mph" in r["quantity"])
    v20 = next(r["shockfmu"] for r in rows if "20 mph" in r["quantity"])
    # Closed form: P = pi^2 n0^2 Gd V k_t per wheel, so v_rms ~ sqrt(V) on one road
    # (the 30 s records scatter by ~2 %).
    assert v20 / v30 == pytest.approx(math.sqrt(20 / 30), rel=0.04)


def test_readme_headline_matches_the_json(doc):
    text = (ROOT / "README.md").read_text()
    h = doc["headline"]
    m = re.search(r"(\d+) of (\d+) predictions within tolerance, (\d+) calibrated parameters", text)
    assert m, "README validation headline missing"
    assert tuple(map(int, m.groups())) == (h["predictions_within"], h["predictions"],
                                           h["calibrated_parameters"])


@pytest.mark.parametrize("sig, rc", [("SIGINT", 130), ("SIGTERM", 143)])
def test_an_interrupted_reproduce_leaves_the_earlier_report_as_it_was(tmp_path, sig, rc,
                                                                      start_command):
    # Before: a KeyboardInterrupt traceback; the figures, the report and its rows were
    # written one after the other in place.
    import signal
    import sys
    import time

    md = tmp_path / "docs" / "validation.md"
    (md.parent / "img").mkdir(parents=True)
    earlier = {md: "earlier\n", md.with_suffix(".json"): "{}\n",
               md.parent / "img" / "validation_ch2_loop.png": "earlier png"}
    for path, text in earlier.items():
        path.write_text(text)
    proc = start_command([sys.executable, "-m", "shockfmu", "reproduce", "--out", str(md),
                          "--duration", "2"])
    time.sleep(4.0)  # imported and computing (the rows take about a minute)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(getattr(signal, sig))
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == rc, stderr
    assert "Traceback" not in stderr, stderr
    assert f"interrupted: {md} and its figures are as they were" in stderr
    for path, text in earlier.items():
        assert path.read_text() == text
    assert not [p for p in tmp_path.rglob("*.tmp")]
