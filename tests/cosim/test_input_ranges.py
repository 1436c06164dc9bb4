"""Values the master computes for an input stay within the input's declared ``min``/``max``.

An extrapolated input (``extrapolation`` 1 or 2) or an iterate of the implicit coupling
is the master's own number, not a source's. On ``ssp/quarter_car_semiactive.ssd`` the
skyhook's ``R_load`` jumps between ``R_max`` and the resistance its law asks for, and a
polynomial through the jump overshoots: at 0.1 ms, ``extrapolation=2`` handed the absorber
``R_load = -82.25`` ohm at t = 0.0381 s and the implicit coupling an iterate of -19.96 ohm
at t = 0.0091 s, which the absorber refused (``fmi2Error``), ending the run. The absorbers
declare ``R_load`` with ``min="0.0"``.
"""

import math
import zipfile
from pathlib import Path

import pytest

from shockfmu.cosim.graph import read_interface
from shockfmu.cosim.master import Master
from shockfmu.errors import CouplingError
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component
from shockfmu.ssp.ssd import read_ssd

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(["mmr", "viscous"])


def _semiactive(**options):
    return Master(read_ssd(ROOT / "ssp" / "quarter_car_semiactive.ssd"), "gauss-seidel",
                  step=1e-4, **options)


def test_declared_input_ranges_are_read(fmus):
    iface = read_interface(Component("absorber", str(fmus["mmr"])))
    assert iface.ranges["R_load"] == (0.0, math.inf)
    assert iface.ranges["v"] == (-math.inf, math.inf)
    assert set(iface.ranges) == set(iface.inputs)


def test_a_bound_that_is_not_a_number_is_named(fmus, tmp_path):
    bad = tmp_path / "viscous_bad_min.fmu"
    with zipfile.ZipFile(fmus["viscous"]) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                head, sep, tail = text.partition('name="R_load"')
                assert sep and 'min="0.0"' in tail
                data = (head + sep + tail.replace('min="0.0"', 'min="zero"', 1)).encode()
            dst.writestr(item, data)
    with pytest.raises(CouplingError, match=r"'R_load' declares min = 'zero', not a number"):
        read_interface(Component("absorber", str(bad)))


def test_extrapolation_holds_an_input_that_would_leave_its_range():
    # Before: CouplingError, fmi2SetReal of R_load = -82.25 at t = 0.0381 s.
    result = _semiactive(extrapolation=2).run(0.06, progress=False)
    assert result.time[-1] == pytest.approx(0.06)
    held = result.loop_stats["extrapolation_held"]
    assert 0 < held < result.accepted_steps  # only where the polynomial overshoots


def test_implicit_iterates_stay_in_the_declared_range():
    # Before: CouplingError, fmi2SetReal of R_load = -19.96 at t = 0.0091 s.
    result = _semiactive(coupling="implicit").run(0.02, progress=False)
    assert result.time[-1] == pytest.approx(0.02)
    assert result.accepted_steps == 200
