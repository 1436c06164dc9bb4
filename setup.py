"""The one build step pyproject.toml cannot say: the shipped system files as package data.

The system files are edited in the top-level ``ssp/`` folder. A wheel carries a
copy in ``shockfmu/scenarios/shipped/`` (where
:mod:`shockfmu.scenarios.systems` finds them when the package is installed); an
editable install reads ``ssp/`` itself, so nothing is copied for it. Everything
else about the package is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
#: What of ``ssp/`` is shipped; the same as ``SHIPPED_PATTERNS`` of
#: shockfmu.scenarios.systems (tests/test_wheel.py checks the wheel has them all).
PATTERNS = ("*.ssd", "*.ssv", "sweeps/*.toml")


class BuildPyWithSystems(build_py):
    """``build_py`` that also copies ``ssp/`` into ``shockfmu/scenarios/shipped/``."""

    def run(self):
        """Build the modules, then copy the shipped system files beside them."""
        super().run()
        if getattr(self, "editable_mode", False):
            return
        dest = Path(self.build_lib) / "shockfmu" / "scenarios" / "shipped"
        shutil.rmtree(dest, ignore_errors=True)  # no file removed from ssp/ lingers
        for pattern in PATTERNS:
            for src in sorted((ROOT / "ssp").glob(pattern)):
                out = dest / src.relative_to(ROOT / "ssp")
                out.parent.mkdir(parents=True, exist_ok=True)
                self.copy_file(str(src), str(out))


setup(cmdclass={"build_py": BuildPyWithSystems})
