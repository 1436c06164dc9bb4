"""Build FMI 2.0 co-simulation FMUs of the units in :data:`shockfmu.fmu.registry.UNITS`.

One FMU per unit. Inside ``resources/`` it carries

* ``<name>_<hash8>.py`` -- the slave script, a three-line subclass of
  :class:`shockfmu.fmu.slave.UnitSlave` naming the unit class;
* ``shockfmu_rt_<hash8>/`` -- the runtime the script imports: the unit's
  module and everything it imports from ``shockfmu.physics``,
  ``shockfmu.errors`` and ``quarter_car`` (plus :mod:`shockfmu.fmu.slave`),
  with ``shockfmu.``/``quarter_car`` imports rewritten to the unique name;
* ``pythonfmu/`` and ``slavemodule.txt`` -- pythonfmu's loader;
* ``shockfmu_interpreter.txt`` -- the interpreter record: the shared
  libpython, home, executable and standard library of the Python that built
  the FMU;
* ``shockfmu_build.json`` -- the build stamp (what was bundled, from which
  sources, by which builder).

Self-contained binaries: on Linux, with a C compiler at hand, the FMU's
``binaries/linux64/<id>.so`` is the C front ``fmu/front/shockfmu_front.c``
and pythonfmu's export library lies beside it as ``pythonfmu-export.so``. The
front loads the recorded libpython when the host has no Python, starts the
interpreter with the recorded home, keeps one Python thread state per host
thread and forwards every ``fmi2*`` call; a missing interpreter makes
``fmi2Instantiate`` log why and return NULL. So the FMU runs in a host that
is not Python with a bare environment. Without a compiler the FMU keeps
pythonfmu's binary (runs in Python hosts, and in others only with the
environment ``shockfmu doctor`` prints).

Why a unique package name: pythonfmu runs all FMUs of a process in one
interpreter, so two FMUs bundling a module of the same name would silently
share whichever was imported first. ``hash8`` is the first 8 hex digits of a
SHA-256 over the unit (``"module:Class"``) and the bundled sources, so any
change of the physics gives new module names.

Why only the standard library: an FMU that imports numpy or scipy aborts
non-Python hosts when they unload it, so the builder refuses (:class:`BuildError`
naming the module and the import) any bundled module that imports something
outside the standard library and the bundle.

Staleness: an FMU is rebuilt when the stamp it carries differs from the stamp
computed from the current sources, builder version and pythonfmu version.
"""

import ast
import hashlib
import importlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pythonfmu

import shockfmu
from shockfmu.errors import BuildError
from shockfmu.fmu import registry

#: Bumped when the layout of the FMU or the slave protocol changes.
BUILDER_VERSION = "3"
RUNTIME_PREFIX = "shockfmu_rt_"
STAMP_NAME = "shockfmu_build.json"
STAMP_ARCNAME = f"resources/{STAMP_NAME}"
#: The interpreter record the C front reads (``key=value`` lines).
INTERPRETER_RECORD = "shockfmu_interpreter.txt"
RECORD_ARCNAME = f"resources/{INTERPRETER_RECORD}"
#: Name of pythonfmu's export library beside the front in ``binaries/linux64``.
INNER_LIBRARY = "pythonfmu-export.so"

_HERE = Path(__file__).resolve().parent
FRONT_SOURCE = _HERE / "front" / "shockfmu_front.c"
#: Flags of the front: a position-independent shared library exporting only fmi2*.
FRONT_CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-shared", "-fPIC",
                "-fvisibility=hidden")
FRONT_LIBS = ("-ldl", "-lpthread")
# Builder sources whose change makes every FMU stale (slave.py is bundled, hence hashed).
_BUILDER_FILES = (_HERE / "build.py", _HERE / "modeldescription.py", FRONT_SOURCE)

_FROM_RE = re.compile(r"^(\s*from\s+)(shockfmu|quarter_car)(?=[\s.])", re.M)
_IMPORT_RE = re.compile(r"^(\s*import\s+)(shockfmu|quarter_car)(?=\.)", re.M)


# --------------------------------------------------------------------- sources
@dataclass(frozen=True)
class SourceTree:
    """Where the sources to bundle come from.

    Attributes
    ----------
    shockfmu : Path
        The ``shockfmu`` package directory (``src/shockfmu`` of a checkout).
    quarter_car : Path or None
        The ``quarter_car`` package directory, if there is one.
    """

    shockfmu: Path
    quarter_car: Path | None


def repo_root():
    """Root of the source checkout this package runs from, or ``None`` when installed.

    Returns
    -------
    pathlib.Path or None
        The checkout (holding ``pyproject.toml`` and ``src/shockfmu``).
    """
    pkg = Path(shockfmu.__file__).resolve().parent
    root = pkg.parent.parent
    if pkg.parent.name == "src" and (root / "pyproject.toml").is_file():
        return root
    return None


def source_tree(source_root=None):
    """The :class:`SourceTree` of ``source_root`` (default: the running package).

    Returns
    -------
    SourceTree
        Where ``shockfmu`` and ``quarter_car`` are.

    Parameters
    ----------
    source_root : path-like, optional
        A checkout (containing ``src/shockfmu``) or a directory containing
        ``shockfmu/``; ``quarter_car/`` is looked for beside either.

    Raises
    ------
    BuildError
        If no ``shockfmu`` package is found there.
    """
    if source_root is None:
        pkg = Path(shockfmu.__file__).resolve().parent
        root = repo_root() or Path.cwd()
    else:
        root = Path(source_root).resolve()
        pkg = root / "src" / "shockfmu"
        if not pkg.is_dir():
            pkg = root / "shockfmu"
        if not (pkg / "__init__.py").is_file():
            raise BuildError(f"no shockfmu package in {root} (looked for src/shockfmu and shockfmu)")
    qc = next((d for d in (root / "quarter_car", pkg.parent / "quarter_car") if d.is_dir()), None)
    return SourceTree(pkg, qc)


def _bundled_name(modname):
    """Is ``modname`` (absolute) one that may be bundled into an FMU?"""
    return (modname in ("shockfmu.errors", "shockfmu.units", "shockfmu.tables",
                        "shockfmu.fmu.slave")
            or modname == "shockfmu.physics" or modname.startswith("shockfmu.physics.")
            or modname == "quarter_car" or modname.startswith("quarter_car."))


def _locate(modname, tree):
    """``(relative path in the runtime package, source file or None)`` of a module."""
    parts = modname.split(".")
    if parts[0] == "shockfmu":
        base, rel = tree.shockfmu, parts[1:]
    elif parts[0] == "quarter_car":
        if tree.quarter_car is None:
            return None
        base, rel = tree.quarter_car, parts[1:]
    else:
        return None
    prefix = ["quarter_car"] if parts[0] == "quarter_car" else []
    p = base.joinpath(*rel)
    if rel and p.with_suffix(".py").is_file():
        return "/".join(prefix + rel) + ".py", p.with_suffix(".py")
    if (p / "__init__.py").is_file():
        return "/".join(prefix + rel + ["__init__.py"]), p / "__init__.py"
    return None


def _is_package(relpath):
    return relpath.endswith("__init__.py")


#: (module, path, source text) -> its imports: a process plans the same sources again
#: for every FMU it checks (parsing them is most of the time of an up-to-date check).
_IMPORTS_SEEN = {}


def _imports(tree_ast, modname, is_package):
    """``(lineno, absolute module, imported names)`` of every import in a module."""
    out = []
    for node in ast.walk(tree_ast):
        if isinstance(node, ast.Import):
            for alias in node.names:
                out.append((node.lineno, alias.name, ()))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = modname.split(".") if is_package else modname.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.append((node.lineno, mod, tuple(a.name for a in node.names)))
    return out


@dataclass(frozen=True)
class Plan:
    """What one FMU bundles (computed from the sources without importing them).

    Attributes
    ----------
    unit : str
        ``"module:Class"`` of the unit.
    files : dict
        Relative path in the runtime package -> source text (before rewriting);
        generated package ``__init__`` files are included.
    hash8 : str
        First 8 hex digits of the content hash; names the runtime package.
    stamp : str
        Full hash of the bundle, the builder and pythonfmu: stored in the FMU.
    """

    unit: str
    files: dict
    hash8: str
    stamp: str

    @property
    def package(self):
        """Name of the bundled runtime package, ``shockfmu_rt_<hash8>``."""
        return RUNTIME_PREFIX + self.hash8

    @property
    def module(self):
        """Module path of the unit inside the runtime package."""
        modname = self.unit.split(":")[0]
        return modname.replace("shockfmu", self.package, 1) if modname.startswith("shockfmu") \
            else f"{self.package}.{modname}"


def _generated_init(title):
    return f'"""{title} (generated by shockfmu build)."""\n'


def plan_bundle(unit, source_root=None):
    """Find the modules to bundle for ``unit`` and hash them.

    Parameters
    ----------
    unit : str
        ``"module:Class"``, e.g. ``"shockfmu.physics.viscous:ViscousAbsorber"``.
    source_root : path-like, optional
        Alternative sources (see :func:`source_tree`).

    Returns
    -------
    Plan

    Raises
    ------
    BuildError
        Listing every bundled module that imports something other than the
        standard library and bundleable shockfmu/quarter_car modules.
    """
    modname, sep, clsname = unit.partition(":")
    if not sep or not clsname.isidentifier():
        raise BuildError(f"unit {unit!r}: expected 'module:Class'")
    tree = source_tree(source_root)
    if not _bundled_name(modname):
        raise BuildError(f"unit {unit!r}: units must live in shockfmu.physics or quarter_car")
    stdlib = set(sys.stdlib_module_names)
    files, problems = {}, []
    queue = [modname, "shockfmu.errors", "shockfmu.fmu.slave"]
    seen = set()
    while queue:
        name = queue.pop(0)
        if name in seen:
            continue
        seen.add(name)
        found = _locate(name, tree)
        if found is None and name == "quarter_car":
            continue  # a namespace package: its __init__ is generated below
        if found is None:
            problems.append(f"module {name} not found in {tree.shockfmu.parent}")
            continue
        rel, path = found
        text = path.read_text(encoding="utf-8")
        files[rel] = text
        # Parent packages are imported first by Python: bundle them too.
        parent = name.rpartition(".")[0]
        if parent and parent not in ("shockfmu", "shockfmu.fmu"):
            queue.append(parent)
        key = (name, rel, text)
        found_imports = _IMPORTS_SEEN.get(key)
        if found_imports is None:
            try:
                parsed = ast.parse(text, filename=str(path))
            except SyntaxError as exc:
                problems.append(f"{rel}: {exc}")
                continue
            found_imports = _IMPORTS_SEEN[key] = _imports(parsed, name, _is_package(rel))
        for lineno, mod, names in found_imports:
            top = mod.split(".")[0]
            where = f"{rel if rel.startswith('quarter_car/') else 'shockfmu/' + rel}:{lineno}"
            if top in ("shockfmu", "quarter_car"):
                if mod in ("shockfmu", "shockfmu.fmu"):  # from shockfmu import errors
                    targets = [f"{mod}.{n}" for n in names] or [mod]
                else:
                    targets = [mod] + [f"{mod}.{n}" for n in names
                                       if _locate(f"{mod}.{n}", tree) is not None]
                for target in targets:
                    if _bundled_name(target):
                        queue.append(target)
                    else:
                        problems.append(f"{where} imports {target}: only shockfmu.errors, "
                                        "shockfmu.units, shockfmu.tables, shockfmu.physics and "
                                        "quarter_car can be bundled into an FMU")
            elif top == "pythonfmu" and name == "shockfmu.fmu.slave":
                pass
            elif top not in stdlib:
                problems.append(
                    f"{where} imports {mod}: a module bundled into an FMU may import only the "
                    "standard library (an FMU importing numpy or scipy aborts non-Python hosts "
                    "when they unload it)")
    if problems:
        raise BuildError(f"cannot bundle {unit}:\n  " + "\n  ".join(problems))
    files["__init__.py"] = _generated_init("shockfmu runtime bundled into an FMU")
    files["fmu/__init__.py"] = _generated_init("The slave of the FMU")
    if any(r.startswith("quarter_car/") for r in files):
        files.setdefault("quarter_car/__init__.py", _generated_init("quarter_car units"))
    content = hashlib.sha256()
    content.update(f"shockfmu-bundle\0{BUILDER_VERSION}\0{unit}\0".encode())
    for rel in sorted(files):
        content.update(rel.encode() + b"\0" + files[rel].encode() + b"\0")
    hash8 = content.hexdigest()[:8]
    full = hashlib.sha256(content.digest())
    full.update(f"\0pythonfmu {pythonfmu.__version__}\0".encode())
    for f in _BUILDER_FILES:
        full.update(f.read_bytes())
    # Another interpreter, or a compiler appearing or going, changes the binary.
    full.update(interpreter_record().encode())
    full.update(repr(_front_compiler()).encode())
    return Plan(unit, files, hash8, full.hexdigest())


def rewrite_imports(text, package):
    r"""Rewrite ``shockfmu``/``quarter_car`` imports of a bundled module to ``package``.

    Parameters
    ----------
    text : str
        Source of a module.
    package : str
        Name of the private package the FMU bundles the sources under.

    Returns
    -------
    str
        The source with its imports rewritten.

    Raises
    ------
    BuildError
        For imports the rewrite cannot keep correct (``import shockfmu.x``
        without ``as`` binds the name ``shockfmu``, which no longer exists).

    Examples
    --------
    >>> rewrite_imports("from shockfmu.physics.unit import Var\n", "shockfmu_rt_0")
    'from shockfmu_rt_0.physics.unit import Var\n'
    >>> rewrite_imports("from quarter_car.road import Road\n", "shockfmu_rt_0")
    'from shockfmu_rt_0.quarter_car.road import Road\n'
    """
    def repl(m):
        target = package if m.group(2) == "shockfmu" else f"{package}.quarter_car"
        return m.group(1) + target

    out = _IMPORT_RE.sub(repl, _FROM_RE.sub(repl, text))
    for node in ast.walk(ast.parse(out)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                top = alias.name.split(".")[0]
                if top in ("shockfmu", "quarter_car") or (top == package and alias.asname is None):
                    raise BuildError(
                        f"line {node.lineno}: 'import {alias.name}' cannot be bundled; write "
                        "'from shockfmu.x import y' or 'import shockfmu.x as y'")
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            if node.module.split(".")[0] in ("shockfmu", "quarter_car"):
                raise BuildError(f"line {node.lineno}: 'from {node.module} import ...' was "
                                 "not rewritten (put it at the start of a line)")
    return out


# ------------------------------------------------------------ the C front
def interpreter_record():
    """The interpreter record of the running Python, as the C front reads it.

    Returns
    -------
    str
        ``key=value`` lines: ``version``, ``libpython`` (empty when this Python
        has no shared libpython), ``home`` (``sys.base_prefix``, with
        ``:exec_prefix`` when that differs), ``executable`` (the interpreter
        of the project's environment, so a venv's site-packages are found)
        and ``stdlib`` (checked by the front before it starts Python: a
        missing standard library would make Python abort the host).
    """
    from shockfmu.fmu.hosts import HostError, find_libpython

    try:
        lib = str(find_libpython())
    except HostError:
        lib = ""
    home = sys.base_prefix
    if sys.base_exec_prefix != sys.base_prefix:
        home = f"{sys.base_prefix}{os.pathsep}{sys.base_exec_prefix}"
    values = {
        "version": sys.version.split()[0],
        "libpython": lib,
        "home": home,
        "executable": sys.executable,
        "stdlib": sysconfig.get_path("stdlib"),
    }
    head = "# The Python this FMU was built with; read by binaries/linux64/<id>.so.\n"
    return head + "".join(f"{k}={v}\n" for k, v in values.items())


def _front_compiler():
    """The C compiler for the front, or None (not Linux, or no compiler)."""
    if not sys.platform.startswith("linux"):
        return None
    from shockfmu.fmu.hosts import find_c_compiler

    return find_c_compiler()


def _front_cache_dir():
    return Path(tempfile.gettempdir()) / f"shockfmu-front-{os.getuid()}"


def compile_front(build_dir=None):
    """Compile the C front of self-contained FMUs, reusing an earlier build.

    Parameters
    ----------
    build_dir : path-like, optional
        Where the library goes; default a cache folder under the system
        temp directory.

    Returns
    -------
    Path or None
        The shared library ``shockfmu_front-<hash>.so`` (the hash covers
        source, compiler and flags), or None when there is no C compiler or
        the platform is not Linux.

    Raises
    ------
    BuildError
        If the compiler fails, with its messages.
    """
    compiler = _front_compiler()
    if compiler is None:
        return None
    from shockfmu.fmu.hosts import compile_cached

    build_dir = Path(build_dir) if build_dir is not None else _front_cache_dir()
    try:
        return compile_cached(compiler, FRONT_CFLAGS, FRONT_SOURCE, FRONT_LIBS, build_dir,
                              "shockfmu_front", ".so")
    except subprocess.CalledProcessError as exc:
        raise BuildError(f"compiling the FMU front failed ({' '.join(exc.cmd)}):\n"
                         f"{exc.stderr}") from None


# ------------------------------------------------------------------- building
def default_fmu_dir():
    r"""Where ``shockfmu build`` puts FMUs.

    ``$SHOCKFMU_FMU_DIR`` if set; else ``fmus/`` at the root of the source
    checkout the package runs from (or of the current directory when it is a
    checkout); else a user cache directory (``$XDG_CACHE_HOME/shockfmu/fmus``,
    ``~/.cache/shockfmu/fmus``, ``%LOCALAPPDATA%\shockfmu\fmus``).

    Returns
    -------
    pathlib.Path
        The folder (not created here).
    """
    env = os.environ.get("SHOCKFMU_FMU_DIR")
    if env:
        return Path(env)
    root = repo_root()
    if root is None:
        cwd = Path.cwd()
        if (cwd / "pyproject.toml").is_file() and (cwd / "src" / "shockfmu").is_dir():
            root = cwd
    if root is not None:
        return root / "fmus"
    if os.name == "nt" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "shockfmu" / "fmus"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "shockfmu" / "fmus"


def read_stamp(fmu_path):
    """The build stamp stored in an FMU, or ``None`` (missing file, not ours, corrupt).

    Parameters
    ----------
    fmu_path : str or path-like
        The FMU file.

    Returns
    -------
    dict or None
        The stamp (``stamp``: hash of the sources, and what it was built with).
    """
    try:
        with zipfile.ZipFile(fmu_path) as zf:
            return json.loads(zf.read(STAMP_ARCNAME).decode("utf-8"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def _check_contract(unit, units):
    """Problems of a unit class against the protocol, found by running it once."""
    from shockfmu.fmu.modeldescription import check_declaration

    problems = check_declaration(unit, units)
    if problems:
        return problems
    try:
        core = unit()
    except Exception as exc:
        return [f"{unit.__name__}() with the default parameters fails: {type(exc).__name__}: {exc}"]
    ins, outs = core.inputs, core.outputs
    if not (type(ins) is list and len(ins) == len(unit.INPUTS)):
        problems.append(f"inputs must be a list of {len(unit.INPUTS)} floats, got {ins!r}")
    if not (type(outs) is list and len(outs) == len(unit.OUTPUTS)):
        problems.append(f"outputs must be a list of {len(unit.OUTPUTS)} floats, got {outs!r}")
    if problems:
        return problems
    try:
        msg = core.check_inputs(0.0)
        if msg is not None:
            return [f"the default inputs are rejected: {msg}"]
        state0 = core.get_state()
        try:
            text = json.dumps(state0)
        except (TypeError, ValueError) as exc:
            return [f"get_state() is not JSON-serialisable: {exc}"]
        out0 = list(outs)
        msg = core.step(0.0, 1e-3)
        if msg is not None:
            return [f"a step of 1 ms from rest with the default inputs fails: {msg}"]
        out1 = list(core.outputs)
        core.set_state(json.loads(text))
        if core.inputs is not ins or core.outputs is not outs:
            problems.append("step()/set_state() replaced the inputs or outputs list; "
                            "update them in place (the FMU layer binds to the lists)")
        elif list(core.outputs) != out0 and not any(map(math.isnan, out0)):
            problems.append("set_state(get_state()) does not restore the outputs")
        else:
            core.step(0.0, 1e-3)
            if list(core.outputs) != out1:
                problems.append("a step repeated after set_state() gives other outputs "
                                "(state not fully saved by get_state())")
    except Exception as exc:
        problems.append(f"running the default unit fails: {type(exc).__name__}: {exc}")
    return problems


_SCRIPT = '''\
"""FMI 2.0 co-simulation slave of the shockfmu unit {name!r} ({unit}).

Generated by shockfmu build (builder {builder}); do not edit.
"""

# The generic slave, a pythonfmu Fmi2Slave subclass, under pythonfmu's name.
from {package}.fmu.slave import UnitSlave as Fmi2Slave
from {package}.fmu.slave import _hold_module_globals
from {module} import {cls}


# pythonfmu runs this script again at every fmi2Instantiate; the decorator keeps the
# module's class and takes the reference to these globals that pythonfmu then releases.
@_hold_module_globals(globals())
class {identifier}(Fmi2Slave):
    UNIT = {cls}


if locals() is not globals():  # pythonfmu's run: it keeps the __mro__ of every class here
    del Fmi2Slave, _hold_module_globals, {cls}
'''


def _forget_modules(directory):
    """Drop modules imported from ``directory`` (the staging area) from ``sys.modules``."""
    root = os.path.realpath(directory) + os.sep
    for name, mod in list(sys.modules.items()):
        f = getattr(mod, "__file__", None)
        if f and os.path.realpath(f).startswith(root):
            del sys.modules[name]


def build_unit(unit, dest_dir=None, *, source_root=None, name=None, plan=None):
    """Build the FMU of one unit.

    Parameters
    ----------
    unit : str
        ``"module:Class"`` of the unit, e.g. ``"shockfmu.physics.viscous:ViscousAbsorber"``.
    dest_dir : path-like, optional
        Directory of the FMU (default :func:`default_fmu_dir`); the file is
        ``<NAME>.fmu`` with the unit's ``NAME``. It is replaced atomically.
    source_root : path-like, optional
        Bundle the sources of another tree (a checkout or a directory with
        ``shockfmu/`` and optionally ``quarter_car/``) instead of the running
        package.
    name : str, optional
        Expected FMU name (a registry key); must equal the unit's ``NAME``.
    plan : Plan, optional
        A plan already computed by :func:`plan_bundle`.

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    BuildError
        If the unit cannot be bundled, breaks the unit protocol, or
        pythonfmu fails.
    """
    from pythonfmu.builder import FmuBuilder

    from shockfmu.fmu.modeldescription import model_description

    plan = plan or plan_bundle(unit, source_root)
    dest_dir = Path(dest_dir) if dest_dir is not None else default_fmu_dir()
    dest_dir.mkdir(parents=True, exist_ok=True)
    clsname = unit.split(":")[1]
    with tempfile.TemporaryDirectory(prefix="shockfmu_build_") as tmp:
        stage = Path(tmp) / "stage"
        pkg_dir = stage / plan.package
        for rel, text in plan.files.items():
            target = pkg_dir / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                target.write_text(rewrite_imports(text, plan.package), encoding="utf-8")
            except BuildError as exc:
                raise BuildError(f"{rel}: {exc}") from None
        sys.path.insert(0, str(stage))
        importlib.invalidate_caches()
        try:
            try:
                module = importlib.import_module(plan.module)
                cls = getattr(module, clsname)
                units = importlib.import_module(f"{plan.package}.physics.unit").UNITS
            except Exception as exc:
                raise BuildError(f"cannot import {unit} from the bundle: "
                                 f"{type(exc).__name__}: {exc}") from exc
            fmu_name = cls.NAME
            if name is not None and name != fmu_name:
                raise BuildError(f"registry name {name!r} differs from {clsname}.NAME = "
                                 f"{fmu_name!r}")
            if not re.fullmatch(r"[a-z][a-z0-9_]*", fmu_name):
                raise BuildError(f"{clsname}.NAME = {fmu_name!r}: use lower_case letters, "
                                 "digits and '_'")
            problems = _check_contract(cls, units)
            if problems:
                raise BuildError(f"{unit} breaks the unit protocol:\n  " + "\n  ".join(problems))
            identifier = registry.model_identifier(fmu_name)
            slave_module = f"{fmu_name}_{plan.hash8}"
            script = stage / f"{slave_module}.py"
            script.write_text(_SCRIPT.format(
                name=fmu_name, unit=unit, builder=BUILDER_VERSION, package=plan.package,
                module=plan.module, cls=clsname, identifier=identifier), encoding="utf-8")
            front = compile_front()
            stamp = {
                "builder": BUILDER_VERSION,
                "self_contained": front is not None,
                "stamp": plan.stamp,
                "unit": unit,
                "name": fmu_name,
                "model_identifier": identifier,
                "package": plan.package,
                "slave_module": slave_module,
                "shockfmu_version": shockfmu.__version__,
                "pythonfmu_version": pythonfmu.__version__,
                "files": {rel: hashlib.sha256(text.encode()).hexdigest()[:16]
                          for rel, text in sorted(plan.files.items())},
            }
            stamp_file = stage / STAMP_NAME
            stamp_file.write_text(json.dumps(stamp, indent=1) + "\n", encoding="utf-8")
            try:
                raw = FmuBuilder.build_FMU(script, dest=Path(tmp) / "out",
                                           project_files=[pkg_dir, stamp_file])
            except Exception as exc:
                raise BuildError(f"pythonfmu failed to build {fmu_name}: "
                                 f"{type(exc).__name__}: {exc}") from exc
            with zipfile.ZipFile(raw) as zf:
                reference = zf.read("modelDescription.xml")
            xml = model_description(
                cls, reference, model_identifier=identifier,
                guid="{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "shockfmu:" + plan.stamp)) + "}",
                generation_tool=(f"shockfmu {shockfmu.__version__} (builder {BUILDER_VERSION}) "
                                 f"with PythonFMU {pythonfmu.__version__}"),
                version=f"{shockfmu.__version__}+{plan.hash8}", units=units)
        finally:
            if str(stage) in sys.path:
                sys.path.remove(str(stage))
            _forget_modules(stage)
        final = dest_dir / f"{fmu_name}.fmu"
        tmp_fmu = dest_dir / f".{fmu_name}.fmu.{os.getpid()}.tmp"
        linux_binary = f"binaries/linux64/{identifier}.so"
        try:
            with zipfile.ZipFile(raw) as src, \
                    zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as dst:
                dst.writestr("modelDescription.xml", xml)
                dst.writestr(RECORD_ARCNAME, interpreter_record())
                for info in src.infolist():
                    if info.filename == "modelDescription.xml":
                        continue
                    if front is not None and info.filename == linux_binary:
                        # pythonfmu's library moves aside; the front takes its name.
                        dst.writestr(f"binaries/linux64/{INNER_LIBRARY}", src.read(info))
                        dst.write(front, linux_binary)
                        continue
                    data = src.read(info)
                    dst.writestr(info.filename, data)
                    if info.filename.startswith("resources/") and info.filename.endswith(".py"):
                        dst.writestr(*_bytecode_member(info.filename, data))
            os.replace(tmp_fmu, final)
        finally:
            if tmp_fmu.exists():
                tmp_fmu.unlink()
    return final


def _bytecode_member(member, source):
    """``(name, data)`` of the compiled ``__pycache__`` entry of the source member ``member``.

    The FMU is unpacked to a new folder for every run, where the interpreter
    would compile every bundled module again (about 0.2 s for the built-in
    scenario's two Python units). The bytecode goes in with the source,
    marked as unchecked-hash (PEP 552): unzipping does not keep file times,
    so a timestamp-checked file would be thrown away. An interpreter of
    another version looks for its own tag and compiles the source as before.
    """
    import importlib.util
    import posixpath

    code = compile(source, member, "exec", dont_inherit=True)
    data = importlib._bootstrap_external._code_to_hash_pyc(
        code, importlib.util.source_hash(source), checked=False)
    folder, name = posixpath.split(member)
    tag = sys.implementation.cache_tag
    return f"{folder}/__pycache__/{name[:-3]}.{tag}.pyc", bytes(data)


def _names(names):
    if names is None:
        return list(registry.UNITS)
    if isinstance(names, str):
        names = [names]
    names = list(names)
    unknown = [n for n in names if n not in registry.UNITS]
    if unknown:
        raise BuildError(f"unknown FMU {', '.join(map(repr, unknown))}; known: "
                         f"{', '.join(registry.UNITS)}")
    return names


def is_up_to_date(name, dest_dir=None, *, source_root=None):
    """Whether ``dest_dir/<name>.fmu`` carries the stamp of the current sources.

    Parameters
    ----------
    name : str
        FMU name of the registry.
    dest_dir : str or path-like, optional
        Folder of the FMUs; default :func:`default_fmu_dir`.
    source_root : str or path-like, optional
        The sources to compare with (see :func:`source_tree`).

    Returns
    -------
    bool
        True when the FMU exists and was built from these sources.
    """
    dest_dir = Path(dest_dir) if dest_dir is not None else default_fmu_dir()
    plan = plan_bundle(registry.UNITS[name], source_root)
    stamp = read_stamp(dest_dir / f"{name}.fmu")
    return stamp is not None and stamp.get("stamp") == plan.stamp


def build_all(dest_dir=None, force=False, names=None, *, source_root=None, report=None):
    """Build the FMUs of the registry that are missing or stale.

    Parameters
    ----------
    dest_dir : path-like, optional
        Directory of the FMUs (default :func:`default_fmu_dir`).
    force : bool
        Rebuild even when up to date.
    names : iterable of str, optional
        FMU names (keys of :data:`shockfmu.fmu.registry.UNITS`); default all.
    source_root : path-like, optional
        Alternative sources (see :func:`build_unit`).
    report : callable, optional
        Called as ``report(name, path, built)`` for every FMU.

    Returns
    -------
    list of Path
        The FMU files, in the order of ``names``.
    """
    dest_dir = Path(dest_dir) if dest_dir is not None else default_fmu_dir()
    paths = []
    for name in _names(names):
        unit = registry.UNITS[name]
        plan = plan_bundle(unit, source_root)
        path = dest_dir / f"{name}.fmu"
        stamp = read_stamp(path)
        built = force or stamp is None or stamp.get("stamp") != plan.stamp
        if built:
            path = build_unit(unit, dest_dir, source_root=source_root, name=name, plan=plan)
        if report is not None:
            report(name, path, built)
        paths.append(path)
    return paths


def ensure_built(names=None, dest_dir=None, *, source_root=None):
    """Up-to-date FMUs for other commands (``cosim``, ``bench``, tests).

    Parameters
    ----------
    names : str or iterable of str, optional
        FMU names; default all of the registry.
    dest_dir : str or path-like, optional
        Folder of the FMUs, as for :func:`build_all`.
    source_root : str or path-like, optional
        The sources, as for :func:`build_all`.

    Returns
    -------
    dict
        FMU name -> Path of the FMU file.
    """
    names = _names(names)
    paths = build_all(dest_dir, names=names, source_root=source_root)
    return dict(zip(names, paths))


def copy_sources(dest, source_root=None):
    """Copy the bundleable sources (``shockfmu`` and ``quarter_car``) to ``dest``.

    A starting point for :func:`build_unit`'s ``source_root`` (e.g. to build a
    variant of the physics side by side).

    Parameters
    ----------
    dest : str or path-like
        Folder to copy into (must not hold ``shockfmu/`` yet).
    source_root : str or path-like, optional
        Where to copy from (see :func:`source_tree`).

    Returns
    -------
    pathlib.Path
        ``dest``.
    """
    tree = source_tree(source_root)
    dest = Path(dest)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(tree.shockfmu, dest / "shockfmu", ignore=ignore)
    if tree.quarter_car is not None:
        shutil.copytree(tree.quarter_car, dest / "quarter_car", ignore=ignore)
    return dest
