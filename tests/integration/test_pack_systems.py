"""``shockfmu pack``: every shipped system as a standard .ssp archive.

Each ``ssp/*.ssd`` is packed; the archive must pass the SSP 1.0 XSDs (the schemas fmpy
ships, :func:`shockfmu.ssp.validate.schema_dir`) and shockfmu's meaning checks, and must
give in libcosim (``CosimExecution.from_ssp_file`` on the archive) exactly what libcosim
gives on the ``.ssd``: the same FMUs with the same parameters, so the same numbers
(libcosim is deterministic; measured difference 0).
"""

import zipfile
from pathlib import Path

import numpy as np
import pytest

from shockfmu import cli
from shockfmu.ssp.ssd import read_ssd
from shockfmu.ssp.validate import schema_dir, validate
from test_libcosim_systems import connected_signals, run_libcosim  # noqa: E402 (same folder)

SSP_DIR = Path(__file__).resolve().parents[2] / "ssp"
SSD_FILES = sorted(SSP_DIR.glob("*.ssd"))
T_END = 0.2  # [s]


@pytest.fixture(scope="module")
def packed(tmp_path_factory):
    out = tmp_path_factory.mktemp("packed")
    archives = {}
    for ssd in SSD_FILES:
        assert cli.main(["pack", str(ssd), "-o", str(out / f"{ssd.stem}.ssp")]) == 0
        archives[ssd.stem] = out / f"{ssd.stem}.ssp"
    return archives


def test_the_schemas_are_there():
    # Without them validate() would skip the XSD layer and the test below would say less.
    assert schema_dir() is not None and (schema_dir() / "SystemStructureDescription.xsd").is_file()


@pytest.mark.parametrize("ssd", SSD_FILES, ids=lambda p: p.stem)
def test_packed_archive_is_valid_and_self_contained(packed, ssd):
    archive = packed[ssd.stem]
    assert validate(archive) == []
    system = read_ssd(ssd)
    with zipfile.ZipFile(archive) as zf:
        names = set(zf.namelist())
        text = zf.read("SystemStructure.ssd").decode()
    wanted = {"SystemStructure.ssd"} | {f"resources/{Path(c.source).name}"
                                        for c in system.components}
    wanted |= {f"resources/{Path(s).name}" for c in system.components
               for s in c.parameter_sources}
    assert names == wanted
    assert "../" not in text and 'source="resources/' in text


@pytest.mark.parametrize("ssd", SSD_FILES, ids=lambda p: p.stem)
def test_packed_archive_runs_in_libcosim_as_the_ssd(packed, ssd):
    system = read_ssd(ssd)
    n = round(T_END / system.step_size)
    wanted = connected_signals(system)
    from_ssd = run_libcosim(ssd, n, wanted, system.step_size)
    from_ssp = run_libcosim(packed[ssd.stem], n, wanted, system.step_size)
    for name, ref in from_ssd.items():
        np.testing.assert_array_equal(from_ssp[name], ref, err_msg=f"{ssd.stem}: {name}")
    assert any(np.any(v != 0) for v in from_ssd.values())


def test_pack_refuses_what_is_not_an_ssd(tmp_path, capsys):
    assert cli.main(["pack", str(tmp_path / "x.ssp")]) == 2
    assert "expected a system description (.ssd)" in capsys.readouterr().err
