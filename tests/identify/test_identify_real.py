"""Real data: the magnetorheological damper of ``shared/data/mr-damper``.

Measured verdict, file by file (viscous baseline ``F = c v``, calibrated as the
viscous FMU's ``c_rebound = c_jounce``): the force offset is ranked first
(load-cell offset and gas preload, 124-139 N) and the extended model adds Dahl
hysteresis (the MR yield force, 47-191 N), on three files also a little Coulomb
friction, on two of them a 3-5 ms sensor delay; the held-out force NRMSE of the
FMU's core falls from 0.56-0.91 to 0.055-0.098, a reduction of 0.83-0.92 (the
least, 0.831, on ensaio1_2_2). The margin pinned here is 0.8. The files are read from
``../shared/data`` beside the repository.
"""

import os

import pytest

from shockfmu.identify import identify

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(os.path.dirname(ROOT), "shared", "data", "mr-damper")
FILES = ["ensaio1", "ensaio1_2", "ensaio1_2_2", "ensaio5_1", "ensaio9_2"]
GAIN_MARGIN = 0.8

pytestmark = pytest.mark.skipif(
    not os.path.isdir(DATA),
    reason="real MR-damper data not found at ../shared/data/mr-damper beside the repository")


@pytest.mark.parametrize("name", FILES)
def test_mr_damper_verdict(name):
    rep = identify([os.path.join(DATA, name + ".csv")])
    assert rep.variant == "viscous"
    assert rep.verdict == "force_offset"
    assert rep.effects[:2] == ["force_offset", "hysteresis"]
    assert rep.gain["force_nrmse_reduction"] > GAIN_MARGIN
    p = rep.ext_full.parameters
    assert 100.0 < p["F_offset"] < 170.0
    assert p["F_hyst"] > 30.0
