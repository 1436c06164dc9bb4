"""The scenarios layer: shipped systems found from a checkout and from an installed package,
the static tire loads of the shipped vehicles, the built-in system's name."""

import doctest
import importlib
import os
import shutil
from pathlib import Path

import pytest

from shockfmu.scenarios import systems
from shockfmu.scenarios.vehicles import static_tire_load

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("module", ["shockfmu.units", "shockfmu.scenarios.builtin",
                                    "shockfmu.scenarios.systems", "shockfmu.scenarios.vehicles"])
def test_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0


def test_one_unit_table_for_physics_and_the_format():
    # shockfmu.units is the table's one home, below ssp; physics.unit re-exports that object.
    from shockfmu.physics.unit import UNITS as physics_units
    from shockfmu.units import UNITS

    assert physics_units is UNITS


def test_a_checkout_runs_its_own_ssp_folder():
    assert systems.source_dir() == ROOT / "ssp"
    assert systems.shipped_dir() == ROOT / "ssp"
    assert systems.shipped_systems()["quarter_car_mmr"] == ROOT / "ssp" / "quarter_car_mmr.ssd"


def test_find_system_takes_a_path_first_then_a_shipped_name(tmp_path, monkeypatch):
    mine = tmp_path / "quarter_car_mmr.ssd"
    mine.write_text("<mine/>")
    assert systems.find_system(mine) == mine  # an existing file wins over the shipped one
    monkeypatch.chdir(tmp_path / "..")
    shipped = ROOT / "ssp" / "quarter_car_mmr.ssd"
    for name in ("quarter_car_mmr", "quarter_car_mmr.ssd", "ssp/quarter_car_mmr.ssd"):
        assert systems.find_system(name) == shipped, name
    # Anything else is left to the reader, which names what is wrong with it.
    for name in ("system.ssd", "other/quarter_car_mmr.ssd", "quarter_car_mmr.ssp"):
        assert systems.find_system(name) == Path(name), name


def test_installed_the_package_data_runs_against_the_fmu_folder(tmp_path, monkeypatch):
    data = tmp_path / "site-packages" / "shipped"
    shutil.copytree(ROOT / "ssp", data)
    fmu_dir = tmp_path / "cache" / "my_fmus"  # not called fmus: the sources must follow it
    monkeypatch.setattr(systems, "_checkout_ssp", lambda: None)
    monkeypatch.setattr(systems, "PACKAGE_DATA", data)
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", str(fmu_dir))
    assert systems.source_dir() == data
    folder = systems.shipped_dir()
    assert folder == fmu_dir / "systems"
    names = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert names == sorted(p.relative_to(data).as_posix() for pattern in systems.SHIPPED_PATTERNS
                           for p in data.glob(pattern))
    text = (folder / "quarter_car_mmr.ssd").read_text()
    assert 'source="../mmr.fmu"' in text and "../fmus/" not in text
    assert text.replace('source="../', 'source="../fmus/') == \
        (data / "quarter_car_mmr.ssd").read_text()
    assert (folder / "bench_ch2.ssv").read_bytes() == (data / "bench_ch2.ssv").read_bytes()
    # A second call finds everything in place and writes nothing.
    stamps = {p: p.stat().st_mtime_ns for p in folder.rglob("*.ss[dv]")}
    os.utime(folder / "quarter_car_mmr.ssd", ns=(1, 1))
    stamps[folder / "quarter_car_mmr.ssd"] = 1
    systems.shipped_dir()
    assert {p: p.stat().st_mtime_ns for p in folder.rglob("*.ss[dv]")} == stamps
    # ... and the sweep examples point at the copies beside them.
    assert systems.find_system("quarter_car_mmr") == folder / "quarter_car_mmr.ssd"
    assert '"../quarter_car_mmr.ssd"' in (folder / "sweeps" / "mmr_resistance.toml").read_text()


def test_static_tire_load_knows_the_shipped_vehicles_and_nothing_else():
    from quarter_car.full_car import CORNERS, FullCar
    from quarter_car.quarter_car import QuarterCar

    car = QuarterCar()
    assert static_tire_load("vehicle", "F_tire_dyn", dict(car.p)) == car.W
    full = FullCar()
    assert [static_tire_load("car", f"F_tire_dyn_{c}", dict(full.p)) for c in CORNERS] == full.W
    assert static_tire_load("car", "F_tire_dyn", {"m_s": -1.0, "m_u": 40.0}) is None
    assert static_tire_load("car", "F_tire_dyn_xx", dict(full.p)) is None
    assert static_tire_load("absorber", "F", {"m_s": 1.0, "m_u": 1.0}) is None


def test_the_built_in_name_follows_the_road_parameters():
    from shockfmu.scenarios.builtin import default_system

    s = default_system(duration=1.0, road_class="B", parameters={"road.road_class": 3.0})
    assert "ISO 8608 class D road at 30 mph" in s.name
    assert s.component("road").parameters["road_class"] == 3.0
    s = default_system(duration=1.0, parameters={"road.kind": 0.0, "road.V": 10.0})
    assert s.name.endswith("on a flat road at 22.4 mph")
