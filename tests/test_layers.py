"""Layers point down: the import graph of the package, read from its sources.

Every ``import`` statement of every module counts, also one inside a function
(a lazy import is still a dependency), and so does ``importlib.import_module``
with a literal name. The layer table below is the one of ARCHITECTURE.md:

====================  ===========================================================
layer                 may import (besides itself)
====================  ===========================================================
base                  -- (``shockfmu.errors``, ``shockfmu.units``, ``shockfmu.tables``, the version)
physics               base
fmu                   base, physics (slaves, build, modelDescription, hosts)
ssp                   base (the format only: no absorber, no vehicle)
vehicles              base, physics (``quarter_car/``: the physics contract only)
cosim                 base, fmu, ssp (names no vehicle, no absorber, no identify)
identify              base, physics, fmu, ssp
scenarios             everything below (the only layer that names a vehicle)
cli                   everything
====================  ===========================================================
"""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

#: layer -> (module prefixes, layers it may import besides itself), bottom first.
LAYERS = {
    "base": (("shockfmu", "shockfmu.errors", "shockfmu.units", "shockfmu.tables"), ()),
    "physics": (("shockfmu.physics",), ("base",)),
    "fmu": (("shockfmu.fmu",), ("base", "physics")),
    "ssp": (("shockfmu.ssp",), ("base",)),
    "vehicles": (("quarter_car",), ("base", "physics")),
    "cosim": (("shockfmu.cosim",), ("base", "fmu", "ssp")),
    "identify": (("shockfmu.identify",), ("base", "physics", "fmu", "ssp")),
    "scenarios": (("shockfmu.scenarios", "shockfmu.bench", "shockfmu.reproduce",
                   "shockfmu.validation", "shockfmu.sweep"),
                  ("base", "physics", "fmu", "ssp", "vehicles", "cosim", "identify")),
    "cli": (("shockfmu.cli", "shockfmu.__main__"),
            ("base", "physics", "fmu", "ssp", "vehicles", "cosim", "identify", "scenarios")),
}

#: What the format and master layers must not name (the acceptance of the layering).
FORBIDDEN_BELOW_SCENARIOS = ("quarter_car", "shockfmu.physics", "shockfmu.identify")


def module_name(path):
    """Dotted name of a source file under ``src/`` or the top-level ``quarter_car/``."""
    rel = path.relative_to(SRC if SRC in path.parents else ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_modules():
    """Every module of the package and of ``quarter_car``: ``{name: path}``."""
    files = sorted((SRC / "shockfmu").rglob("*.py")) + sorted((ROOT / "quarter_car").rglob("*.py"))
    return {module_name(p): p for p in files}


def imports(path, name=None):
    """``(line, module)`` of every import in ``path``, lazy ones and literal import_module too.

    ``name`` is the module's dotted name (default: from its place in the tree).
    """
    name = module_name(path) if name is None else name
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append((node.lineno, target))
            # ``from shockfmu import physics`` imports the module shockfmu.physics
            out += [(node.lineno, f"{target}.{a.name}") for a in node.names
                    if f"{target}.{a.name}" in MODULES]
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                   or (isinstance(node.func, ast.Name)
                       and node.func.id in ("import_module", "__import__")))):
            out.append((node.lineno, node.args[0].value))
    return [(line, m) for line, m in out if m.split(".")[0] in ("shockfmu", "quarter_car")]


MODULES = package_modules()


def layer_of(module):
    """The layer of a module: the one with the longest matching prefix."""
    best, length = None, -1
    for layer, (prefixes, _) in LAYERS.items():
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > length:
                best, length = layer, len(p)
    return best


def _named(module, prefixes):
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == []


def test_the_layer_table_is_an_order():
    # Each layer names only layers listed before it, so no two layers import each other.
    # (Not closed downward on purpose: cosim uses fmu, which uses physics, but cosim itself
    # may not name physics.)
    order = list(LAYERS)
    for layer, (_, below) in LAYERS.items():
        assert all(order.index(b) < order.index(layer) for b in below), layer


def test_every_import_points_down():
    wrong = []
    for name, path in MODULES.items():
        layer = layer_of(name)
        allowed = {layer, *LAYERS[layer][1]}
        for line, target in imports(path):
            if layer_of(target) not in allowed:
                wrong.append(f"{path.relative_to(ROOT)}:{line} ({layer}) imports {target} "
                             f"({layer_of(target)})")
    assert wrong == []


@pytest.mark.parametrize("package", ["cosim", "ssp"])
def test_cosim_and_ssp_name_no_vehicle_absorber_or_identify(package):
    files = sorted((SRC / "shockfmu" / package).rglob("*.py"))
    assert files
    wrong = [f"{p.relative_to(ROOT)}:{line} imports {m}"
             for p in files for line, m in imports(p) if _named(m, FORBIDDEN_BELOW_SCENARIOS)]
    assert wrong == []


def test_the_check_sees_lazy_and_relative_imports(tmp_path):
    # The walk must catch what the acceptance forbids however it is written.
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from quarter_car.full_car import CORNERS\n"
                     "def g():\n    from ..physics import registry\n"
                     "def h():\n    import importlib\n"
                     "    importlib.import_module('shockfmu.identify.fit')\n", encoding="utf-8")
    found = [m for _, m in imports(probe, "shockfmu.cosim.probe")]
    assert "quarter_car.full_car" in found
    assert "shockfmu.physics.registry" in found
    assert "shockfmu.identify.fit" in found
    assert all(_named(m, FORBIDDEN_BELOW_SCENARIOS) for m in found)


def test_importing_cosim_and_ssp_loads_no_vehicle_absorber_or_identify():
    # What the sources say, at run time: every module of both packages imported in a fresh
    # interpreter, and none of the forbidden modules comes along.
    names = sorted(m for m in MODULES if _named(m, ("shockfmu.cosim", "shockfmu.ssp")))
    code = ("import importlib, sys\n"
            f"for m in {names!r}: importlib.import_module(m)\n"
            "print('\\n'.join(sorted(m for m in sys.modules if m == 'quarter_car' "
            "or m.startswith(('quarter_car.', 'shockfmu.physics', 'shockfmu.identify')))))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == []


def _docstring_nodes(tree):
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def test_no_package_module_names_the_tests_folder():
    # A path to tests/ in code (not in a docstring that cites a test as evidence): the
    # package would need the source checkout at run time.
    wrong = []
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docs = _docstring_nodes(tree)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                    and id(node) not in docs
                    and "tests" in re.split(r"[/\\]", node.value.strip())):
                wrong.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    assert wrong == []
