"""``shockfmu cosim``: built-in system, system files, errors."""

import numpy as np
import pytest

from shockfmu.cosim import cli
from shockfmu.cosim.testing import build_test_fmus
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component, Connection, System


def test_default_system_runs_and_writes_results(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["--stop-time", "0.2", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "Wk-weighted RMS acceleration car.a_s" in text
    assert "energy ledger" in text
    header = (out / "results.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],") and "absorber.P_load [W]" in header
    assert (out / "summary.txt").is_file() and (out / "cosim_signals.png").is_file()


@pytest.fixture
def fake_reader(tmp_path_factory, monkeypatch):
    """Make ``read_ssd`` return a small test system and remember what it was asked."""
    import shockfmu.ssp.ssd as ssd

    fmus = build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")
    visc = ensure_built(["viscous"])["viscous"]
    calls = []

    def read_ssd(path):
        system = System("from file", [
            Component("absorber", str(visc)),
            Component("mass", str(fmus["mass_spring"]), parameters={"x0": 0.05}),
        ], [Connection("mass", "x", "absorber", "x"), Connection("mass", "v", "absorber", "v"),
            Connection("absorber", "F", "mass", "F")], stop_time=0.1, step_size=1e-3)
        calls.append((path, system))
        return system

    monkeypatch.setattr(ssd, "read_ssd", read_ssd)
    return calls


def test_system_file_goes_through_read_ssd_and_params_apply(fake_reader, tmp_path):
    out = tmp_path / "o"
    argv = ["system.ssd", "--param", "absorber.c_rebound=100", "--param", "mass.x0=0.02",
            "--out", str(out), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    (path, system), = fake_reader
    assert str(path) == "system.ssd"
    assert system.component("absorber").parameters["c_rebound"] == 100.0
    data = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    assert data["massx_m"][0] == pytest.approx(0.02)


@pytest.mark.parametrize("argv,status,message", [
    (["--param", "nowhere.x=1", "--stop-time", "0.1"], 1, "no component 'nowhere'"),
    (["--param", "absorber.bogus=1", "--stop-time", "0.1"], 1, "absorber.bogus: no such variable"),
    (["--algorithm", "rk4"], 2, "invalid choice"),
], ids=["unknown-component", "unknown-variable", "bad-algorithm"])
def test_errors_give_a_status_and_a_message(fake_reader, capsys, argv, status, message):
    assert cli.main(["system.ssd", "--no-progress", *argv]) == status
    assert message in capsys.readouterr().err


def test_implicit_coupling_from_the_command_line(fake_reader, tmp_path, capsys):
    # Viscous absorber on a mass-spring unit: smooth, so every implicit step converges.
    out = tmp_path / "o"
    argv = ["system.ssd", "--coupling", "implicit", "--out", str(out), "--no-plots",
            "--no-progress"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "implicit coupling" in text and ", 0 steps not converged" in text


def test_no_feedthrough_runs_libcosims_algorithm(fake_reader, tmp_path):
    out = tmp_path / "o"
    argv = ["system.ssd", "--algorithm", "jacobi", "--no-feedthrough", "--out", str(out),
            "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    assert (out / "results.csv").is_file()
