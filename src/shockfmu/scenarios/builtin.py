"""The built-in scenario: quarter car + regenerative absorber + ISO 8608 road.

::

    road.z_r  -> car.z_r          car.x -> absorber.x
    road.dz_r -> car.dz_r         car.v -> absorber.v
                                  absorber.F -> car.F

Defaults: golden quarter car (``quarter_car``'s default parameters, no
internal damper; the unit written in C when a C compiler is at hand, see
:func:`vehicle_fmu`), the MMR absorber with its default (thesis) parameters,
an ISO 8608 class C random road at 30 mph, 60 s with a 2 ms step.

Why 2 ms: against a 0.25 ms run of the same 20 s the mean harvested power
differs by 0.04 %, the Wk-weighted body acceleration by 0.02 % and the RMS
travel by 0.9 %; at 4 ms the power is 9 % off and at 5 ms the absorber's stiff
clutch (K_c = 5e6 N/m against the 37.5 kg wheel, 58 Hz) makes the coupling
unstable (``python benchmarks/bench_default_scenario.py`` prints the table).

The FMUs come from :func:`shockfmu.fmu.build.ensure_built`; units that are not
in the registry yet are built from their ``module:Class`` beside the others.
"""

from __future__ import annotations

from quarter_car.road import CLASSES, KINDS, MPH
from shockfmu.errors import ParameterError
from shockfmu.physics.registry import VEHICLE_PARAMETERS
from shockfmu.ssp.model import Component, Connection, System

__all__ = ["MPH", "default_system", "apply_parameters", "fmu_path", "system_name",
           "vehicle_fmu"]

#: Unit classes of the vehicle and road FMUs, tried when a name is not registered.
_FALLBACK = {
    "quarter_car": ("quarter_car", "quarter_car.quarter_car:QuarterCar"),
    "road": ("road_profile", "quarter_car.road:RoadProfile"),
    "road_profile": ("road_profile", "quarter_car.road:RoadProfile"),
}


def fmu_path(name):
    """Path of an up-to-date FMU called ``name`` (built when missing or stale).

    Parameters
    ----------
    name : str
        A registry name (``"mmr"``, ``"quarter_car"``, ...); ``"road"``
        also finds ``"road_profile"``.

    Returns
    -------
    pathlib.Path
        The FMU file.
    """
    from shockfmu.fmu import registry
    from shockfmu.fmu.build import build_unit, default_fmu_dir, ensure_built, plan_bundle, \
        read_stamp

    candidates = [name] + (["road_profile"] if name == "road" else []) \
        + (["road"] if name == "road_profile" else [])
    for n in candidates:
        if n in registry.UNITS:
            return ensure_built([n])[n]
    if name not in _FALLBACK:
        return ensure_built([name])[name]  # raises BuildError naming the known FMUs
    file_name, unit = _FALLBACK[name]
    dest = default_fmu_dir()
    path = dest / f"{file_name}.fmu"
    stamp = read_stamp(path)
    if stamp is None or stamp.get("stamp") != plan_bundle(unit).stamp:
        path = build_unit(unit, dest)
    return path


def vehicle_fmu(vehicle="auto"):
    """The quarter car FMU of the built-in system and what it is.

    Parameters
    ----------
    vehicle : {"auto", "c", "python"}
        ``"c"``: the quarter car written in C (:mod:`quarter_car.c_build`),
        built with the machine's C compiler; ``"python"``: the pythonfmu unit
        :class:`quarter_car.quarter_car.QuarterCar`; ``"auto"``: C when it can
        be built, else pythonfmu. Both have the same variables and give the same
        results (to 1e-14, ``tests/integration/test_vehicle_swap.py``); the C
        unit costs no Python per FMI call, so the built-in run is about a third
        faster with it.

    Returns
    -------
    (pathlib.Path, str)
        The FMU and ``"C"`` or ``"pythonfmu"``.
    """
    from shockfmu.errors import BuildError

    if vehicle not in ("auto", "c", "python"):
        raise ParameterError(f"vehicle = {vehicle!r}: must be 'auto', 'c' or 'python'")
    if vehicle != "python":
        from quarter_car.c_build import ensure_c_quarter_car
        from shockfmu.fmu.build import default_fmu_dir

        try:
            return ensure_c_quarter_car(default_fmu_dir())[0], "C"
        except BuildError:
            if vehicle == "c":
                raise
    return fmu_path("quarter_car"), "pythonfmu"


def default_system(absorber="mmr", road_class="C", speed=30.0 * MPH, duration=60.0, step=2e-3,
                   seed=1, vehicle="auto", parameters=None):
    """The default quarter-car system.

    Parameters
    ----------
    absorber : str
        Absorber FMU name: ``"mmr"``, ``"rack_pinion"``, ``"ball_screw_mmr"``
        or ``"viscous"``.
    road_class : str or int
        ISO 8608 class ``"A"`` ... ``"H"`` (or 0 ... 7).
    speed : float
        Vehicle speed [m/s] (default 30 mph).
    duration : float
        Stop time [s].
    step : float
        Communication step [s] (see the module docstring for the 2 ms default).
    seed : int
        Seed of the random road.
    vehicle : {"auto", "c", "python"}
        Which quarter car FMU (see :func:`vehicle_fmu`).
    parameters : dict, optional
        ``{"component.variable": value}`` start values set on top (what
        ``--param`` gives, :func:`apply_parameters`); the system's name is
        made from the values after them, so ``road.road_class = 3`` names a
        class D road.

    Returns
    -------
    shockfmu.ssp.model.System
        The system: road, car and absorber, connected by the port contract.
    """
    if isinstance(road_class, str):
        if road_class.upper() not in CLASSES or len(road_class) != 1:
            raise ParameterError(f"road_class = {road_class!r}: must be one of A ... H")
        k = CLASSES.index(road_class.upper())
    else:
        k = int(road_class)
    car, kind = vehicle_fmu(vehicle)
    paths = {"car": car, "road": fmu_path("road"), "absorber": fmu_path(absorber)}
    system = System(
        name="",
        components=[
            Component("road", str(paths["road"]),
                      parameters={"kind": 1.0, "road_class": float(k), "V": float(speed),
                                  "seed": float(seed)}),
            Component("car", str(paths["car"])),
            Component("absorber", str(paths["absorber"]),
                      parameters=dict(VEHICLE_PARAMETERS.get(absorber, {}))),
        ],
        connections=[
            Connection("road", "z_r", "car", "z_r"),
            Connection("road", "dz_r", "car", "dz_r"),
            Connection("car", "x", "absorber", "x"),
            Connection("car", "v", "absorber", "v"),
            Connection("absorber", "F", "car", "F"),
        ],
        start_time=0.0,
        stop_time=float(duration),
        step_size=float(step),
    )
    apply_parameters(system, dict(parameters or {}))
    system.name = system_name(system, kind, absorber)
    return system


def system_name(system, vehicle_kind, absorber):
    """The one-line name of the built-in system from its road's current start values.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        A system with a ``road`` component (:func:`default_system`).
    vehicle_kind : str
        ``"C"`` or ``"pythonfmu"`` (see :func:`vehicle_fmu`).
    absorber : str
        Absorber FMU name.

    Returns
    -------
    str
        E.g. ``"quarter car (C) + mmr on an ISO 8608 class D road at 30 mph"``.

    Examples
    --------
    >>> s = System("", [Component("road", "road.fmu", parameters={
    ...     "kind": 1.0, "road_class": 3.0, "V": 30 * MPH})], [])
    >>> system_name(s, "C", "mmr")
    'quarter car (C) + mmr on an ISO 8608 class D road at 30 mph'
    >>> s.component("road").parameters["kind"] = 2.0
    >>> system_name(s, "C", "mmr")
    'quarter car (C) + mmr on a sine road at 30 mph'
    """
    road = system.component("road").parameters
    names = {v: k for k, v in KINDS.items()}
    road_text = "a road"
    try:
        kind = int(float(road.get("kind", KINDS["iso8608"])))
        k = int(float(road.get("road_class", 2)))
        if kind == KINDS["iso8608"] and 0 <= k < len(CLASSES):
            road_text = f"an ISO 8608 class {CLASSES[k]} road"
        elif kind in names and kind != KINDS["iso8608"]:
            road_text = f"a {names[kind]} road"
        speed = f" at {float(road['V']) / MPH:.3g} mph" if "V" in road else ""
    except (TypeError, ValueError):
        speed = ""  # a value the road unit will refuse, with its own message
    return f"quarter car ({vehicle_kind}) + {absorber} on {road_text}{speed}"


def apply_parameters(system, overrides):
    """Set ``{"component.variable": value}`` start values on a system (in place).

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        The system to change.
    overrides : dict
        ``"component.variable"`` -> value (a float, or a string for a String
        parameter).

    Returns
    -------
    shockfmu.ssp.model.System
        ``system`` itself.

    Raises
    ------
    ParameterError
        For a name without a component part or an unknown component.
    """
    names = {c.name for c in system.components}
    problems = []
    for key, value in overrides.items():
        comp, sep, var = key.partition(".")
        if not sep or not var:
            problems.append(f"--param {key}={value}: expected component.variable=value")
        elif comp not in names:
            problems.append(f"--param {key}={value}: no component {comp!r} "
                            f"(components: {', '.join(sorted(names))})")
        else:
            system.component(comp).parameters[var] = value
    if problems:
        raise ParameterError("; ".join(problems))
    return system
