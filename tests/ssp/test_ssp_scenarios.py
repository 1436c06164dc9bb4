"""The shipped system files in ``ssp/``: up to date, valid, and right in their numbers.

Reference values: thesis ch. 2.3.3 bench test (Table 2.1 rack-pinion, 0.25 Hz,
+-50 mm, 1 ohm) and ch. 4 (MMR, 3 Hz, +-5 mm, 30 and 100 ohm in total with
6.6 ohm internal, i.e. R_load 23.4 and 93.4 ohm).
"""

from pathlib import Path

import pytest
from test_ssp_support import close, run_fmpy_jacobi, run_libcosim

from shockfmu.fmu import registry
from shockfmu.fmu.build import ensure_built
from shockfmu.physics.rack_pinion import RackPinionAbsorber
from shockfmu.ssp import read_ssd, read_ssv, validate
from shockfmu.scenarios.systems import default_dest, scenario_fmus, scenario_systems, write_scenarios

SSP_DIR = default_dest()
FILES = sorted(p.name for p in SSP_DIR.glob("*.ss[dv]"))
N_RUN = 100  # communication steps run in each importer


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The scenario files written afresh into a temporary ``ssp/`` beside ``fmus/``."""
    dest = tmp_path_factory.mktemp("repo") / "ssp"
    write_scenarios(dest)
    return dest


@pytest.fixture(scope="module")
def fmus_of(tmp_path_factory):
    """File stem -> names of the FMUs the scenario uses."""
    systems = scenario_systems(tmp_path_factory.mktemp("names") / "ssp")
    return {stem: scenario_fmus(s) for stem, s in systems.items()}


def built_or_skip(names):
    missing = [n for n in names if n not in registry.UNITS]
    if missing:
        pytest.skip(f"FMU(s) {', '.join(missing)} not in shockfmu.fmu.registry.UNITS yet")
    return ensure_built(names)


def test_shipped_files_are_the_generated_ones(generated):
    produced = sorted(p.name for p in generated.iterdir())
    assert FILES == produced, "ssp/ differs from write_scenarios(): regenerate it"
    for name in produced:
        assert (SSP_DIR / name).read_text() == (generated / name).read_text(), (
            f"ssp/{name} is stale: run python -m shockfmu.scenarios.systems")


def test_fmus_referenced_relative_to_the_repo(generated):
    for p in generated.glob("*.ssd"):
        text = p.read_text()
        assert 'source="../fmus/' in text and str(generated.parent) not in text


@pytest.mark.parametrize("name", FILES)
def test_shipped_file_validates(name, fmus_of):
    path = SSP_DIR / name
    if name.endswith(".ssd"):
        built_or_skip(fmus_of[Path(name).stem])
    assert [str(p) for p in validate(path, portable=True)] == []


def test_bench_ch2_parameters():
    built_or_skip(["bench_rig", "rack_pinion", "load_constant"])
    s = read_ssd(SSP_DIR / "bench_ch2.ssd")
    table_2_1 = {p.name: p.start for p in RackPinionAbsorber.PARAMETERS}
    assert s.component("absorber").parameters == table_2_1
    assert read_ssv(SSP_DIR / "bench_ch2.ssv") == table_2_1
    rig = s.component("rig").parameters
    assert (rig["frequency"], rig["amplitude"]) == (0.25, 0.05)
    assert s.component("load").parameters == {"R": 1.0}
    assert (s.step_size, s.stop_time) == (1e-3, 12.0)  # 3 cycles of 4 s


@pytest.mark.parametrize("stem, R_load", [("bench_ch4_30ohm", 23.4), ("bench_ch4_100ohm", 93.4)])
def test_bench_ch4_parameters(stem, R_load):
    built_or_skip(["bench_rig", "mmr", "load_constant"])
    s = read_ssd(SSP_DIR / f"{stem}.ssd")
    assert Path(s.component("absorber").source).name == "mmr.fmu"
    rig = s.component("rig").parameters
    assert (rig["frequency"], rig["amplitude"]) == (3.0, 0.005)
    assert s.component("load").parameters["R"] == pytest.approx(R_load, rel=1e-12)


@pytest.mark.parametrize("stem", sorted(Path(n).stem for n in FILES if n.endswith(".ssd")))
def test_shipped_ssd_runs_in_libcosim_like_fmpy(stem, fmus_of):
    """libcosim loads the shipped file as is; every connected input agrees with fmpy."""
    built_or_skip(fmus_of[stem])
    path = SSP_DIR / f"{stem}.ssd"
    system = read_ssd(path)
    wanted = [(k.end_element, k.end_connector) for k in system.connections]
    got = run_libcosim(path, N_RUN, [list(w) for w in wanted])
    ref = run_fmpy_jacobi(system, N_RUN, wanted)
    for k, (a, b) in enumerate(zip(got, ref)):
        assert close(a, b, rtol=1e-9), f"step {k}: libcosim {a} != fmpy {b} for {wanted}"
    assert any(v != 0.0 for v in got[-1])  # something moved
