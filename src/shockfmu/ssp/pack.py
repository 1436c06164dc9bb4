"""``shockfmu pack``: an SSD and everything it references as one standard ``.ssp`` archive.

The archive is what OMSimulator, the FMU container of fmu-manipulation-toolbox,
ecos and libcosim take: ``SystemStructure.ssd`` at the root, the FMUs and
``.ssv`` parameter sets under ``resources/`` with the sources rewritten to
them (:func:`shockfmu.ssp.write.pack_ssp`). Before it is written the archive
is validated (schemas and meaning, :func:`shockfmu.ssp.validate.validate`):
an archive another tool would reject is not written.
"""

import os
import tempfile
from pathlib import Path

from shockfmu.errors import SSPError
from shockfmu.ssp._xml import Problem
from shockfmu.ssp.validate import validate
from shockfmu.ssp.write import pack_ssp

__all__ = ["default_archive", "pack_system", "pack_systems"]


def default_archive(ssd_path):
    """``SYSTEM.ssp`` beside ``SYSTEM.ssd``.

    Parameters
    ----------
    ssd_path : str or path-like
        The system file.

    Returns
    -------
    pathlib.Path
        The archive's path.
    """
    return Path(ssd_path).with_suffix(".ssp")


def pack_system(ssd_path, out_path=None):
    """Pack ``ssd_path`` into a validated ``.ssp`` archive.

    Parameters
    ----------
    ssd_path : path-like
        The system description; its FMUs and ``.ssv`` files must exist.
    out_path : path-like, optional
        The archive (default :func:`default_archive`). Replaced atomically.

    Returns
    -------
    Path
        The archive.

    Raises
    ------
    SSPError
        Every problem of the SSD, or of the archive written from it.
    """
    ssd_path = Path(ssd_path)
    out_path = Path(out_path) if out_path is not None else default_archive(ssd_path)
    if out_path.suffix.lower() != ".ssp":
        raise SSPError([Problem(str(out_path), None, "an SSP archive must end in .ssp")])
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".ssp", prefix=f".{out_path.stem}.",
                               dir=out_path.parent)
    os.close(fd)
    try:
        pack_ssp(ssd_path, tmp)
        problems = validate(tmp)
        if problems:
            raise SSPError([Problem(p.file.replace(tmp, str(out_path)), p.line,
                                    f"{p.message} (packed from {ssd_path})")
                            for p in problems])
        os.replace(tmp, out_path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out_path


def pack_systems(ssd_paths, dest_dir):
    """Pack each SSD of `ssd_paths` into ``dest_dir/<stem>.ssp``.

    Parameters
    ----------
    ssd_paths : iterable of str or path-like
        The system files.
    dest_dir : str or path-like
        Folder of the archives.

    Returns
    -------
    list of Path
        The archives, in the order of `ssd_paths`.
    """
    dest_dir = Path(dest_dir)
    return [pack_system(p, dest_dir / f"{Path(p).stem}.ssp") for p in ssd_paths]
