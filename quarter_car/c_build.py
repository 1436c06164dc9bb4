"""Build the quarter car written in C into an FMI 2.0 co-simulation FMU.

The FMU is not made with pythonfmu: ``c_quarter_car/quarter_car.c`` is a
complete FMI 2.0 slave (its own type declarations, no headers) and
``c_quarter_car/modelDescription.xml`` its description. The build compiles
the source with the machine's C compiler and zips::

    modelDescription.xml
    binaries/<platform>/quarter_car_c.<so|dylib>
    sources/quarter_car.c
"""

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from shockfmu.errors import BuildError

MODEL_IDENTIFIER = "quarter_car_c"
SOURCE_DIR = Path(__file__).resolve().parent / "c_quarter_car"
CFLAGS = ("-shared", "-fPIC", "-O2", "-ffp-contract=off", "-std=c99", "-fvisibility=hidden")
#: Where the FMU records what it was built from (see :func:`ensure_c_quarter_car`).
STAMP_PATH = "resources/build_stamp.txt"


def source_stamp():
    """Hash of what the FMU is built from: the C source, its modelDescription, the flags.

    Returns
    -------
    str
        The SHA-256 hex digest.
    """
    h = hashlib.sha256()
    for f in ("quarter_car.c", "modelDescription.xml"):
        h.update((SOURCE_DIR / f).read_bytes() + b"\0")
    h.update(" ".join(CFLAGS).encode())
    return h.hexdigest()


def _platform():
    """FMI 2.0 platform folder and shared-library suffix of this machine."""
    bits = 64 if sys.maxsize > 2**32 else 32
    if sys.platform.startswith("linux"):
        return f"linux{bits}", ".so"
    if sys.platform == "darwin":
        return f"darwin{bits}", ".dylib"
    raise BuildError(f"platform {sys.platform!r} ({platform.machine()}): the C quarter car "
                     "builds on Linux and macOS only")


def build_c_quarter_car(dest_dir, cc=None):
    """Compile the C quarter car and package it as ``<dest_dir>/quarter_car_c.fmu``.

    Parameters
    ----------
    dest_dir : str or Path
        Folder of the FMU (created when missing).
    cc : str, optional
        C compiler; default ``$CC`` or ``cc``.

    Returns
    -------
    Path
        Path of the ``.fmu`` file.

    Raises
    ------
    BuildError
        When no compiler is found or the compilation fails (with its output).

    Notes
    -----
    Compiled with ``-shared -fPIC -O2 -ffp-contract=off``: no fused
    multiply-add, so the FMU rounds like the Python unit it mirrors.
    """
    dest = Path(dest_dir)
    dest.mkdir(parents=True, exist_ok=True)
    plat, suffix = _platform()
    cc = cc or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise BuildError(f"C compiler {cc!r} not found: install one or set CC")
    source = SOURCE_DIR / "quarter_car.c"
    md = SOURCE_DIR / "modelDescription.xml"
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / (MODEL_IDENTIFIER + suffix)
        cmd = [cc, *CFLAGS, "-o", str(lib), str(source), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise BuildError(f"compiling {source.name} failed ({' '.join(cmd[:-4])} ...):\n"
                             f"{res.stderr.strip()}")
        fmu = dest / (MODEL_IDENTIFIER + ".fmu")
        part = fmu.with_suffix(".fmu.part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(md, "modelDescription.xml")
            zf.write(lib, f"binaries/{plat}/{MODEL_IDENTIFIER}{suffix}")
            zf.write(source, "sources/quarter_car.c")
            zf.writestr(STAMP_PATH, source_stamp() + "\n")
        os.replace(part, fmu)
    return fmu


def ensure_c_quarter_car(dest_dir, cc=None, force=False):
    """``<dest_dir>/quarter_car_c.fmu``, built first when missing or built from other sources.

    Parameters
    ----------
    dest_dir : str or Path
        Folder of the FMU.
    cc : str, optional
        C compiler (see :func:`build_c_quarter_car`).
    force : bool
        Build even when up to date.

    Returns
    -------
    (Path, bool)
        The FMU and whether it was built now.

    Raises
    ------
    BuildError
        When it must be built and cannot be.
    """
    fmu = Path(dest_dir) / (MODEL_IDENTIFIER + ".fmu")
    if not force:
        try:
            with zipfile.ZipFile(fmu) as zf:
                if zf.read(STAMP_PATH).decode().strip() == source_stamp():
                    return fmu, False
        except (OSError, KeyError, zipfile.BadZipFile):
            pass  # missing or not ours: build it
    return build_c_quarter_car(dest_dir, cc), True
