"""Archive limits: the total unpacked size of an .ssp and the FMUs in it, only what the system
uses unpacked, and clear messages for corrupted and encrypted members.

The hostile archives are built small: a member's declared size is written into
the zip's central directory (which is what zipfile trusts, and what bounds what it
writes), so a 2 GiB member costs a few bytes here.
"""

import io
import struct
import zipfile

import pytest

from shockfmu.scenarios import cosim_cli as cli
from shockfmu.cosim.fmi import FMUPool
from shockfmu.errors import CouplingError, SSPError
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp._archive import MAX_UNPACKED_BYTES, unpack_fmu, unpack_ssp
from shockfmu.ssp.ssd import read_ssp

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  version="1.0" name="s"><ssd:System name="s"><ssd:Elements>
  <ssd:Component name="absorber" source="resources/viscous.fmu"/>
</ssd:Elements></ssd:System></ssd:SystemStructureDescription>
"""


def patch_central(data, member, *, size=None, flags=None):
    """The zip ``data`` with the central-directory entry of ``member`` changed."""
    buf = bytearray(data)
    name = member.encode()
    pos = 0
    while True:
        pos = buf.index(b"PK\x01\x02", pos)
        n = struct.unpack_from("<H", buf, pos + 28)[0]
        if bytes(buf[pos + 46:pos + 46 + n]) == name:
            break
        pos += 4
    if size is not None:
        struct.pack_into("<I", buf, pos + 24, size)  # uncompressed size
    if flags is not None:
        struct.pack_into("<H", buf, pos + 8, flags)  # general purpose bits
    return bytes(buf)


def zip_bytes(members):
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return out.getvalue()


@pytest.fixture(scope="module")
def viscous():
    return ensure_built(["viscous"])["viscous"].read_bytes()


def bomb_fmu(viscous, size=2 * 1024**3):
    """The viscous FMU plus a member that declares ``size`` bytes (2 GiB)."""
    with zipfile.ZipFile(io.BytesIO(viscous)) as z:
        members = {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}
    members["resources/big.bin"] = b"\0" * 1024
    return patch_central(zip_bytes(members), "resources/big.bin", size=size)


def test_ssp_with_an_fmu_holding_2_gib_is_refused_before_unpacking(viscous, tmp_path, capsys):
    ssp = tmp_path / "bomb.ssp"
    ssp.write_bytes(zip_bytes({"SystemStructure.ssd": SSD,
                               "resources/viscous.fmu": bomb_fmu(viscous)}))
    assert ssp.stat().st_size < 5 * 1024**2
    dest = tmp_path / "out"
    with pytest.raises(SSPError, match=r"limit .* refused before unpacking"):
        unpack_ssp(ssp, dest)
    assert not dest.exists()  # nothing written
    assert cli.main([str(ssp), "--stop-time", "0.01", "--no-progress",
                     "--out", str(tmp_path / "run")]) != 0
    assert "refused before unpacking" in capsys.readouterr().err


def test_fmu_holding_2_gib_is_refused_by_the_master_before_extracting(viscous, tmp_path):
    fmu = tmp_path / "bomb.fmu"
    fmu.write_bytes(bomb_fmu(viscous))
    with pytest.raises(SSPError, match="refused before unpacking"):
        unpack_fmu(fmu, tmp_path / "u")
    assert not any((tmp_path / "u").rglob("big.bin"))
    pool = FMUPool()
    try:
        with pytest.raises(CouplingError, match="refused before unpacking"):
            pool._unzip(str(fmu))
    finally:
        pool.close()


def test_the_budget_counts_every_fmu_of_a_run(viscous, tmp_path):
    # Each FMU is under the limit, together they are not.
    half = MAX_UNPACKED_BYTES // 2 + 1024
    paths = []
    for k in range(2):
        p = tmp_path / f"half{k}.fmu"
        p.write_bytes(bomb_fmu(viscous, size=half))
        paths.append(str(p))
    pool = FMUPool()
    try:
        pool._unzip(paths[0])  # writes only the 1 KB that the member really holds
        with pytest.raises(CouplingError, match="refused before unpacking"):
            pool._unzip(paths[1])
    finally:
        pool.close()


def test_only_the_fmus_the_system_uses_are_unpacked(viscous, tmp_path):
    ssp = tmp_path / "s.ssp"
    ssp.write_bytes(zip_bytes({"SystemStructure.ssd": SSD, "resources/viscous.fmu": viscous,
                               "resources/unused.fmu": bomb_fmu(viscous)}))
    system = read_ssp(ssp, tmp_path / "x")
    assert [c.name for c in system.components] == ["absorber"]
    assert (tmp_path / "x" / "resources" / "viscous.fmu").is_file()
    assert not (tmp_path / "x" / "resources" / "unused.fmu").exists()


def test_corrupted_member_gives_a_message(tmp_path):
    data = bytearray(zip_bytes({"SystemStructure.ssd": SSD, "resources/notes.txt":
                                b"abcdefgh" * 4000}))
    # The member's data follows its local header (30 bytes) and name (no extra field).
    name = b"resources/notes.txt"
    start = data.index(name) + len(name) + 20  # 20 bytes into the deflate stream
    data[start:start + 40] = b"\xff" * 40
    ssp = tmp_path / "corrupt.ssp"
    ssp.write_bytes(bytes(data))
    with pytest.raises(SSPError, match=r"'resources/notes.txt' cannot be decompressed"):
        unpack_ssp(ssp, tmp_path / "out")


def test_encrypted_member_gives_a_message(tmp_path):
    data = zip_bytes({"SystemStructure.ssd": SSD, "resources/secret.txt": b"x" * 100})
    ssp = tmp_path / "enc.ssp"
    ssp.write_bytes(patch_central(data, "resources/secret.txt", flags=0x1))
    with pytest.raises(SSPError, match=r"'resources/secret.txt': encrypted: refused"):
        unpack_ssp(ssp, tmp_path / "out")
