"""No raw port index: ports are named, or indexed by the generated port table.

A port list (``u.inputs``, ``u.outputs``, or a name bound to one in the same
function, e.g. ``inp = core.inputs`` or ``qi, qo = car.inputs, car.outputs``)
is never subscripted with an integer literal (``inputs[2]``, ``out[4 + i]``,
``outputs[:4]``). Positions come from
:func:`shockfmu.physics.unit.port_index` (``U.IN.v``, ``ABSORBER_OUT.F``), so
they follow the declarations. Code and the examples in docstrings are
scanned, in ``src/``, ``quarter_car/``, ``tests/`` and ``benchmarks/``.
"""

import ast
import doctest
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("src", "quarter_car", "tests", "benchmarks")
PORT_ATTRS = {"inputs", "outputs"}


def _is_port_expr(node):
    return ((isinstance(node, ast.Attribute) and node.attr in PORT_ATTRS)
            or (isinstance(node, ast.Name) and node.id in PORT_ATTRS))


def _has_int_literal(node):
    if node is None:
        return False
    return any(isinstance(n, ast.Constant) and type(n.value) is int for n in ast.walk(node))


def _raw_index(sl):
    if isinstance(sl, ast.Slice):
        return _has_int_literal(sl.lower) or _has_int_literal(sl.upper)
    return _has_int_literal(sl)


_FUNCS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)


def _own_nodes(scope):
    """The nodes of ``scope`` outside the functions nested in it."""
    stack = list(ast.iter_child_nodes(scope))
    while stack:
        node = stack.pop()
        yield node
        if not isinstance(node, _FUNCS):
            stack.extend(ast.iter_child_nodes(node))


def _aliases(scope):
    """Names bound to a port list by an assignment of ``scope`` itself."""
    names = set()
    for node in _own_nodes(scope):
        if not isinstance(node, ast.Assign):
            continue
        for target in node.targets:
            pairs = [(target, node.value)]
            if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple):
                pairs = list(zip(target.elts, node.value.elts))
            for t, v in pairs:
                if isinstance(t, ast.Name) and _is_port_expr(v):
                    names.add(t.id)
    return names


def raw_port_indices(source, filename="<source>", line_offset=0):
    """``[(line, text)]`` of every raw port index in ``source``."""
    tree = ast.parse(source, filename)
    scopes = [tree] + [n for n in ast.walk(tree) if isinstance(n, _FUNCS)]
    found = {}
    for scope in scopes:
        aliases = _aliases(scope)
        for node in _own_nodes(scope):
            if not isinstance(node, ast.Subscript) or not _raw_index(node.slice):
                continue
            v = node.value
            if _is_port_expr(v) or (isinstance(v, ast.Name) and v.id in aliases):
                found[node.lineno + line_offset] = ast.get_source_segment(source, node)
    return sorted(found.items())


def _docstring_examples(tree):
    parser = doctest.DocTestParser()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            body = node.body[0] if node.body else None
            if not doc or body is None:
                continue
            for ex in parser.get_examples(doc):
                yield body.lineno + ex.lineno, ex.source


def scan(path):
    """Raw port indices in a file's code and in its docstring examples."""
    text = path.read_text(encoding="utf-8")
    rel = path.relative_to(ROOT).as_posix()
    hits = [f"{rel}:{line}: {seg}" for line, seg in raw_port_indices(text, rel)]
    for line, example in _docstring_examples(ast.parse(text, rel)):
        try:
            found = raw_port_indices(example, rel, line - 1)
        except SyntaxError:  # a continuation line or shell output: not Python
            continue
        hits += [f"{rel}:{ln}: {seg} (docstring example)" for ln, seg in found]
    return hits


def _files():
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*.py")):
            if ".venv" not in path.parts and "_build" not in path.parts:
                yield path


def test_no_raw_port_index():
    hits = []
    for path in _files():
        hits += scan(path)
    assert not hits, "raw port indices (use U.IN / U.OUT, ABSORBER_IN / ABSORBER_OUT):\n" + \
        "\n".join(hits)


@pytest.mark.parametrize("source", [
    "core.inputs[2] = R",
    "y = car.outputs[0]",
    "def f(c):\n    inp = c.inputs\n    return inp[1]",
    "def f(a, b):\n    qi, qo = a.inputs, b.outputs\n    qi[0] = qo[4 + 1]",
    "x = u.outputs[:4]",
    "outputs[-1]",
], ids=["input", "output", "alias", "tuple alias", "slice", "bare name"])
def test_scanner_finds_raw_indices(source):
    assert raw_port_indices(source)


@pytest.mark.parametrize("source", [
    "core.inputs[core.IN.R_load] = R",
    "core.inputs[:] = values",
    "y = car.outputs[OUT.x]",
    "def f(c):\n    inp = c.inputs\n    return inp[_V]",
    "rows[0]",
], ids=["named input", "whole list", "named output", "named alias", "not a port"])
def test_scanner_accepts_named_indices(source):
    assert not raw_port_indices(source)
