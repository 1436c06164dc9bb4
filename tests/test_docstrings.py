"""Every public function of the package has a numpydoc docstring with units.

The rule (one test per module, so a failure names the module and lists every offender
as ``file:line name: what is missing``):

* public means a function or method whose name has no leading underscore, defined at
  module level or in a class (nested classes included) whose name has none, in a module
  whose file name has none; dunders and properties (``@property``, ``@cached_property``,
  ``@x.setter``) are exempt;
* every public function has a docstring;
* if it takes an argument besides ``self``/``cls``: a ``Parameters`` section (the title,
  then a line of ``-`` as long as it) with one entry ``name : type`` per argument
  (``*args`` and ``**kwargs`` as written; ``a, b : float`` documents both), each with a
  non-empty description under it;
* if it returns a value (a ``return <expr>`` other than ``return None``): a ``Returns``
  section, or ``Yields`` for a generator;
* every entry of these sections whose type mentions ``float`` or ``array`` (``ndarray``,
  ``array_like``) states its unit in square brackets in its description: ``Step size
  [s].``, ``Force [N].``, ``[-]`` for a dimensionless one.

The code is read with :mod:`ast` (nothing is imported) and the sections with the small
parser below, which knows only what numpydoc's layout needs here.
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCOPE = [ROOT / "src" / "shockfmu", ROOT / "quarter_car"]

PROPERTY_DECORATORS = {"property", "cached_property"}
PROPERTY_ATTRIBUTES = {"setter", "getter", "deleter"}
UNIT = re.compile(r"\[[^\[\]]+\]")
NEEDS_UNIT = re.compile(r"float|array", re.IGNORECASE)


def modules():
    """Every module file in scope whose own name is public (``__init__.py`` included)."""
    files = []
    for top in SCOPE:
        for path in sorted(top.rglob("*.py")):
            parts = path.relative_to(ROOT).parts
            if any(p.startswith("_") and p != "__init__.py" for p in parts):
                continue
            files.append(path)
    return files


# --- the numpydoc sections ------------------------------------------------------------

def sections(doc):
    """Split a cleaned docstring into ``{title: [lines]}``; bad underlines are listed.

    Parameters
    ----------
    doc : str
        The docstring, dedented by :func:`inspect.cleandoc`.

    Returns
    -------
    tuple of (dict, list)
        The body lines of each section by title, and one message per title whose
        underline is not as long as the title.
    """
    lines = doc.splitlines()
    found, problems, title = {}, [], None
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if (line.strip() and not line.startswith(" ") and nxt.strip()
                and set(nxt.strip()) == {"-"} and not nxt.startswith(" ")):
            title = line.strip()
            if len(nxt.strip()) != len(title):
                problems.append(f"the underline of {title!r} is not {len(title)} long")
            found[title] = []
            i += 2
            continue
        if title is not None:
            found[title].append(line)
        i += 1
    return found, problems


def entries(body):
    """The entries of one section: ``(header, description)`` pairs.

    Parameters
    ----------
    body : list of str
        The section's lines below its underline.

    Returns
    -------
    list of tuple
        Per entry its header line (``name : type``) and its description (the indented
        lines under it, joined).
    """
    out = []
    for line in body:
        if not line.strip():
            continue
        if not line.startswith((" ", "\t")):
            out.append([line.strip(), []])
        elif out:
            out[-1][1].append(line.strip())
    return [(h, " ".join(d)) for h, d in out]


def split_header(header):
    """``"a, b : float"`` -> ``(["a", "b"], "float")``; no ``" : "`` gives type None.

    Parameters
    ----------
    header : str
        The entry's first line.

    Returns
    -------
    tuple of (list of str, str or None)
        The names the entry documents and its type.
    """
    if " : " in header:
        names, typ = header.split(" : ", 1)
    elif header.endswith(" :"):
        names, typ = header[:-2], ""
    else:
        names, typ = header, None
    return [n.strip() for n in names.split(",") if n.strip()], typ


# --- the code -------------------------------------------------------------------------

def decorator_names(node):
    """The last dotted part of every decorator of a function.

    Parameters
    ----------
    node : ast.FunctionDef or ast.AsyncFunctionDef
        The function.

    Returns
    -------
    list of str
        ``"property"`` for ``@property``, ``"setter"`` for ``@x.setter``, and so on.
    """
    names = []
    for d in node.decorator_list:
        if isinstance(d, ast.Call):
            d = d.func
        if isinstance(d, ast.Attribute):
            names.append(d.attr)
        elif isinstance(d, ast.Name):
            names.append(d.id)
    return names


def own_nodes(func):
    """Every node of a function's body, not descending into nested scopes.

    Parameters
    ----------
    func : ast.FunctionDef or ast.AsyncFunctionDef
        The function.

    Yields
    ------
    ast.AST
        Each node that belongs to this function's own scope.
    """
    stack = list(func.body)
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                      ast.Lambda, ast.ClassDef)):
                stack.append(child)


def public_functions(tree):
    """``(qualified name, node, is_method)`` of every public function of a module.

    Parameters
    ----------
    tree : ast.Module
        The parsed module.

    Yields
    ------
    tuple of (str, ast.FunctionDef, bool)
        The name as ``Class.method`` or ``function``, its node, and whether it is
        defined in a class.
    """
    def walk(body, prefix, in_class):
        for node in body:
            if isinstance(node, (ast.If, ast.Try, ast.With)):
                inner = list(node.body) + list(getattr(node, "orelse", []))
                inner += list(getattr(node, "finalbody", []))
                for h in getattr(node, "handlers", []):
                    inner += h.body
                yield from walk(inner, prefix, in_class)
            elif isinstance(node, ast.ClassDef):
                if not node.name.startswith("_"):
                    yield from walk(node.body, prefix + node.name + ".", True)
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if node.name.startswith("_"):
                    continue
                decos = decorator_names(node)
                if PROPERTY_DECORATORS & set(decos) or PROPERTY_ATTRIBUTES & set(decos):
                    continue
                yield prefix + node.name, node, in_class

    yield from walk(tree.body, "", False)


def arguments(node, is_method):
    """The arguments a function's Parameters section must name, as written there.

    Parameters
    ----------
    node : ast.FunctionDef or ast.AsyncFunctionDef
        The function.
    is_method : bool
        Whether it is defined in a class (its first argument is then ``self`` or ``cls``
        unless it is a static method).

    Returns
    -------
    list of str
        The names, ``*args`` and ``**kwargs`` with their stars.
    """
    a = node.args
    positional = [x.arg for x in a.posonlyargs + a.args]
    if is_method and "staticmethod" not in decorator_names(node) and positional:
        positional = positional[1:]
    names = positional
    if a.vararg:
        names.append("*" + a.vararg.arg)
    names += [x.arg for x in a.kwonlyargs]
    if a.kwarg:
        names.append("**" + a.kwarg.arg)
    return names


def returns_value(node):
    """Whether a function returns something other than None, and whether it yields.

    Parameters
    ----------
    node : ast.FunctionDef or ast.AsyncFunctionDef
        The function.

    Returns
    -------
    tuple of (bool, bool)
        ``(returns a value, is a generator)``.
    """
    value = generator = False
    for n in own_nodes(node):
        if isinstance(n, (ast.Yield, ast.YieldFrom)):
            generator = True
        elif isinstance(n, ast.Return) and n.value is not None:
            if not (isinstance(n.value, ast.Constant) and n.value.value is None):
                value = True
    return value, generator


def problems_of(node, is_method):
    """What a function's docstring misses under the rule of this module.

    Parameters
    ----------
    node : ast.FunctionDef or ast.AsyncFunctionDef
        The function.
    is_method : bool
        Whether it is defined in a class.

    Returns
    -------
    list of str
        One message per missing piece; empty when the docstring complies.
    """
    doc = ast.get_docstring(node, clean=False)
    if not doc or not doc.strip():
        return ["no docstring"]
    found, problems = sections(inspect.cleandoc(doc))
    args = arguments(node, is_method)
    if args:
        if "Parameters" not in found:
            problems.append("no Parameters section (for " + ", ".join(args) + ")")
        else:
            documented = {}
            for header, desc in entries(found["Parameters"]):
                names, typ = split_header(header)
                for name in names:
                    documented[name] = (typ, desc)
            for name in args:
                if name not in documented:
                    problems.append(f"parameter {name} not documented")
                    continue
                typ, desc = documented[name]
                if not typ:
                    problems.append(f"parameter {name} has no type (write 'name : type')")
                if not desc:
                    problems.append(f"parameter {name} has no description")
            for name in documented:
                if name not in args:
                    problems.append(f"documents {name}, which is not an argument")
    value, generator = returns_value(node)
    if generator and "Yields" not in found:
        problems.append("no Yields section")
    elif value and not generator and "Returns" not in found:
        problems.append("no Returns section")
    for title in ("Parameters", "Returns", "Yields", "Other Parameters"):
        for header, desc in entries(found.get(title, [])):
            names, typ = split_header(header)
            typ = header if typ is None and title != "Parameters" else typ
            if typ and NEEDS_UNIT.search(typ) and not UNIT.search(desc):
                problems.append(f"{title} entry {header!r} gives no unit in [brackets]")
    return problems


def offenders(path):
    """``file:line name: what is missing`` for every non-complying function of a file.

    Parameters
    ----------
    path : pathlib.Path
        The module file.

    Returns
    -------
    list of str
        One line per function that misses something.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    rel = path.relative_to(ROOT).as_posix()
    out = []
    for name, node, is_method in public_functions(tree):
        problems = problems_of(node, is_method)
        if problems:
            out.append(f"{rel}:{node.lineno} {name}: " + "; ".join(problems))
    return out


MODULES = modules()


@pytest.mark.parametrize("path", MODULES, ids=[p.relative_to(ROOT).as_posix() for p in MODULES])
def test_public_functions_have_numpydoc_with_units(path):
    bad = offenders(path)
    if bad:
        pytest.fail(f"{len(bad)} public function(s) miss numpydoc pieces (rule: the docstring "
                    "of tests/test_docstrings.py):\n" + "\n".join(bad), pytrace=False)


# --- the checker itself can fail ------------------------------------------------------

def _check(source):
    tree = ast.parse(inspect.cleandoc(source))
    return {name: problems_of(node, is_method) for name, node, is_method in public_functions(tree)}


def test_the_rule_finds_each_kind_of_miss():
    got = _check('''
        def bare(x):
            return x

        def no_unit(h):
            """Step.

            Parameters
            ----------
            h : float
                Step size.

            Returns
            -------
            float
                The next time.
            """
            return h

        def short_underline(h):
            """Step.

            Parameters
            ---
            h : int
                Steps.
            """

        def gen(n):
            """Count.

            Parameters
            ----------
            n : int
                How many.
            """
            yield n

        class C:
            def method(self, *args, k=1, **kwargs):
                """Method.

                Parameters
                ----------
                *args : str
                    Names.
                k
                    No type.
                """

            @property
            def exempt(self):
                return 1

            def __dunder__(self, x):
                return x

        class _Private:
            def anything(self, x):
                return x

        def _private(x):
            return x
    ''')
    assert set(got) == {"bare", "no_unit", "short_underline", "gen", "C.method"}
    assert got["bare"] == ["no docstring"]
    assert got["no_unit"] == [
        "Parameters entry 'h : float' gives no unit in [brackets]",
        "Returns entry 'float' gives no unit in [brackets]"]
    assert got["short_underline"] == ["the underline of 'Parameters' is not 10 long"]
    assert got["gen"] == ["no Yields section"]
    assert got["C.method"] == ["parameter k has no type (write 'name : type')",
                               "parameter **kwargs not documented"]


def test_a_complying_function_passes():
    got = _check('''
        def step(t, h, x0, *, tol=1e-9):
            """One step.

            Parameters
            ----------
            t, h : float
                Time and step size [s].
            x0 : numpy.ndarray
                Start state [m, m/s].
            tol : float, optional
                Relative tolerance [-].

            Returns
            -------
            x : ndarray
                State at ``t + h`` [m, m/s].
            """
            if tol < 0:
                return None
            return x0

        class Unit:
            @staticmethod
            def make():
                """Nothing to document."""

            def reset(self):
                """No arguments, returns nothing."""
                return
    ''')
    assert got == {"step": [], "Unit.make": [], "Unit.reset": []}
