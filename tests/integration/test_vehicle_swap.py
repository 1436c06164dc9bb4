"""The vehicle written in C swaps in for the pythonfmu vehicle by a system edit alone.

``ssp/quarter_car_mmr.ssd`` (road, quarter car, MMR absorber) is run with its
pythonfmu vehicle and with the C quarter car (``quarter_car/c_build.py``, same
variables, not made with pythonfmu), through shockfmu's master (Gauss-Seidel)
and through libcosim, for ``T_END`` seconds. The swap is done twice:

* on the :class:`~shockfmu.ssp.model.System` read from the file: only the
  vehicle component's ``source`` changes;
* on the file: a copy of the ``.ssd`` whose one changed line is the vehicle's
  ``source=`` attribute, next to copies of the other FMUs it names (same
  relative layout, ``../fmus/<name>.fmu``), read back with ``read_ssd`` and
  loaded by libcosim.

Tolerance: every connected signal and the absorber's ``E_harvested`` agree to
``RTOL = 1e-9``, relative with an absolute floor of ``RTOL`` times the signal's
peak (a signal crossing zero carries rounding of its own scale, see
``test_libcosim_systems.py``). The C source is compiled without fused
multiply-add, so C and Python round alike except where an expression is
written differently (zero terms skipped in Python); measured over 2 s at the 1 ms step shipped before, the runs
differ by 1e-14 (master) and 1e-13 (libcosim) in that scaled difference.
"""

import dataclasses
import difflib
import filecmp
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from test_libcosim_systems import connected_signals, run_libcosim, scaled_difference

from quarter_car.c_build import MODEL_IDENTIFIER, build_c_quarter_car
from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

SSD = Path(__file__).resolve().parents[2] / "ssp" / "quarter_car_mmr.ssd"
VEHICLE = "vehicle"
PYTHON_SOURCE = 'source="../fmus/quarter_car.fmu"'
C_SOURCE = f'source="../fmus/{MODEL_IDENTIFIER}.fmu"'
T_END = 0.5  # [s]: 20000 steps of the file's 25 us
RTOL = 1e-9


@pytest.fixture(scope="module")
def python_system():
    ensure_built()
    return read_ssd(SSD)


@pytest.fixture(scope="module")
def swapped_file(tmp_path_factory, python_system):
    """A copy of the system file with the C vehicle, in the shipped layout ``ssp/``, ``fmus/``."""
    root = tmp_path_factory.mktemp("swap")
    fmus = root / "fmus"
    build_c_quarter_car(fmus)
    for comp in python_system.components:
        if comp.name != VEHICLE:
            shutil.copy2(comp.source, fmus / Path(comp.source).name)
    text = SSD.read_text(encoding="utf-8")
    assert text.count(PYTHON_SOURCE) == 1
    path = root / "ssp" / SSD.name
    path.parent.mkdir()
    path.write_text(text.replace(PYTHON_SOURCE, C_SOURCE), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def c_system(python_system, swapped_file):
    """The System read from the file, with only the vehicle's ``source`` replaced."""
    c_fmu = swapped_file.parents[1] / "fmus" / f"{MODEL_IDENTIFIER}.fmu"
    comps = [dataclasses.replace(c, source=str(c_fmu)) if c.name == VEHICLE else c
             for c in python_system.components]
    return dataclasses.replace(python_system, components=comps)


def signals(system):
    return [*connected_signals(system), ("absorber", "E_harvested")]


def assert_same(got, ref, what):
    bad = {}
    for name in ref:
        d = scaled_difference(got[name], ref[name])
        if not d < RTOL:
            bad[name] = f"{d:.3g}"
    assert not bad, f"{what}: C vehicle vs pythonfmu vehicle, scaled difference {bad}"
    assert np.ptp(ref["absorber.E_harvested"]) > 0  # the absorber harvested something


def test_the_file_edit_is_one_source_attribute(python_system, swapped_file, c_system):
    changed = [line for line in difflib.unified_diff(
        SSD.read_text(encoding="utf-8").splitlines(),
        swapped_file.read_text(encoding="utf-8").splitlines(), lineterm="", n=0)
        if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    assert [line[1:].strip() for line in changed] == [
        f'<ssd:Component name="{VEHICLE}" {PYTHON_SOURCE}>',
        f'<ssd:Component name="{VEHICLE}" {C_SOURCE}>']
    edited = read_ssd(swapped_file)
    # the system read from the edited file is the object edit: same everything but file paths
    strip = [dataclasses.replace(c, source=Path(c.source).name) for c in edited.components]
    want = [dataclasses.replace(c, source=Path(c.source).name) for c in c_system.components]
    assert strip == want
    assert edited.connections == c_system.connections
    assert (edited.step_size, edited.stop_time) == (c_system.step_size, c_system.stop_time)
    for a, b in zip(edited.components, c_system.components):
        assert filecmp.cmp(a.source, b.source, shallow=False), a.name
    vehicle = read_model_description(edited.component(VEHICLE).source)
    assert vehicle.coSimulation.modelIdentifier == MODEL_IDENTIFIER
    with zipfile.ZipFile(edited.component(VEHICLE).source) as z:
        assert "resources/slavemodule.txt" not in z.namelist()  # no pythonfmu loader inside


def test_master_gauss_seidel_same_with_c_vehicle(python_system, c_system, swapped_file):
    h = python_system.step_size
    names = [f"{c}.{v}" for c, v in signals(python_system)]

    def run(system):
        r = Master(system, "gauss-seidel", step=h).run(T_END, progress=False)
        return {n: np.asarray(r[n]) for n in names}

    ref, got = run(python_system), run(c_system)
    assert_same(got, ref, "master")
    from_file = run(read_ssd(swapped_file))
    for n in names:  # the same FMU files in the same host: bit for bit
        np.testing.assert_array_equal(from_file[n], got[n], err_msg=n)


def test_libcosim_same_with_c_vehicle(python_system, swapped_file):
    h = python_system.step_size
    n = round(T_END / h)
    wanted = signals(python_system)
    ref = run_libcosim(SSD, n, wanted, h)
    got = run_libcosim(swapped_file, n, wanted, h)
    assert_same(got, ref, "libcosim")
