"""The FMU builder: bundle, naming, stamps and staleness, refusals, modelDescription, CLI."""

import ast
import doctest
import sys
import xml.etree.ElementTree as ET
import zipfile

import pytest

from shockfmu import cli
from shockfmu.errors import BuildError
from shockfmu.fmu import build, modeldescription, registry
from shockfmu.physics.unit import UNITS

NAMES = list(registry.UNITS)
VISCOUS = registry.UNITS["viscous"]


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """FMU name -> path, built (or found up to date) once per session."""
    return build.ensure_built(dest_dir=tmp_path_factory.getbasetemp() / "fmus")


def _md(path):
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def _unit(name):
    import importlib

    module, cls = registry.UNITS[name].split(":")
    return getattr(importlib.import_module(module), cls)


# ------------------------------------------------------------------- layout
@pytest.mark.parametrize("name", NAMES)
def test_fmu_file_and_model_identifier_follow_the_name(fmus, name):
    path = fmus[name]
    assert path.name == f"{name}.fmu"
    identifier = registry.model_identifier(name)
    assert _md(path).find("CoSimulation").get("modelIdentifier") == identifier
    with zipfile.ZipFile(path) as zf:
        assert f"binaries/linux64/{identifier}.so" in zf.namelist()


@pytest.mark.parametrize("name", NAMES)
def test_bundle_uses_unique_names_and_only_the_standard_library(fmus, name):
    with zipfile.ZipFile(fmus[name]) as zf:
        stamp = build.read_stamp(fmus[name])
        pkg = stamp["package"]
        hash8 = pkg.removeprefix(build.RUNTIME_PREFIX)
        assert len(hash8) == 8
        assert zf.read("resources/slavemodule.txt").decode() == f"{name}_{hash8}"
        assert stamp["slave_module"] == f"{name}_{hash8}"
        bundled = [n for n in zf.namelist() if n.startswith(f"resources/{pkg}/")]
        assert f"resources/{pkg}/fmu/slave.py" in bundled
        for arc in (n for n in bundled if n.endswith(".py")):
            tree = ast.parse(zf.read(arc).decode())
            for node in ast.walk(tree):
                mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                        else [node.module] if isinstance(node, ast.ImportFrom) and not node.level
                        else [])
                for mod in mods:
                    top = mod.split(".")[0]
                    assert top not in ("shockfmu", "quarter_car"), (arc, mod)
                    assert (top in sys.stdlib_module_names or top == pkg
                            or (top == "pythonfmu" and arc.endswith("fmu/slave.py"))), (arc, mod)


def test_bundled_modules_carry_unchecked_bytecode_of_this_interpreter(fmus):
    # Unpacking for a run does not keep file times: only unchecked-hash bytecode (PEP 552)
    # spares the interpreter compiling every bundled module again.
    import importlib.util

    with zipfile.ZipFile(fmus["viscous"]) as zf:
        names = set(zf.namelist())
        sources = [n for n in names if n.startswith("resources/") and n.endswith(".py")]
        assert sources
        for src in sources:
            pyc = importlib.util.cache_from_source(src).replace("\\", "/")
            assert pyc in names, src
            data = zf.read(pyc)
            assert data[:4] == importlib.util.MAGIC_NUMBER
            assert int.from_bytes(data[4:8], "little") == 0b01  # hash-based, unchecked
            assert data[8:16] == importlib.util.source_hash(zf.read(src))


def test_slave_script_names_the_unit_class(fmus):
    stamp = build.read_stamp(fmus["viscous"])
    with zipfile.ZipFile(fmus["viscous"]) as zf:
        script = zf.read(f"resources/{stamp['slave_module']}.py").decode()
    # pythonfmu's loaders look for this line (older ones by text, 0.7 by class hierarchy).
    assert "\nclass ShockfmuViscous(Fmi2Slave):\n" in script
    assert f"from {stamp['package']}.physics.viscous import ViscousAbsorber" in script


# ---------------------------------------------------------- modelDescription
def test_model_description_is_complete_for_viscous(fmus):
    root = _md(fmus["viscous"])
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.iter("Unit")}
    for symbol, exps in units.items():
        assert {k: int(v) for k, v in exps.items()} == {k: e for k, e in UNITS[symbol].items()
                                                        if e}
    svs = list(root.find("ModelVariables"))
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    for sv in svs:
        real = sv.find("Real")
        assert sv.get("description")
        assert real.get("unit") in units
        causality = sv.get("causality")
        if causality == "parameter":
            assert (sv.get("variability"), sv.get("initial")) == ("fixed", "exact")
            assert real.get("start") is not None
        elif causality == "input":
            assert sv.get("initial") is None and real.get("start") is not None
        else:
            assert (sv.get("variability"), sv.get("initial")) == ("continuous", "calculated")
            assert real.get("start") is None
    structure = root.find("ModelStructure")
    outs = {int(u.get("index")): u for u in structure.find("Outputs")}
    F = outs[index["F"]]
    inputs = [index[n] for n in ("x", "v", "R_load", "R_jounce", "R_rebound")]
    assert [int(i) for i in F.get("dependencies").split()] == inputs
    assert outs[index["E_harvested"]].get("dependencies") == ""
    assert outs[index["E_harvested"]].get("dependenciesKind") == ""
    initial = {int(u.get("index")): u for u in structure.find("InitialUnknowns")}
    assert sorted(initial) == sorted(outs)
    deps = [int(i) for i in initial[index["F"]].get("dependencies").split()]
    assert index["c_rebound"] in deps and index["v"] in deps
    assert float(root.find("DefaultExperiment").get("stepSize")) == 1e-3
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == cs.get("canSerializeFMUstate") == "true"
    assert root.get("version").endswith(build.read_stamp(fmus["viscous"])["package"][-8:])


def test_declaration_problems_are_all_listed():
    from shockfmu.physics.unit import Var

    class Broken:
        NAME, DESCRIPTION = "broken", "a unit with mistakes"
        PARAMETERS = (Var("k", "furlong", "unknown unit", 1.0),
                      Var("m", "kg", "start below min", -1.0, min=0.0))
        INPUTS = (Var("u", "m", "an input"),)
        OUTPUTS = (Var("y", "N", "", depends_on=("w",)),)

    problems = modeldescription.check_declaration(Broken)
    text = "\n".join(problems)
    for expected in ("furlong", "start = -1.0 < min", "no description", "'w'", "evaluate"):
        assert expected in text
    assert len(problems) == 5


def test_rate_declarations_are_checked_and_written_as_the_derivative_attribute(fmus):
    from shockfmu.physics.unit import Var

    class Rates:
        NAME, DESCRIPTION = "rates", "a unit that ramps inputs"
        PARAMETERS = ()
        INPUTS = (Var("z", "m", "a height"),
                  Var("dz", "N", "a rate in the wrong unit", derivative_of="z"),
                  Var("w", "m/s", "the rate of a missing input", derivative_of="q"),
                  Var("s", "m/s", "its own rate", derivative_of="s"))
        OUTPUTS = (Var("y", "m", "an output", derivative_of="z"),)

    problems = "\n".join(modeldescription.check_declaration(Rates))
    assert "Rates.dz: unit 'N' is not that of 'z' ('m') per second" in problems
    assert "Rates.w: derivative_of names 'q', which is not a Real input" in problems
    assert "Rates.s: derivative_of names the variable itself" in problems
    assert "Rates.y: derivative_of is declared for inputs only, this is an output" in problems
    # The quarter car's road rate, as FMI writes it: the 1-based index of z_r.
    variables = list(_md(fmus["quarter_car"]).find("ModelVariables"))
    index = {sv.get("name"): k + 1 for k, sv in enumerate(variables)}
    rate = variables[index["dz_r"] - 1].find("Real")
    assert rate.get("derivative") == str(index["z_r"])
    assert [sv.get("name") for sv in variables if sv.find("Real") is not None
            and sv.find("Real").get("derivative")] == ["dz_r"]


# ------------------------------------------------------------- staleness
def test_build_all_skips_fmus_that_are_up_to_date(tmp_path):
    seen = []
    report = lambda name, path, built: seen.append((name, built))  # noqa: E731
    (path,) = build.build_all(tmp_path, names=["viscous"], report=report)
    mtime = path.stat().st_mtime_ns
    assert build.build_all(tmp_path, names=["viscous"], report=report) == [path]
    assert path.stat().st_mtime_ns == mtime
    build.build_all(tmp_path, names=["viscous"], force=True, report=report)
    assert seen == [("viscous", True), ("viscous", False), ("viscous", True)]
    assert build.is_up_to_date("viscous", tmp_path)
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_changed_physics_source_makes_the_fmu_stale(tmp_path):
    src = build.copy_sources(tmp_path / "src")
    dest = tmp_path / "fmus"
    (path,) = build.build_all(dest, names=["viscous"], source_root=src)
    before = build.read_stamp(path)
    assert build.is_up_to_date("viscous", dest, source_root=src)
    friction = src / "shockfmu" / "physics" / "friction.py"  # imported by the absorber base
    friction.write_text(friction.read_text() + "\n# a change\n")
    assert not build.is_up_to_date("viscous", dest, source_root=src)
    build.build_all(dest, names=["viscous"], source_root=src)
    after = build.read_stamp(path)
    assert after["package"] != before["package"]
    assert after["files"]["physics/friction.py"] != before["files"]["physics/friction.py"]


def test_a_module_the_unit_does_not_import_does_not_matter(tmp_path):
    src = build.copy_sources(tmp_path / "src")
    before = build.plan_bundle(VISCOUS, src)
    (src / "shockfmu" / "physics" / "fitting_helpers.py").write_text("import numpy as np\n")
    after = build.plan_bundle(VISCOUS, src)
    assert after.stamp == before.stamp and "physics/fitting_helpers.py" not in after.files


# ---------------------------------------------------------------- refusals
def test_builder_refuses_a_bundled_module_importing_numpy(tmp_path):
    src = build.copy_sources(tmp_path / "src")
    friction = src / "shockfmu" / "physics" / "friction.py"
    friction.write_text("import numpy as np\n" + friction.read_text())
    with pytest.raises(BuildError) as err:
        build.build_unit(VISCOUS, tmp_path / "out", source_root=src)
    assert "shockfmu/physics/friction.py:1 imports numpy" in str(err.value)
    assert not (tmp_path / "out").exists()


def test_builder_refuses_a_physics_module_importing_the_co_simulation(tmp_path):
    src = build.copy_sources(tmp_path / "src")
    dahl = src / "shockfmu" / "physics" / "dahl.py"
    dahl.write_text(dahl.read_text() + "\n\ndef _late():\n    from shockfmu.cosim import x\n")
    with pytest.raises(BuildError, match=r"dahl.py:\d+ imports shockfmu.cosim"):
        build.plan_bundle(VISCOUS, src)


# A unit whose state holds a set: not JSON, so no serialisable FMU state.
_STATE_BUG = """

def _get_state(self):
    state = AbsorberBase.get_state(self)
    state["seen"] = {1, 2}
    return state


ViscousAbsorber.get_state = _get_state
"""


def test_builder_refuses_a_unit_that_breaks_the_state_protocol(tmp_path):
    src = build.copy_sources(tmp_path / "src")
    viscous = src / "shockfmu" / "physics" / "viscous.py"
    viscous.write_text(viscous.read_text() + _STATE_BUG)
    with pytest.raises(BuildError, match="not JSON-serialisable"):
        build.build_unit(VISCOUS, tmp_path / "out", source_root=src)


def test_unknown_fmu_name_is_an_error(tmp_path):
    with pytest.raises(BuildError, match="unknown FMU 'nope'"):
        build.build_all(tmp_path, names=["nope"])


@pytest.mark.parametrize("source, expected", [
    ("from shockfmu.physics.unit import Var\n", "from PKG.physics.unit import Var\n"),
    ("from shockfmu import errors\n", "from PKG import errors\n"),
    ("def f():\n    from shockfmu.errors import ParameterError\n",
     "def f():\n    from PKG.errors import ParameterError\n"),
    ("import shockfmu.physics.unit as unit\n", "import PKG.physics.unit as unit\n"),
    ("from quarter_car.road import Road\n", "from PKG.quarter_car.road import Road\n"),
    ("from .unit import Var\nimport math\n", "from .unit import Var\nimport math\n"),
    ("from shockfmu_extra import x\n", "from shockfmu_extra import x\n"),
])
def test_imports_are_rewritten_to_the_bundle(source, expected):
    assert build.rewrite_imports(source, "PKG") == expected


@pytest.mark.parametrize("source", ["import shockfmu.physics.unit\n",
                                    "import math, shockfmu.errors as e\n"])
def test_imports_the_rewrite_cannot_keep_are_refused(source):
    with pytest.raises(BuildError):
        build.rewrite_imports(source, "PKG")


def test_docstring_examples_run():
    for module in (build, registry):
        assert doctest.testmod(module).failed == 0


# --------------------------------------------------------------------- CLI
def test_cli_build_reports_built_then_up_to_date(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", str(tmp_path))
    assert cli.main(["build", "viscous"]) == 0
    assert "built" in capsys.readouterr().out
    assert cli.main(["build", "viscous"]) == 0
    out = capsys.readouterr().out
    assert "up to date" in out and str(tmp_path / "viscous.fmu") in out


def test_cli_build_makes_the_c_quarter_car_and_skips_it_without_a_compiler(
        tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", str(tmp_path))
    assert cli.main(["build", "quarter_car_c"]) == 0
    assert "built: quarter_car_c" in capsys.readouterr().out
    monkeypatch.setenv("CC", "no-such-compiler")
    assert cli.main(["build", "quarter_car_c"]) == 0  # up to date: no compiler needed
    assert "up to date: quarter_car_c" in capsys.readouterr().out
    (tmp_path / "quarter_car_c.fmu").unlink()
    assert cli.main(["build", "viscous"]) == 0  # a named build leaves it alone
    assert not (tmp_path / "quarter_car_c.fmu").exists()
    assert cli.main(["build", "quarter_car_c"]) != 0  # asked for by name: an error
    assert "no-such-compiler" in capsys.readouterr().err


def test_cli_build_of_an_unknown_name_fails_cleanly(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", str(tmp_path))
    assert cli.main(["build", "nope"]) != 0
    assert "unknown FMU 'nope'" in capsys.readouterr().err


def test_default_fmu_dir_is_the_checkout_fmus_directory(monkeypatch):
    monkeypatch.delenv("SHOCKFMU_FMU_DIR", raising=False)
    root = build.repo_root()
    if root is None:
        pytest.skip("not running from a source checkout")
    assert build.default_fmu_dir() == root / "fmus"
    monkeypatch.setenv("SHOCKFMU_FMU_DIR", "/somewhere/else")
    assert str(build.default_fmu_dir()) == "/somewhere/else"
