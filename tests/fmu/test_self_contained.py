"""Self-contained FMUs: the C front loads Python itself, or says why it cannot.

The agreement of every absorber FMU between fmpy, libcosim and the C host started with
``PATH=/usr/bin:/bin`` only is in ``test_absorber_importers.py``; here are the layout, the
failure modes (the interpreter record pointing at something missing) and the doctor.
"""

import math
import shutil
import subprocess
import zipfile

import pytest

from shockfmu.fmu import build, doctor, hosts, registry
from shockfmu.fmu.build import ensure_built

pytestmark = pytest.mark.skipif(build.compile_front() is None,
                                reason="no C compiler or not Linux: FMUs keep pythonfmu's binary")

ABSORBERS = ["rack_pinion", "mmr", "ball_screw_mmr", "viscous"]
STEP = 1e-3
N = 20


@pytest.fixture(scope="module")
def fmus():
    return ensure_built()


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    return hosts.compile_c_host(tmp_path_factory.mktemp("c_host"))


def _record(path):
    with zipfile.ZipFile(path) as zf:
        text = zf.read(build.RECORD_ARCNAME).decode()
    return dict(line.split("=", 1) for line in text.splitlines()
                if line and not line.startswith("#"))


def _with_record(src, dest, **changes):
    """A copy of FMU `src` at `dest` whose interpreter record has `changes`."""
    rec = _record(src)
    rec.update(changes)
    text = "".join(f"{k}={v}\n" for k, v in rec.items())
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = text.encode() if info.filename == build.RECORD_ARCNAME else zin.read(info)
            zout.writestr(info.filename, data)
    return dest


def _sine(n=N):
    w = 2 * math.pi * 3.0
    return {"x": [0.005 * math.sin(w * k * STEP) for k in range(n)],
            "v": [0.005 * w * math.cos(w * k * STEP) for k in range(n)]}


@pytest.mark.parametrize("name", registry.UNITS)
def test_every_pythonfmu_fmu_carries_the_front_and_pythonfmus_library(fmus, name):
    identifier = registry.model_identifier(name)
    with zipfile.ZipFile(fmus[name]) as zf:
        names = zf.namelist()
        front = zf.read(f"binaries/linux64/{identifier}.so")
    assert f"binaries/linux64/{build.INNER_LIBRARY}" in names
    assert front == build.compile_front().read_bytes()
    assert build.read_stamp(fmus[name])["self_contained"] is True
    rec = _record(fmus[name])
    assert rec["libpython"] == str(hosts.find_libpython())
    assert set(rec) == {"version", "libpython", "home", "executable", "stdlib"}


def test_front_exports_exactly_the_fmi2_functions():
    # A front that hid a function a host looks up would fail in that host only.
    lib = build.compile_front()
    out = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True,
                         text=True)
    if out.returncode != 0:
        pytest.skip(f"nm not usable: {out.stderr.strip()}")
    exported = {line.split()[-1] for line in out.stdout.splitlines() if " T " in line}
    inner = subprocess.run(
        ["nm", "-D", "--defined-only",
         str(next(p for p in build.Path(build.pythonfmu.__file__).parent.rglob(
             "libpythonfmu-export.so")))], capture_output=True, text=True).stdout
    wanted = {line.split()[-1] for line in inner.splitlines()
              if line.split()[-1].startswith("fmi2")}
    assert exported == wanted


@pytest.mark.parametrize("field, value, expected", [
    ("libpython", "/nonexistent/lib/libpython3.99.so.1.0",
     "libpython /nonexistent/lib/libpython3.99.so.1.0 (Python {version}, from "),
    ("stdlib", "/nonexistent/lib/python3.99",
     "the standard library of this FMU's Python {version} is missing: "
     "/nonexistent/lib/python3.99/os.py"),
], ids=["libpython", "stdlib"])
def test_a_missing_interpreter_gives_null_and_a_logged_message(
        fmus, c_host, tmp_path, field, value, expected):
    fmu = _with_record(fmus["viscous"], tmp_path / "viscous.fmu", **{field: value})
    with pytest.raises(hosts.HostError) as info:
        hosts.run_c_host(fmu, _sine(), ["F"], STEP, executable=c_host, bare=True, timeout=60)
    err = info.value.stderr
    # exit code 3: the host saw fmi2Instantiate return NULL and ended normally (no signal)
    assert "exit code 3" in str(info.value)
    assert "fmi2Instantiate returned NULL" in err
    assert expected.format(version=_record(fmus["viscous"])["version"]) in err
    assert "shockfmu build --force" in err  # how to fix it


def test_a_python_host_uses_its_own_interpreter_whatever_the_record_says(fmus, tmp_path):
    fmu = _with_record(fmus["viscous"], tmp_path / "viscous.fmu",
                       libpython="/nonexistent/libpython.so", stdlib="/nonexistent")
    ref = hosts.run_fmpy(fmus["viscous"], _sine(), ["F"], STEP)
    assert hosts.run_fmpy(fmu, _sine(), ["F"], STEP) == ref


def test_a_host_with_a_foreign_pythonhome_still_runs_the_fmu(fmus, c_host, tmp_path):
    # The front ignores PYTHON* variables of the host: they belong to some other Python.
    env = {**hosts.BARE_ENVIRONMENT, "PYTHONHOME": str(tmp_path), "PYTHONPATH": str(tmp_path)}
    ref = hosts.run_fmpy(fmus["viscous"], _sine(), ["F"], STEP)
    out = hosts.run_c_host(fmus["viscous"], _sine(), ["F"], STEP, executable=c_host,
                           bare=True, env=env, timeout=60)
    assert out["F"] == pytest.approx(ref["F"], rel=1e-12)


def test_doctor_reports_each_fmu_self_contained(fmus, tmp_path):
    shutil.copy(fmus["viscous"], tmp_path / "viscous.fmu")
    _with_record(fmus["mmr"], tmp_path / "mmr.fmu", libpython="/nonexistent/libpython.so")
    rows = {r.name: r for r in doctor.fmu_status(tmp_path)}
    assert rows["viscous"].self_contained and not rows["viscous"].problems
    assert not rows["mmr"].self_contained
    assert rows["mmr"].problems == ["libpython /nonexistent/libpython.so does not exist"]


THREADS_HOST = build.Path(__file__).with_name("threads_host.c")


def test_instances_stepped_from_different_threads_give_the_sequential_outputs(fmus, tmp_path):
    # Two instances stepped at the same time by two threads, a third by a new thread per
    # step (each thread gets its own Python thread state, released when the thread ends):
    # every force equals fmpy's single-threaded run of the same inputs.
    from fmpy import read_model_description

    cc = hosts.find_c_compiler()
    exe = tmp_path / "threads_host"
    subprocess.run([*cc, "-std=c99", "-O2", "-Wall", "-o", str(exe), str(THREADS_HOST),
                    "-ldl", "-lpthread"], check=True)
    fmu = fmus["rack_pinion"]  # backlash and coil current: state carried between steps
    fmu_dir = tmp_path / "fmu"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(fmu_dir)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = 300
    runs = []
    for i, (X, f) in enumerate([(0.05, 0.25), (0.02, 2.0), (0.01, 5.0)]):
        w = 2 * math.pi * f
        runs.append({"x": [X * math.sin(w * k * STEP) for k in range(n)],
                     "v": [X * w * math.cos(w * k * STEP) for k in range(n)]})
    inputs = tmp_path / "in.txt"
    inputs.write_text("".join(" ".join(f"{r['x'][k]!r} {r['v'][k]!r}" for r in runs) + "\n"
                              for k in range(n)))
    outputs = tmp_path / "out.txt"
    proc = subprocess.run([str(exe), str(fmu_dir), md.coSimulation.modelIdentifier, md.guid,
                           repr(STEP), str(vr["x"]), str(vr["v"]), str(vr["F"]), str(inputs),
                           str(outputs)], env=hosts.BARE_ENVIRONMENT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    got = [list(map(float, line.split())) for line in outputs.read_text().splitlines()]
    assert len(got) == n
    for i, run in enumerate(runs):
        ref = hosts.run_fmpy(fmu, run, ["F"], STEP)["F"]
        assert [row[i] for row in got] == pytest.approx(ref, rel=1e-12, abs=1e-9)
        assert max(map(abs, ref)) > 1.0


RELOAD_HOST = build.Path(__file__).with_name("reload_host.c")


@pytest.mark.parametrize("variant, other", [("mmr", "viscous"), ("viscous", "mmr")])
def test_an_instance_outlives_the_host_closing_its_binary(fmus, tmp_path, variant, other):
    # ecos loads an FMU's binary again for every instance and closes the handle it loaded
    # before. On the full car (four instances of the absorber FMU, after the car's)
    # `ecos simulate --path fmus/systems/full_car_mmr.ssp` crashed (rc 139) in pythonfmu's
    # fmi2SetupExperiment of the first absorber: the front had been unloaded with its copy
    # of pythonfmu's library, under the instance that copy had made. Here instance A lives
    # through the same (reload_host.c, after an instance of another FMU): both instances
    # must run and give fmpy's numbers. Before: rc 139, no step done.
    import math

    from fmpy import read_model_description

    cc = hosts.find_c_compiler()
    exe = tmp_path / "reload_host"
    subprocess.run([*cc, "-std=c99", "-O2", "-Wall", "-o", str(exe), str(RELOAD_HOST),
                    "-ldl", "-lm"], check=True)
    args = []
    for name in (variant, other):
        where = tmp_path / name
        with zipfile.ZipFile(fmus[name]) as zf:
            zf.extractall(where)
        md = read_model_description(str(fmus[name]))
        args.append((str(where), md.coSimulation.modelIdentifier, md.guid))
        if name == variant:
            vr = {v.name: v.valueReference for v in md.modelVariables}
    n = 200
    proc = subprocess.run([str(exe), *args[0], repr(STEP), str(vr["x"]), str(vr["v"]),
                           str(vr["F"]), str(n), *args[1]], env=hosts.BARE_ENVIRONMENT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"rc {proc.returncode}: {proc.stderr[-2000:]}"
    rows = [list(map(float, line.split())) for line in proc.stdout.splitlines()]
    assert len(rows) == n
    w = 2 * math.pi * 2.0
    run = {"x": [0.02 * math.sin(w * k * STEP) for k in range(n)],
           "v": [0.02 * w * math.cos(w * k * STEP) for k in range(n)]}
    ref = hosts.run_fmpy(fmus[variant], run, ["F"], STEP)["F"]
    for i in range(2):
        assert [row[i] for row in rows] == pytest.approx(ref, rel=1e-12, abs=1e-9)
    assert max(map(abs, ref)) > 1.0
