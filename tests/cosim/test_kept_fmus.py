"""Many runs in one process: each FMU file is extracted once and its slave code imported once.

Before, every ``Master(...).run()`` extracted its FMUs into a new folder and imported their
Python anew. pythonfmu keeps the classes it instantiates, and with them their modules
(the road's module holds its ISO table), so each run's copy stayed alive. 60 runs of
``quarter_car_mmr`` over 0.01 s in one process grew it from 115 to 406 MB (4.9 MB a run)
and took 32 s. The sweep's pool that keeps the extraction did the same 60 runs in 2.4 s
with no growth. That pool is now the master's default (``FMUPool(keep=True)``); the
``shockfmu cosim`` command, one run in its process, still extracts for itself.
"""

import os
import shutil
import sys
from pathlib import Path

import pytest

from shockfmu.cosim import fmi
from shockfmu.cosim.fmi import FMUInstance, FMUPool
from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def own_kept_files(tmp_path, monkeypatch):
    """This test's kept extractions, in its own folder, forgotten after it."""
    ensure_built()
    root = tmp_path / "kept"
    root.mkdir()
    monkeypatch.setitem(fmi._KEPT, "dirs", {})
    monkeypatch.setitem(fmi._KEPT, "bytes", 0)
    monkeypatch.setitem(fmi._KEPT, "root", str(root))
    return root


def _slave_modules(system):
    names = []
    for c in system.components:
        d = fmi._KEPT["dirs"].get(fmi._file_key(c.source))
        name = d and fmi._slave_module(d)
        if name:
            names.append(name)
    return names


def _run(system, pool=None):
    return Master(system, "gauss-seidel", step=1e-3, pool=pool).run(0.05, progress=False)


def test_runs_share_one_extraction_and_one_import_and_agree_with_a_fresh_pool(own_kept_files):
    system = read_ssd(ROOT / "ssp" / "quarter_car_mmr.ssd")
    first = _run(system)
    folders = dict(fmi._KEPT["dirs"])
    assert len(folders) == 3  # road, quarter car (pythonfmu), absorber
    modules = {n: sys.modules[n] for n in _slave_modules(system)}
    assert len(modules) == 3
    for _ in range(3):
        again = _run(system)
    assert fmi._KEPT["dirs"] == folders
    assert all(sys.modules[n] is m for n, m in modules.items())  # imported once
    fresh = _run(system, pool=FMUPool())  # extracted for itself, removed after
    for name in first.values:
        assert list(again[name]) == list(first[name]) == list(fresh[name]), name
    assert all(Path(d).parent == own_kept_files for d in folders.values())
    assert all(Path(d).is_dir() for d in folders.values())  # kept after the runs


def test_a_changed_fmu_file_is_extracted_anew_and_runs_its_own_code(tmp_path):
    src = ensure_built(["viscous"])["viscous"]
    fmu = tmp_path / "viscous.fmu"
    shutil.copy(src, fmu)
    system = read_ssd(ROOT / "ssp" / "bench_ch4_100ohm.ssd")
    absorber = next(c for c in system.components if c.name == "absorber")
    system = _with_source(system, absorber.name, fmu)
    _run(system)
    old = fmi._KEPT["dirs"][fmi._file_key(fmu)]
    os.utime(fmu, ns=(os.stat(fmu).st_atime_ns, os.stat(fmu).st_mtime_ns + 10**9))  # rebuilt
    _run(system)
    new = fmi._KEPT["dirs"][fmi._file_key(fmu)]
    assert new != old
    name = fmi._slave_module(new)
    assert fmi._module_is_from(name, new)  # not the old folder's module


def _with_source(system, component, source):
    import dataclasses

    comps = [dataclasses.replace(c, source=str(source)) if c.name == component else c
             for c in system.components]
    return dataclasses.replace(system, components=comps)


def test_an_fmu_that_went_fatal_is_not_kept(tmp_path):
    # After fmi2Fatal nothing of that FMU is called again (FMI 2.0, 2.1.3); its code may be
    # in any state, so the next pool extracts it anew.
    fmu = ensure_built(["viscous"])["viscous"]
    pool = FMUPool(keep=True)
    pool._unzip(str(fmu))
    assert fmi._file_key(fmu) in fmi._KEPT["dirs"]
    inst = FMUInstance.__new__(FMUInstance)
    inst.name, inst.messages, inst.phase = "u", [], "fatal"
    inst.interface = type("I", (), {"source": str(fmu)})()
    pool.instances = {"u": inst}
    pool.close()
    assert fmi._file_key(fmu) not in fmi._KEPT["dirs"]
