"""A run whose coupling makes or destroys energy says so (issue 10, item 4).

Before: the adaptive ball-screw quarter car at tol 1e-3 ended 54 % off in
travel and 12 % off in E_mech over 1 s with rc 0 and no word. Its two bond
sides differ by 1.6e-3 of E_mech, against <= 1.7e-4 for fixed runs at 25 us
and 0.1 ms (:data:`~shockfmu.cosim.results.BOND_MISMATCH_LIMIT` gives the
table). Now the summary carries a ``warning:`` line past 1e-3. Here a fixed
1 ms run over 0.3 s (measured: 1.3 % mismatch) is the loud case and the
system's own 25 us step (1e-4 %) the quiet one; both through the CLI.
"""

from pathlib import Path

import pytest

from shockfmu.cosim.ledger import BondEnergy, LedgerReport
from shockfmu.cosim.results import BOND_MISMATCH_LIMIT, bond_warnings
from shockfmu.fmu.build import ensure_built
from shockfmu.scenarios import cosim_cli as cli

ROOT = Path(__file__).resolve().parents[2]
BALL_SCREW = ROOT / "ssp" / "quarter_car_ball_screw_mmr.ssd"


@pytest.fixture(scope="module", autouse=True)
def built():
    ensure_built()


def _run(tmp_path, capsys, *extra):
    rc = cli.main([str(BALL_SCREW), "--stop-time", "0.3", "--no-progress", "--no-plots",
                   "--out", str(tmp_path), *extra])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return out.out, (tmp_path / "summary.txt").read_text()


def test_a_coarse_run_whose_bond_sides_disagree_warns(tmp_path, capsys):
    stdout, summary = _run(tmp_path, capsys, "--step", "1e-3")
    lines = [ln for ln in stdout.splitlines() if ln.startswith("warning:")]
    assert len(lines) == 1 and "absorber 'absorber'" in lines[0], stdout
    assert "made that energy" in lines[0]  # the absorber booked more than the vehicle gave
    assert lines[0] in summary


def test_the_systems_own_step_is_quiet(tmp_path, capsys):
    stdout, summary = _run(tmp_path, capsys)
    assert "warning:" not in stdout and "warning:" not in summary


def _entry(e_mech, e_vehicle):
    return BondEnergy("damper", "car", E_mech=e_mech, E_coupling=e_vehicle, E_vehicle=e_vehicle,
                      E_harvested=None, E_loss=None, E_stored=None, interface_residual=0.0,
                      interface_residual_abs=0.0)


def test_the_limit_is_relative_to_the_bond_energy():
    over = 100.0 * (1.0 + 1.01 * BOND_MISMATCH_LIMIT)
    under = 100.0 * (1.0 + 0.99 * BOND_MISMATCH_LIMIT)
    assert len(bond_warnings(LedgerReport([_entry(100.0, over)]))) == 1
    assert "destroyed" in bond_warnings(LedgerReport([_entry(100.0, over)]))[0]
    assert bond_warnings(LedgerReport([_entry(100.0, under)])) == []
    assert bond_warnings(LedgerReport([_entry(0.0, 0.0)])) == []  # at rest: nothing to say
    assert bond_warnings(LedgerReport([_entry(None, 1.0)])) == []  # no E_mech output
