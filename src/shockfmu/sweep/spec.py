"""Sweep files (TOML): what to vary, what to keep, how long to run.

::

    [sweep]
    name = "mmr_resistance"
    system = "../quarter_car_mmr.ssd"     # relative to this file
    stop_time = 10.0                      # [s]
    step = 2e-3                           # [s] communication step
    settle = 1.0                          # [s] left out of the RMS figures
    metrics = ["P_avg", "a_w", "tire_load", "x_rms"]
    time_limit = 600                      # [s] of wall time per run (optional)

    [fixed]                               # start values shared by every run
    "road.seed" = 3

    [parameters."absorber.R_load"]        # a list ...
    values = [2, 5, 10, 20, 50]
    unit = "ohm"

    [parameters."road.V"]                 # ... evenly spaced values ...
    start = 20
    stop = 40
    num = 3
    unit = "mph"
    condition = true                      # an operating condition, not a design choice

    [parameters."absorber.k_h"]           # ... or a range to sample
    min = 5
    max = 30
    scale = "log"                         # "linear" (default) or "log"

    [sampling]                            # needed when a parameter is a range
    method = "lhs"                        # "lhs" (Latin hypercube) or "random"
    samples = 20
    seed = 1

Runs are the Cartesian product of the listed parameters, crossed with the
``samples`` points drawn for the range parameters.  Values are given in
``unit`` and converted to the unit the FMU declares for the variable (SI).
A parameter marked ``condition = true`` is an operating condition (speed,
road class, road seed): the plots average a design's metrics over them.

A run still going after ``time_limit`` seconds of wall time stops at the end
of its current step and is a failed row that says so; the limit is not part of
the sweep's fingerprint, so a rerun with a larger one and ``--retry-failed``
runs those again into the same folder.

Each run has a stable ``run_id``: a hash of the start values it sets (swept
and fixed, in the FMU's units), so the same point has the same id in every
process, on every machine and in every rerun.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shockfmu.errors import ParameterError, ShockFMUError

__all__ = ["METRICS", "Parameter", "Run", "SweepSpec", "load_sweep", "run_id"]

#: Metric name -> (unit, meaning). Several absorbers: power is the sum, the
#: others are the largest over absorbers, tires or vehicle signals.
METRICS = {
    "P_avg": ("W", "average harvested power (all absorbers)"),
    "P_peak": ("W", "peak harvested power (all absorbers)"),
    "a_w": ("m/s^2", "ISO 2631-1 Wk-weighted RMS body acceleration"),
    "tire_load": ("1", "RMS dynamic tire load / static load (worst tire)"),
    "x_rms": ("m", "RMS suspension travel (largest over absorbers)"),
    "x_peak": ("m", "peak suspension travel (largest over absorbers)"),
    "v_rms": ("m/s", "RMS absorber velocity (largest over absorbers)"),
}

#: Units a sweep file may use beyond those of the system and of shockfmu.ssp.units.KNOWN:
#: name -> (SI base unit it scales, factor to it).
_EXTRA_UNITS = {"mph": ("m/s", 0.44704), "kohm": ("ohm", 1e3), "mohm": ("ohm", 1e-3)}

_SAMPLING = ("lhs", "random")


@dataclass(frozen=True)
class Parameter:
    """One swept start value.

    Attributes
    ----------
    name : str
        ``"component.variable"``.
    unit : str or None
        Unit of the values in the sweep file (and of the results column).
    to_fmu : float
        Factor from ``unit`` to the FMU's unit of the variable.
    values : tuple of float or None
        The listed values (a grid factor), in ``unit``.
    low, high : float or None
        The range of a sampled parameter, in ``unit``.
    scale : {"linear", "log"}
        How a range is sampled.
    condition : bool
        An operating condition rather than a design choice.
    """

    name: str
    unit: str | None
    to_fmu: float
    values: tuple | None = None
    low: float | None = None
    high: float | None = None
    scale: str = "linear"
    condition: bool = False

    @property
    def sampled(self):
        """Whether the parameter is a range drawn by the sweep's sampling."""
        return self.values is None


@dataclass(frozen=True)
class Run:
    """One point of the sweep.

    Attributes
    ----------
    index : int
        Position in the sweep's run list.
    run_id : str
        Stable hash of the start values (see :func:`run_id`).
    values : dict
        Swept parameter -> value in the sweep file's unit (the result columns).
    start_values : dict
        ``"component.variable"`` -> value in the FMU's unit: the swept and the
        fixed start values the run sets.
    """

    index: int
    run_id: str
    values: dict
    start_values: dict


@dataclass
class SweepSpec:
    """A parsed sweep file (see the module docstring).

    Attributes
    ----------
    path : Path
        The sweep file.
    name : str
    system : Path
        The SSD file.
    stop_time, step, settle : float
        [s].
    metrics : list of str
        Keys of :data:`METRICS`.
    fixed : dict
        Start values every run sets (FMU units).
    parameters : list of Parameter
    method : str
        ``"grid"`` when no parameter is a range, else ``"lhs"`` or ``"random"``.
    samples : int
        Points drawn for the range parameters (0 without any).
    seed : int
    options : dict
        Master options (``algorithm``, ``coupling``).
    time_limit : float or None
        Wall time a run may take [s]; ``None``: no limit.
    """

    path: Path
    name: str
    system: Path
    stop_time: float
    step: float
    settle: float
    metrics: list
    fixed: dict
    parameters: list
    method: str = "grid"
    samples: int = 0
    seed: int = 0
    options: dict = field(default_factory=dict)
    time_limit: float | None = None

    def runs(self):
        """The runs of the sweep, in a fixed order.

        Returns
        -------
        list of Run
        """
        grid = [p for p in self.parameters if not p.sampled]
        ranged = [p for p in self.parameters if p.sampled]
        samples = _draw(ranged, self.method, self.samples, self.seed) if ranged else [()]
        runs = []
        for combo in itertools.product(*(p.values for p in grid)):
            for drawn in samples:
                values = dict(zip((p.name for p in grid), combo))
                values.update(zip((p.name for p in ranged), drawn))
                values = {p.name: values[p.name] for p in self.parameters}  # file order
                start = dict(self.fixed)
                for p in self.parameters:
                    start[p.name] = values[p.name] * p.to_fmu
                runs.append(Run(len(runs), run_id(start), values, start))
        return runs

    def fingerprint(self):
        """What must not change between a sweep and its rerun into the same folder.

        Returns
        -------
        dict
            System file hash, FMU build stamps, times, fixed values, options.
            The parameter lists are not part of it: extending a list and
            rerunning adds the new points. Nor is ``time_limit``: it changes
            which runs end, not what a finished run computes.
        """
        return {"system_sha256": hashlib.sha256(self.system.read_bytes()).hexdigest(),
                "fmus": _fmu_stamps(self.system),
                "stop_time": self.stop_time, "step": self.step, "settle": self.settle,
                "fixed": {k: self.fixed[k] for k in sorted(self.fixed)},
                "options": {k: self.options[k] for k in sorted(self.options)}}

    def units(self):
        """Column -> unit of the results table (parameters and metrics).

        Returns
        -------
        dict
            Column name -> unit text (``"1"`` for a number without unit).
        """
        out = {p.name: p.unit or "1" for p in self.parameters}
        out.update({m: METRICS[m][0] for m in self.metrics})
        return out


def run_id(start_values):
    """Stable id of a run: SHA-256 of its start values, first 16 hex digits.

    Parameters
    ----------
    start_values : dict
        ``"component.variable"`` -> number (or string).

    Returns
    -------
    str
        16 lower-case hex digits.

    Examples
    --------
    >>> run_id({"absorber.R_load": 10.0}) == run_id({"absorber.R_load": 10})
    True
    >>> run_id({"absorber.R_load": 10.0, "road.V": 13.4112})
    '7034c9b228b57073'
    """
    canon = {}
    for k in sorted(start_values):
        v = start_values[k]
        canon[k] = repr(float(v)) if isinstance(v, (int, float)) else str(v)
    text = json.dumps(canon, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


# ------------------------------------------------------------------ reading
def load_sweep(path):
    """Read and check a sweep file.

    Parameters
    ----------
    path : str or Path
        The sweep file (TOML); a relative system path in it is relative to it.

    Returns
    -------
    SweepSpec
        The checked sweep.

    Raises
    ------
    ParameterError
        Listing every problem of the file (unknown keys, components or
        variables, incompatible units, empty or inverted ranges, ...).
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"sweep file {path}: not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"sweep file {path}: not valid TOML ({exc})") from None
    problems = []
    where = f"{path}"
    unknown = set(doc) - {"sweep", "fixed", "parameters", "sampling"}
    if unknown:
        problems.append(f"{where}: unknown tables {sorted(unknown)} (expected sweep, fixed, "
                        "parameters, sampling)")
    sw = doc.get("sweep", {})
    unknown = set(sw) - {"name", "system", "stop_time", "step", "settle", "metrics",
                         "algorithm", "coupling", "time_limit"}
    if unknown:
        problems.append(f"{where} [sweep]: unknown keys {sorted(unknown)}")
    system_path = None
    if "system" not in sw:
        problems.append(f"{where} [sweep]: 'system' (the SSD file) is missing")
    else:
        system_path = (path.parent / sw["system"]).resolve()
        if not system_path.is_file():
            problems.append(f"{where} [sweep]: system = {sw['system']!r}: no such file "
                            f"({system_path})")
            system_path = None
    times = {}
    for key, default in (("stop_time", None), ("step", None), ("settle", 0.0)):
        value = sw.get(key, default)
        if value is None:
            problems.append(f"{where} [sweep]: {key!r} [s] is missing")
            continue
        if not isinstance(value, (int, float)) or isinstance(value, bool) \
                or not math.isfinite(value) or value < 0 or (key != "settle" and value == 0):
            problems.append(f"{where} [sweep]: {key} = {value!r} s: must be a number "
                            f"{'>= 0' if key == 'settle' else '> 0'}")
            continue
        times[key] = float(value)
    if len(times) == 3 and times["settle"] >= times["stop_time"]:
        problems.append(f"{where} [sweep]: settle = {times['settle']:g} s must be less than "
                        f"stop_time = {times['stop_time']:g} s")
    metrics = sw.get("metrics", ["P_avg", "a_w", "tire_load", "x_rms"])
    if not isinstance(metrics, list) or not metrics:
        problems.append(f"{where} [sweep]: metrics = {metrics!r}: must be a non-empty list")
        metrics = []
    bad = [m for m in metrics if m not in METRICS]
    if bad:
        problems.append(f"{where} [sweep]: unknown metrics {bad} (known: {', '.join(METRICS)})")
    options = {k: sw[k] for k in ("algorithm", "coupling") if k in sw}
    time_limit = sw.get("time_limit")
    if time_limit is not None and (not isinstance(time_limit, (int, float))
                                   or isinstance(time_limit, bool)
                                   or not math.isfinite(time_limit) or time_limit <= 0):
        problems.append(f"{where} [sweep]: time_limit = {time_limit!r} s: must be a number > 0 "
                        "(wall time per run)")
        time_limit = None

    system = None
    if system_path is not None:
        from shockfmu.ssp.ssd import read_ssd

        try:
            system = read_ssd(system_path)
            ensure_fmus(system)
        except Exception as exc:  # SSPError lists the file's problems; BuildError says why
            problems.append(f"{where} [sweep]: system {system_path}: {exc}")
            system = None
    fixed = {}
    for name, value in (doc.get("fixed") or {}).items():
        if not isinstance(value, (int, float, str)) or isinstance(value, bool):
            problems.append(f"{where} [fixed]: {name} = {value!r}: must be a number or a string")
            continue
        if system is not None:
            factor = _check_variable(system, name, None, f"{where} [fixed]", problems)
            if not isinstance(value, str):
                _check_range(system, name, (float(value),), factor, None, f"{where} [fixed]",
                             problems)
        fixed[name] = float(value) if not isinstance(value, str) else value

    params = []
    for name, table in (doc.get("parameters") or {}).items():
        p = _parameter(name, table, system, f"{where} [parameters.\"{name}\"]", problems)
        if p is not None:
            if name in fixed:
                problems.append(f"{where}: {name} is both fixed and swept")
            params.append(p)
    if not doc.get("parameters"):
        problems.append(f"{where}: no [parameters.\"unit.variable\"] table: nothing to sweep")

    sampling = doc.get("sampling")
    method, samples, seed = "grid", 0, 0
    ranged = [p.name for p in params if p.sampled]
    if ranged and sampling is None:
        problems.append(f"{where}: {', '.join(ranged)} given as a range (min, max) need a "
                        "[sampling] table (method = \"lhs\" or \"random\", samples, seed)")
    if sampling is not None:
        unknown = set(sampling) - {"method", "samples", "seed"}
        if unknown:
            problems.append(f"{where} [sampling]: unknown keys {sorted(unknown)}")
        method = sampling.get("method", "lhs")
        if method not in _SAMPLING:
            problems.append(f"{where} [sampling]: method = {method!r}: must be one of "
                            f"{', '.join(_SAMPLING)}")
        samples = sampling.get("samples")
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            problems.append(f"{where} [sampling]: samples = {samples!r}: must be an integer >= 1")
            samples = 0
        seed = sampling.get("seed")
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            problems.append(f"{where} [sampling]: seed = {seed!r}: must be an integer >= 0 "
                            "(a sweep is reproducible only when seeded)")
            seed = 0
        if not ranged:
            problems.append(f"{where} [sampling]: no parameter is a range (min, max) to sample")
    if problems:
        raise ParameterError("invalid sweep file:\n  " + "\n  ".join(problems))
    return SweepSpec(path=path, name=str(sw.get("name", path.stem)), system=system_path,
                     stop_time=times["stop_time"], step=times["step"], settle=times["settle"],
                     metrics=list(metrics), fixed=fixed, parameters=params, method=method,
                     samples=samples, seed=seed, options=options,
                     time_limit=None if time_limit is None else float(time_limit))


def ensure_fmus(system):
    """Build the stale shockfmu FMUs a system names in the default FMU folder.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        The sweep's system; FMUs elsewhere than the default folder are left alone.
    """
    from shockfmu.fmu import registry
    from shockfmu.fmu.build import default_fmu_dir, ensure_built

    fmu_dir = Path(default_fmu_dir()).resolve()
    names = sorted({Path(c.source).stem for c in system.components
                    if Path(c.source).suffix == ".fmu"
                    and Path(c.source).parent.resolve() == fmu_dir
                    and Path(c.source).stem in registry.UNITS})
    if names:
        ensure_built(names)


def _fmu_unit(system, name):
    """(unit symbol or None, FMUInfo) of variable ``name`` = "component.variable"."""
    from shockfmu.ssp.ssd import fmu_info

    comp, _, var = name.partition(".")
    info = fmu_info(system.component(comp).source)
    return info.unit_of(var), info


def _check_variable(system, name, unit, where, problems):
    """Check ``name`` exists and can be set; return the factor from ``unit`` to the FMU's."""
    comp, sep, var = name.partition(".")
    names = [c.name for c in system.components]
    if not sep or not var:
        problems.append(f"{where}: {name!r}: expected component.variable")
        return None
    if comp not in names:
        problems.append(f"{where}: no component {comp!r} in the system "
                        f"(components: {', '.join(names)})")
        return None
    try:
        fmu_unit, info = _fmu_unit(system, name)
    except (OSError, ValueError) as exc:
        problems.append(f"{where}: cannot read the FMU of {comp!r}: {exc}")
        return None
    v = info.variables.get(var)
    if v is None:
        problems.append(f"{where}: {comp!r} has no variable {var!r}")
        return None
    if v.causality not in ("parameter", "input"):
        problems.append(f"{where}: {name} is an {v.causality}; only parameters and inputs "
                        "can be swept")
        return None
    if unit is None or unit == fmu_unit:
        return 1.0
    factor = _unit_factor(unit, fmu_unit, system)
    if factor is None:
        problems.append(f"{where}: unit {unit!r} does not convert to {fmu_unit or '1'!r}, "
                        f"the unit of {name}")
    return factor


def _check_range(system, name, numbers, factor, unit, where, problems):
    """Each of ``numbers`` (in ``unit``, ``factor`` to the FMU's) inside the range the FMU
    declares for ``name`` (its ``min``/``max``): a value outside fails every run at it."""
    from shockfmu.cosim.graph import declared_bound

    try:
        fmu_unit, info = _fmu_unit(system, name)
    except (OSError, ValueError):
        return  # (_check_variable said so)
    comp, _, var = name.partition(".")
    v = info.variables.get(var)
    if v is None or factor is None:
        return
    try:  # the variable's own min/max or its declared type's, as the master reads them
        lo = declared_bound(system.component(comp), v, "min", -math.inf)
        hi = declared_bound(system.component(comp), v, "max", math.inf)
    except ShockFMUError as exc:
        problems.append(f"{where}: {exc}")
        return
    bad = [x for x in numbers if not lo <= x * factor <= hi]
    if bad:
        shown = unit or fmu_unit or "1"
        span = (f"min = {lo!r}" if hi == math.inf else f"max = {hi!r}" if lo == -math.inf
                else f"min = {lo!r}, max = {hi!r}")
        problems.append(f"{where}: {', '.join(f'{x:g}' for x in bad)} {shown} outside what "
                        f"the FMU declares for {name} ({span} {fmu_unit or '1'}): every run "
                        "there would fail")


def _unit_factor(unit, target, system):
    """Factor from ``unit`` to ``target`` (both plain scalings), ``None`` if incompatible."""
    from shockfmu.ssp.units import KNOWN, conversion

    table = dict(KNOWN)
    table.update(system.units or {})

    def resolve(u):
        if u in _EXTRA_UNITS:
            base, f = _EXTRA_UNITS[u]
            d = table.get(base)
            return None if d is None else (d, f)
        d = table.get(u)
        return None if d is None else (d, 1.0)

    a, b = resolve(unit), resolve(target or "1")
    if a is None or b is None:
        return None
    conv = conversion(a[0], b[0])
    if conv is None or conv[1] != 0.0:
        return None
    return a[1] * conv[0] / b[1]


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _parameter(name, table, system, where, problems):
    if not isinstance(table, dict):
        problems.append(f"{where}: must be a table (values = [...], or start/stop/num, "
                        "or min/max)")
        return None
    unknown = set(table) - {"values", "start", "stop", "num", "min", "max", "scale", "unit",
                            "condition"}
    if unknown:
        problems.append(f"{where}: unknown keys {sorted(unknown)}")
    unit = table.get("unit")
    factor = 1.0
    if system is not None:
        factor = _check_variable(system, name, unit, where, problems)
    scale = table.get("scale", "linear")
    if scale not in ("linear", "log"):
        problems.append(f"{where}: scale = {scale!r}: must be 'linear' or 'log'")
        return None
    forms = [k for k, keys in (("values", ("values",)), ("spaced", ("start", "stop", "num")),
                               ("range", ("min", "max"))) if any(x in table for x in keys)]
    if len(forms) != 1:
        problems.append(f"{where}: give exactly one of values = [...], start/stop/num, "
                        f"or min/max (found: {', '.join(forms) or 'none'})")
        return None
    condition = bool(table.get("condition", False))
    values = low = high = None
    if forms[0] == "values":
        values = table["values"]
        if not isinstance(values, list) or not values or not all(map(_number, values)):
            problems.append(f"{where}: values = {values!r}: must be a non-empty list of numbers")
            return None
        if len(set(values)) != len(values):
            problems.append(f"{where}: values = {values!r}: repeated values")
            return None
        values = tuple(float(v) for v in values)
    elif forms[0] == "spaced":
        start, stop, num = table.get("start"), table.get("stop"), table.get("num")
        if not (_number(start) and _number(stop) and isinstance(num, int) and num >= 1):
            problems.append(f"{where}: start = {start!r}, stop = {stop!r}, num = {num!r}: "
                            "need two numbers and an integer num >= 1")
            return None
        if scale == "log" and (start <= 0 or stop <= 0):
            problems.append(f"{where}: scale = 'log' needs start and stop > 0 "
                            f"(start = {start!r}, stop = {stop!r})")
            return None
        fn = np.geomspace if scale == "log" else np.linspace
        values = tuple(float(v) for v in fn(start, stop, num))
    else:
        low, high = table.get("min"), table.get("max")
        if not (_number(low) and _number(high) and low < high):
            problems.append(f"{where}: min = {low!r}, max = {high!r}: need two numbers, "
                            "min < max")
            return None
        if scale == "log" and low <= 0:
            problems.append(f"{where}: scale = 'log' needs min > 0 (min = {low!r})")
            return None
        low, high = float(low), float(high)
    if factor is None:
        return None
    if system is not None:
        _check_range(system, name, values if values is not None else (low, high), factor, unit,
                     where, problems)
    return Parameter(name=name, unit=unit, to_fmu=float(factor), values=values, low=low,
                     high=high, scale=scale, condition=condition)


def _draw(params, method, n, seed):
    """``n`` points of the range parameters, seeded: Latin hypercube or uniform random."""
    d = len(params)
    if method == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    out = np.empty_like(u)
    for j, p in enumerate(params):
        if p.scale == "log":
            out[:, j] = np.exp(np.log(p.low) + u[:, j] * (np.log(p.high) - np.log(p.low)))
        else:
            out[:, j] = p.low + u[:, j] * (p.high - p.low)
    return [tuple(float(x) for x in row) for row in out]


def _fmu_stamps(system_path):
    """Component -> build stamp (shockfmu FMUs) or SHA-256 of the file."""
    from shockfmu.fmu.build import read_stamp
    from shockfmu.ssp.ssd import read_ssd

    out = {}
    for c in read_ssd(system_path).components:
        stamp = None
        try:
            stamp = (read_stamp(c.source) or {}).get("stamp")
        except Exception:  # not a shockfmu build: fall back to the content
            stamp = None
        if stamp is None:
            try:
                stamp = hashlib.sha256(Path(c.source).read_bytes()).hexdigest()
            except OSError:
                stamp = "missing"
        out[c.name] = stamp
    return out
