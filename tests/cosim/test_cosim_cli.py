"""``shockfmu cosim``: built-in system, system files, errors."""

import numpy as np
import pytest

from unit_fmus import build_test_fmus

from shockfmu.scenarios import cosim_cli as cli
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


def test_the_summary_names_the_road_the_parameters_made(tmp_path, capsys):
    # road_class 3 is ISO 8608 class D (quarter_car.road: 0 A ... 7 H); the name of the
    # built-in system is made after --param, not before.
    argv = ["--stop-time", "0.02", "--param", "road.road_class=3", "--param", "road.V=20",
            "--out", str(tmp_path / "o"), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "on an ISO 8608 class D road at 44.7 mph" in text  # 20 m/s = 44.74 mph
    assert "class C" not in text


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
    assert "implicit coupling" in text and ", 0 steps without a fixed point" in text


def test_no_feedthrough_runs_libcosims_algorithm(fake_reader, tmp_path):
    out = tmp_path / "o"
    argv = ["system.ssd", "--algorithm", "jacobi", "--no-feedthrough", "--out", str(out),
            "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    assert (out / "results.csv").is_file()


# --------------------------------------------------- output folder, options, shipped FMUs
@pytest.fixture
def no_run(monkeypatch):
    """Make a run that starts fail the test: what is checked must be checked before it."""
    from shockfmu.cosim.master import Master

    def run(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(Master, "run", run)


def test_out_that_is_a_file_is_refused_before_the_run(fake_reader, tmp_path, capsys, no_run):
    f = tmp_path / "results"
    f.write_text("not a folder")
    assert cli.main(["system.ssd", "--out", str(f), "--no-progress"]) == 1
    assert f"--out {f}: is a file, not a folder" in capsys.readouterr().err
    assert f.read_text() == "not a folder"


@pytest.mark.skipif(not hasattr(__import__("os"), "geteuid") or __import__("os").geteuid() == 0,
                    reason="root writes into read-only folders")
def test_out_that_is_not_writable_is_refused_before_the_run(fake_reader, tmp_path, capsys,
                                                            no_run):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert cli.main(["system.ssd", "--out", str(ro / "o"), "--no-progress"]) == 1
    finally:
        ro.chmod(0o700)
    assert "cannot create the folder" in capsys.readouterr().err


def test_out_held_by_another_run_is_refused(fake_reader, tmp_path, capsys, no_run):
    out = tmp_path / "o"
    with cli.OutputLock(out):
        assert cli.main(["system.ssd", "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert f"--out {out}: another shockfmu cosim run (pid " in err and "choose another --out" in err
    assert [p.name for p in out.iterdir()] == [".shockfmu-cosim.lock"]


@pytest.mark.parametrize("argv,message", [
    (["--csv-every", "0"], "argument --csv-every: '0': must be an integer >= 1"),
    (["--csv-every", "-3"], "argument --csv-every: '-3': must be an integer >= 1"),
    (["--csv-every", "2.5"], "argument --csv-every: '2.5': not an integer"),
    (["--settle", "-1"], "argument --settle: '-1': must be a finite number >= 0"),
    (["--settle", "nan"], "argument --settle: 'nan': must be a finite number >= 0"),
    (["--step", "0"], "argument --step: '0': must be a finite number > 0"),
    (["--stop-time", "-5"], "argument --stop-time: '-5': must be a finite number > 0"),
], ids=["csv-every-0", "csv-every-negative", "csv-every-float", "settle-negative",
        "settle-nan", "step-0", "stop-negative"])
def test_bad_options_are_refused_with_a_message(capsys, argv, message):
    assert cli.main([*argv, "--no-progress"]) == 2
    assert message in capsys.readouterr().err


def test_settle_not_shorter_than_the_run_is_refused_before_it(fake_reader, tmp_path, capsys,
                                                               no_run):
    argv = ["system.ssd", "--settle", "0.1", "--out", str(tmp_path / "o"), "--no-progress"]
    assert cli.main(argv) == 1
    assert "--settle 0.1 s: not shorter than the run (0.1 s)" in capsys.readouterr().err


def test_absurd_number_of_steps_is_refused_before_the_run(tmp_path, capsys, no_run):
    # 60 s at 1 ns: 6e10 steps (the issue: a 27 GiB array, then a traceback)
    assert cli.main(["--step", "1e-9", "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    assert "--step 1e-09 s: 6e+10 communication steps for 60 s" in capsys.readouterr().err


def test_a_tiny_step_simply_runs(fake_reader, tmp_path):
    out = tmp_path / "o"
    argv = ["system.ssd", "--step", "1e-9", "--stop-time", "5e-6", "--out", str(out),
            "--no-plots", "--no-progress", "--csv-every", "1000"]
    assert cli.main(argv) == 0
    t = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)[:, 0]
    np.testing.assert_allclose(t, np.arange(6) * 1e-6, rtol=0, atol=1e-15)


def test_csv_every_keeps_the_last_time_point(fake_reader, tmp_path):
    out = tmp_path / "o"
    argv = ["system.ssd", "--csv-every", "7", "--out", str(out), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0
    t = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)[:, 0]
    # 0.1 s at 1 ms: rows 0, 7, ..., 98 and the last, 100
    np.testing.assert_allclose(t, [*(1e-3 * np.arange(0, 101, 7)), 0.1], rtol=0, atol=1e-12)


def test_a_shipped_system_whose_fmu_is_not_built_gets_it_built(tmp_path, monkeypatch, capsys):
    import shutil
    from pathlib import Path

    repo = Path(__file__).parents[2]
    fmus = ensure_built(["bench_rig", "load_constant", "rack_pinion"])
    # A copy of the shipped layout (ssp/ next to fmus/) whose rack_pinion FMU is missing.
    (tmp_path / "ssp").mkdir()
    (tmp_path / "fmus").mkdir()
    for f in ("bench_ch2.ssd", "bench_ch2.ssv"):
        shutil.copy(repo / "ssp" / f, tmp_path / "ssp" / f)
    for name in ("bench_rig", "load_constant"):
        shutil.copy(fmus[name], tmp_path / "fmus" / f"{name}.fmu")
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", str(tmp_path / "fmus"))
    argv = [str(tmp_path / "ssp" / "bench_ch2.ssd"), "--stop-time", "0.01", "--out",
            str(tmp_path / "o"), "--no-plots", "--no-progress"]
    assert cli.main(argv) == 0, capsys.readouterr().err
    assert (tmp_path / "fmus" / "rack_pinion.fmu").is_file()
    assert (tmp_path / "o" / "results.csv").is_file()


def test_a_signal_before_the_run_runs_nothing(tmp_path, capsys, no_run):
    import signal

    out = tmp_path / "o"
    assert cli.main(["--out", str(out), "--no-progress"], interrupted=signal.SIGTERM) == 143
    assert "interrupted before the run started" in capsys.readouterr().err
    assert not out.exists()
