"""Safe unpacking of ``.ssp`` and ``.fmu`` zip archives.

Every member is checked before anything is written: a name that is absolute,
has a drive letter, a ``..`` part or a backslash, a symbolic link, an
encrypted member or one of an unknown compression, or a member that would
land outside the destination is refused with an
:class:`~shockfmu.errors.SSPError` naming it.

Zip bombs: the sizes the archive declares bound what :mod:`zipfile` writes
(a stream longer than its declared size fails its CRC check), so the sum of
the declared sizes is checked before anything is unpacked, against one
budget for everything a run unpacks (:data:`MAX_UNPACKED_BYTES`): an
``.ssp`` counts its own members and the members of every FMU inside it that
the system uses; FMUs that no component names are not unpacked at all.
A member that fails to decompress (corrupted) gives a message, not a
traceback.
"""

import os
import posixpath
import shutil
import stat
import urllib.parse
import zipfile
import zlib
from pathlib import Path, PurePosixPath

from shockfmu.errors import SSPError
from shockfmu.ssp._xml import Problem, parse_bytes

#: Largest total size [bytes] of everything one run unpacks: an ``.ssp`` with the FMUs
#: inside it that its system uses, or the FMUs of a system. The FMUs shockfmu builds
#: unpack to a few MB each.
MAX_UNPACKED_BYTES = 1024**3

_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA)
# What zipfile raises for a member it cannot decompress.
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, RuntimeError, NotImplementedError,
                ValueError, OSError)
_SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"


def member_problem(info):
    """Why zip member ``info`` must not be unpacked, or ``None``."""
    name = info.filename
    if "\\" in name:
        return f"member {name!r}: backslash in the name: refused"
    p = PurePosixPath(name)
    if name.startswith("/") or p.is_absolute():
        return f"member {name!r}: absolute path: refused"
    if p.parts and len(p.parts[0]) >= 2 and p.parts[0][1] == ":":
        return f"member {name!r}: drive letter: refused"
    if any(part == ".." for part in p.parts):
        return f"member {name!r}: '..' escapes the folder: refused"
    if info.flag_bits & 0x1:
        return f"member {name!r}: encrypted: refused"
    if info.compress_type not in _METHODS:
        return f"member {name!r}: unknown compression method {info.compress_type}: refused"
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        return f"member {name!r}: symbolic link: refused"
    if mode and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)) and stat.S_IFMT(mode):
        return f"member {name!r}: not a regular file: refused"
    return None


def _open(path):
    name = str(path)
    try:
        return zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise SSPError([Problem(name, None, f"not a readable zip archive: {exc}")]) from None


def _checked(zf, name):
    """Members of ``zf`` and their declared total size; raises naming every bad member."""
    infos = zf.infolist()
    problems = [Problem(name, None, m) for m in map(member_problem, infos) if m]
    if problems:
        raise SSPError(problems)
    return infos, sum(i.file_size for i in infos)


def _refuse_size(name, total, limit):
    raise SSPError([Problem(name, None, f"unpacks to {total} bytes with everything it holds "
                            f"(limit {limit} bytes in all): refused before unpacking")])


def _used_fmus(zf, infos, ssd_name):
    """Names of the ``.fmu`` members that a component of ``ssd_name`` uses as its source."""
    try:
        data = zf.read(ssd_name)
    except KeyError:
        return set()
    except _READ_ERRORS as exc:
        raise SSPError([Problem(f"{zf.filename}!{ssd_name}", None,
                                f"member cannot be read (corrupted?): {exc}")]) from None
    root = parse_bytes(data, f"{zf.filename}!{ssd_name}")
    base = posixpath.dirname(ssd_name)
    names = {i.filename for i in infos}
    used = set()
    for el in root.iter():
        uri = el.attrib.get("source") if el.ns == _SSD_NS and el.tag == "Component" else None
        if not uri or ":" in uri.split("/")[0]:
            continue  # absolute or other scheme: the SSD reader says what is wrong
        rel = urllib.parse.unquote(uri.split("#")[0])
        for cand in (posixpath.join(base, rel), posixpath.join(base, "resources", rel)):
            cand = posixpath.normpath(cand)
            if cand in names:
                used.add(cand)
                break
    return used


def _unpack(zf, infos, name, dest):
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    root = os.path.realpath(dest)
    for info in infos:
        target = os.path.realpath(os.path.join(root, *PurePosixPath(info.filename).parts))
        if not (target == root or target.startswith(root + os.sep)):
            raise SSPError([Problem(name, None, f"member {info.filename!r} would be "
                                    f"written outside {dest}: refused")])
        if info.is_dir():
            os.makedirs(target, exist_ok=True)
            continue
        os.makedirs(os.path.dirname(target), exist_ok=True)
        if os.path.islink(target):
            raise SSPError([Problem(name, None, f"member {info.filename!r}: destination "
                                    "is a symbolic link: refused")])
        try:
            with zf.open(info) as src, open(target, "wb") as out:
                shutil.copyfileobj(src, out)
        except _READ_ERRORS as exc:
            with_path = isinstance(exc, OSError) and not isinstance(exc, zipfile.BadZipFile)
            what = "cannot be written" if with_path and exc.filename else \
                "cannot be decompressed (corrupted archive?)"
            raise SSPError([Problem(name, None, f"member {info.filename!r} {what}: "
                                    f"{exc}")]) from None


def unpack_ssp(path, dest, ssd_name="SystemStructure.ssd", limit=None):
    """Unpack the archive ``path`` into the folder ``dest``.

    Every member but the ``.fmu`` files that no component of ``ssd_name``
    uses is unpacked (an FMU stays packed: it is unpacked where it is
    instantiated).

    Parameters
    ----------
    path : path-like
        ``.ssp`` archive.
    dest : path-like
        Destination folder (created if needed).
    ssd_name : str
        The SSD whose components decide which FMUs are unpacked.
    limit : int, optional
        Budget [bytes] for the archive's members plus the members of the
        FMUs unpacked; default :data:`MAX_UNPACKED_BYTES`.

    Returns
    -------
    Path
        ``dest/SystemStructure.ssd`` (whether or not the archive has it).

    Raises
    ------
    SSPError
        Naming every member that escapes the folder, is a link or is
        encrypted, or if the file is not a zip archive, is corrupted, or
        is too large unpacked (checked before anything is written).
    """
    name = str(path)
    limit = MAX_UNPACKED_BYTES if limit is None else limit
    with _open(path) as zf:
        infos, _ = _checked(zf, name)
        used = _used_fmus(zf, infos, ssd_name)
        keep = [i for i in infos
                if not (i.filename.lower().endswith(".fmu") and i.filename not in used)]
        total = sum(i.file_size for i in keep)
        for info in keep:  # what the FMUs the system uses will unpack to
            if info.filename in used and total <= limit:
                total += fmu_size(zf, info, f"{name}!{info.filename}")
        if total > limit:
            _refuse_size(name, total, limit)
        _unpack(zf, keep, name, dest)
    return Path(dest) / "SystemStructure.ssd"


def fmu_size(zf, info, name):
    """Declared unpacked size of the FMU member ``info`` of ``zf`` (its members checked)."""
    try:
        with zf.open(info) as f, zipfile.ZipFile(f) as inner:
            return _checked(inner, name)[1]
    except SSPError:
        raise
    except _READ_ERRORS as exc:
        raise SSPError([Problem(name, None, f"not a readable FMU (zip) archive: "
                                f"{exc}")]) from None


def unpack_fmu(path, dest, limit=None):
    """Unpack the FMU ``path`` into ``dest`` with the checks of :func:`unpack_ssp`.

    Returns the declared size unpacked [bytes]; refuses (before writing
    anything) when it exceeds ``limit`` (default :data:`MAX_UNPACKED_BYTES`).
    """
    name = str(path)
    limit = MAX_UNPACKED_BYTES if limit is None else limit
    with _open(path) as zf:
        infos, total = _checked(zf, name)
        if total > limit:
            _refuse_size(name, total, limit)
        _unpack(zf, infos, name, dest)
    return total
