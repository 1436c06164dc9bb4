"""An installed wheel (not the source tree) runs the commands from an empty folder.

The wheel is built from a copy of the sources (so no stale ``build/`` of the
checkout can leak into it), installed into a fresh virtual environment that
sees the test environment's dependencies through a ``.pth`` line but not its
editable install of shockfmu, and run with the current folder an empty one and
a fresh user cache: the FMUs, the C quarter car and the shipped system files
must all come from the package itself. About a minute, most of it
``shockfmu reproduce``.
"""

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from shockfmu.scenarios.systems import SHIPPED_PATTERNS

ROOT = Path(__file__).resolve().parents[1]
#: What a build needs of the checkout.
SOURCES = ("src", "quarter_car", "ssp", "pyproject.toml", "setup.py", "MANIFEST.in", "README.md")
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "dist")


def _build_requirements_installed():
    """``setuptools>=68`` and a ``bdist_wheel`` (setuptools' own from 70.1, else ``wheel``)."""
    try:
        import setuptools
    except ImportError:
        return False
    version = tuple(int(x) for x in setuptools.__version__.split(".")[:2] if x.isdigit())
    if version < (68, 0):
        return False
    if version >= (70, 1):
        return True
    try:
        import wheel  # noqa: F401
    except ImportError:
        return False
    return True


def _run(cmd, timeout=300, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    assert proc.returncode == 0, f"{cmd}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(python, bin folder, environment, wheel)`` of a fresh venv with the wheel installed."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "source"
    src.mkdir()
    for name in SOURCES:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=_IGNORE)
        else:
            shutil.copy2(p, src / name)
    dist = base / "dist"
    # Offline with the build requirements at hand; else pip's build isolation fetches them,
    # as the README's install does.
    isolation = []
    if _build_requirements_installed():
        isolation = ["--no-build-isolation"]
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, "-w", str(dist),
          str(src)])
    wheel, = dist.glob("shockfmu-*.whl")
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = _run([str(python), "-c",
                    "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip()
    # The dependencies of the test environment, appended after the venv's own packages;
    # .pth files in that folder (the editable install's) are not processed from here.
    Path(purelib, "test_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
          "--no-index", str(wheel)])
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "SHOCKFMU_FMU_DIR", "VIRTUAL_ENV")}
    env["XDG_CACHE_HOME"] = str(base / "cache")
    env["PATH"] = str(python.parent) + os.pathsep + env.get("PATH", "")
    return python, python.parent, env, wheel


@pytest.fixture
def empty(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    return folder


def _shockfmu(installed, empty, *args, timeout=300):
    _, bindir, env, _ = installed
    return _run([str(bindir / "shockfmu"), *args], cwd=empty, env=env, timeout=timeout)


def test_the_wheel_carries_what_the_package_needs_at_run_time(installed):
    _, _, _, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = sorted(p.relative_to(ROOT / "ssp").as_posix()
                     for pattern in SHIPPED_PATTERNS for p in (ROOT / "ssp").glob(pattern))
    assert shipped and {f"shockfmu/scenarios/shipped/{s}" for s in shipped} <= names
    for name in ("shockfmu/fmu/c_host/fmu_host.c", "shockfmu/fmu/front/shockfmu_front.c",
                 "shockfmu/cosim/schemes/explicit_kernel.c",
                 "quarter_car/c_quarter_car/quarter_car.c"):
        assert name in names
    assert not [n for n in names if n.startswith("tests/") or "/tests/" in n]


def test_the_package_imported_is_the_installed_one(installed, empty):
    python, _, env, _ = installed
    out = _run([str(python), "-c", "import shockfmu, quarter_car; "
                "print(shockfmu.__file__); print(quarter_car.__file__)"], cwd=empty, env=env)
    for line in out.stdout.split():
        assert Path(line).resolve().is_relative_to(python.parent.parent.resolve()), line
        assert not Path(line).resolve().is_relative_to(ROOT), line


def test_doctor_runs_from_an_empty_folder(installed, empty):
    out = _shockfmu(installed, empty, "doctor")
    assert "libpython" in out.stdout


def test_cosim_runs_the_built_in_scenario_from_an_empty_folder(installed, empty):
    out = _shockfmu(installed, empty, "cosim", "--stop-time", "0.1", "--no-progress")
    assert "on an ISO 8608 class C road at 30 mph" in out.stdout
    assert "RMS dynamic tire load / static load car.F_tire_dyn" in out.stdout
    assert (empty / "out" / "cosim" / "results.csv").is_file()


def test_cosim_runs_a_shipped_system_by_name_from_an_empty_folder(installed, empty):
    out = _shockfmu(installed, empty, "cosim", "quarter_car_viscous", "--stop-time", "0.01",
                    "--no-progress", "--no-plots")
    assert "system: quarter_car_viscous" in out.stdout
    assert "vehicle.F_tire_dyn" in out.stdout


def test_bench_runs_from_an_empty_folder(installed, empty):
    out = _shockfmu(installed, empty, "bench", "--frequency", "5", "--cycles", "2")
    assert "peak generator voltage" in out.stdout
    assert sorted(p.name for p in (empty / "out" / "bench").iterdir()) == [
        "rack_pinion_damping_loop.png", "rack_pinion_force_velocity.png",
        "rack_pinion_power.png"]


def test_reproduce_runs_from_an_empty_folder(installed, empty):
    out = _shockfmu(installed, empty, "reproduce", "--duration", "2", timeout=600)
    assert "written: docs/validation.md" in out.stdout
    assert (empty / "docs" / "validation.json").is_file()
    # The report states the road time it was computed with, not the default's.
    assert "2 s of ISO 8608 road per speed" in (empty / "docs" / "validation.md").read_text()
