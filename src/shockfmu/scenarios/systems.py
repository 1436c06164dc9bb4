"""The system files shipped in ``ssp/``: written from data, found from anywhere.

Run ``python -m shockfmu.scenarios.systems`` (or call :func:`write_scenarios`)
to regenerate them. Every file references its FMUs as ``../fmus/<name>.fmu``
(what ``shockfmu build`` makes) and declares only the connectors it
connects, with their units (the port contract: ``x`` m, ``v`` m/s, ``F`` N,
``R_load`` ohm).

============================  =================================================
file                          system
============================  =================================================
``bench_ch2.ssd`` (+ .ssv)    rack-pinion absorber, Table 2.1 parameters, on the
                              bench rig: sine 0.25 Hz, +-50 mm, R_load 1 ohm
``bench_ch4_30ohm.ssd``       MMR absorber on the rig: 3 Hz, +-5 mm, 30 ohm in
                              total (R_load 23.4 ohm + 6.6 ohm internal)
``bench_ch4_100ohm.ssd``      as above, 100 ohm in total (R_load 93.4 ohm)
``quarter_car_<variant>.ssd``  road -> quarter car <-> absorber, one per variant
``full_car_mmr.ssd``          full car with four MMR absorbers and four roads
``quarter_car_semiactive.ssd``  quarter car, MMR absorber, skyhook setting R_load
============================  =================================================

In the vehicle systems the absorber's ``R_load`` input is not connected and
keeps the FMU's start value (the variant's design load); the semi-active
system drives it from the controller.

Everything that names a unit or a port is data at the top of this module, so
a renamed unit or port is a one-line change.

Where the files are found
-------------------------
The top-level ``ssp/`` folder of the checkout is where they are edited. A
wheel carries a copy as package data (``shockfmu/scenarios/shipped/``, put
there by the build, see ``setup.py``). :func:`shipped_dir` gives a folder
whose files run: the checkout's ``ssp/`` beside ``fmus/``; for an installed
package, copies in ``<FMU folder>/systems/`` whose FMU sources point at the
FMU folder (:func:`shockfmu.fmu.build.default_fmu_dir`, a user cache folder).
:func:`find_system` lets ``shockfmu cosim quarter_car_mmr`` name one from
any folder.
"""

import os
import re
from pathlib import Path

from quarter_car.full_car import PRESETS as FULL_CAR_PRESETS
from shockfmu.physics.registry import VEHICLE_PARAMETERS
from shockfmu.ssp.model import Component, Connection, Connector, System
from shockfmu.ssp.ssv import write_ssv
from shockfmu.ssp.write import write_ssd

__all__ = ["PACKAGE_DATA", "default_dest", "find_system", "prebuild_fmus", "scenario_fmus",
           "scenario_systems", "shipped_dir", "shipped_systems", "source_dir", "write_scenarios"]

#: Where a wheel carries the shipped files (copied there from ``ssp/`` by the build).
PACKAGE_DATA = Path(__file__).resolve().parent / "shipped"
#: What of ``ssp/`` is shipped (``glob`` patterns relative to it).
SHIPPED_PATTERNS = ("*.ssd", "*.ssv", "sweeps/*.toml")

#: FMU name of each role (``fmus/<name>.fmu``).
FMU = {
    "rig": "bench_rig",
    "load": "load_constant",
    "vehicle": "quarter_car",
    "road": "road_profile",
    "full_car": "full_car",
    "controller": "skyhook",
}
ABSORBERS = ("rack_pinion", "mmr", "ball_screw_mmr", "viscous")
#: The absorber of the full-car and semi-active systems.
SEMIACTIVE_ABSORBER = "mmr"
CORNERS = ("fl", "fr", "rl", "rr")
#: Wheelbase of the full car [m]: ``a + b`` of its ``suv_suburban`` preset (130 in).
WHEELBASE = FULL_CAR_PRESETS["suv_suburban"]["a"] + FULL_CAR_PRESETS["suv_suburban"]["b"]

_ABSORBER_PORTS = {"x": ("input", "m"), "v": ("input", "m/s"), "R_load": ("input", "ohm"),
                   "F": ("output", "N")}

#: FMU name -> port -> (kind, unit): what the connectors declare.
PORTS = {
    **{a: _ABSORBER_PORTS for a in ABSORBERS},
    "bench_rig": {"x": ("output", "m"), "v": ("output", "m/s")},
    "load_constant": {"R_load": ("output", "ohm")},
    "quarter_car": {"z_r": ("input", "m"), "dz_r": ("input", "m/s"), "F": ("input", "N"),
                    "x": ("output", "m"), "v": ("output", "m/s"), "dz_s": ("output", "m/s")},
    "road_profile": {"z_r": ("output", "m"), "dz_r": ("output", "m/s")},
    "skyhook": {"dz_s": ("input", "m/s"), "v": ("input", "m/s"), "R_load": ("output", "ohm")},
    "full_car": {
        **{f"F_{c}": ("input", "N") for c in CORNERS},
        **{f"z_r_{c}": ("input", "m") for c in CORNERS},
        **{f"dz_r_{c}": ("input", "m/s") for c in CORNERS},
        **{f"x_{c}": ("output", "m") for c in CORNERS},
        **{f"v_{c}": ("output", "m/s") for c in CORNERS},
    },
}

#: Bench tests: file stem -> absorber, rig parameters, load R [ohm], cycles.
BENCH = {
    "bench_ch2": ("rack_pinion", {"waveform": 0.0, "frequency": 0.25, "amplitude": 0.05},
                  1.0, 3),
    "bench_ch4_30ohm": ("mmr", {"waveform": 0.0, "frequency": 3.0, "amplitude": 0.005},
                        30.0 - 6.6, 3),
    "bench_ch4_100ohm": ("mmr", {"waveform": 0.0, "frequency": 3.0, "amplitude": 0.005},
                         100.0 - 6.6, 3),
}
#: Bench tests whose absorber parameters come from an ``.ssv`` of the same stem.
BENCH_SSV = {"bench_ch2": ("bench_ch2", "shockfmu.physics.rack_pinion:RackPinionAbsorber")}

BENCH_STEP = 1e-3  # [s]
#: Declared step of the vehicle systems by absorber [s]: converged for a fixed-step Jacobi
#: host (libcosim, ecos: zero-order hold, no feed-through re-reads) as well as for
#: Gauss-Seidel. Measured over 2 s on the quarter cars (harvested power, RMS absorber
#: velocity, Wk-weighted acceleration, Jacobi against Gauss-Seidel): the rectifiers, whose
#: flywheel side couples back through the clutch, differ by up to 4.3 % (MMR v_rms) at
#: 0.1 ms and 2.3 % (ball screw power) at 50 us, by 0.7 % or less at 25 us; rack-pinion
#: and viscous cars are within 0.4 % at 0.1 ms. At the 1 ms shipped before, the MMR car
#: harvested 19 % less in Jacobi than in Gauss-Seidel.
VEHICLE_STEP = {"rack_pinion": 1e-4, "viscous": 1e-4, "mmr": 2.5e-5, "ball_screw_mmr": 2.5e-5}
VEHICLE_STOP = 10.0  # [s]
#: What every shipped file says about the step and algorithm its numbers are for.
DESCRIPTION = ("Fixed communication step {step:g} s (osp:FixedStepAlgorithm), zero-order hold. "
               "Converged for Gauss-Seidel (shockfmu cosim's default) and for Jacobi without "
               "feed-through re-reads (libcosim, ecos, shockfmu cosim --algorithm jacobi "
               "--no-feedthrough): the README's conformance table was computed at this step "
               "with these algorithms. Every parameter set is named after the system "
               "(ecos: --parameterSet NAME).")


class _Builder:
    """Components and connections of one system; connectors declared as they are connected."""

    def __init__(self, name, fmu_dir, step, stop):
        self.fmu_dir = Path(fmu_dir)
        self.system = System(name=name, step_size=step, stop_time=stop,
                             description=DESCRIPTION.format(step=step))
        self.kinds = {}

    def add(self, inst, fmu, parameters=None, sources=()):
        comp = Component(name=inst, source=str(self.fmu_dir / f"{fmu}.fmu"),
                         parameters=dict(parameters or {}),
                         parameter_sources=[str(s) for s in sources])
        self.system.components.append(comp)
        self.kinds[inst] = fmu
        return comp

    def _declare(self, inst, port):
        comp = self.system.component(inst)
        if not any(c.name == port for c in comp.connectors):
            kind, unit = PORTS[self.kinds[inst]][port]
            comp.connectors.append(Connector(name=port, kind=kind, type="Real", unit=unit))

    def connect(self, start, end, factor=1.0, offset=0.0):
        (a, pa), (b, pb) = start.split("."), end.split(".")
        self._declare(a, pa)
        self._declare(b, pb)
        self.system.connections.append(Connection(a, pa, b, pb, factor, offset))


def _unit_class(spec):
    import importlib

    module, cls = spec.split(":")
    return getattr(importlib.import_module(module), cls)


def _bench(stem, dest, fmu_dir):
    absorber, rig, R, cycles = BENCH[stem]
    f = rig["frequency"]
    b = _Builder(stem, fmu_dir, BENCH_STEP, cycles / f)
    b.add("rig", FMU["rig"], rig)
    sources, params = (), {}
    if stem in BENCH_SSV:
        set_name, spec = BENCH_SSV[stem]
        cls = _unit_class(spec)
        values = {p.name: (float(p.start), p.unit) for p in cls.PARAMETERS}
        ssv = Path(dest) / f"{stem}.ssv"
        write_ssv(ssv, set_name, values)
        sources, params = (ssv,), {k: v for k, (v, _) in values.items()}
    b.add("absorber", absorber, params, sources)
    b.add("load", FMU["load"], {"R": float(R)})
    b.connect("rig.x", "absorber.x")
    b.connect("rig.v", "absorber.v")
    b.connect("load.R_load", "absorber.R_load")
    return b.system


def _quarter_car(stem, absorber, fmu_dir, semiactive=False):
    b = _Builder(stem, fmu_dir, VEHICLE_STEP[absorber], VEHICLE_STOP)
    b.add("road", FMU["road"])
    b.add("vehicle", FMU["vehicle"])
    b.add("absorber", absorber, VEHICLE_PARAMETERS.get(absorber))
    b.connect("road.z_r", "vehicle.z_r")
    b.connect("road.dz_r", "vehicle.dz_r")
    b.connect("vehicle.x", "absorber.x")
    b.connect("vehicle.v", "absorber.v")
    b.connect("absorber.F", "vehicle.F")
    if semiactive:
        b.add("controller", FMU["controller"])
        b.connect("vehicle.dz_s", "controller.dz_s")
        b.connect("vehicle.v", "controller.v")
        b.connect("controller.R_load", "absorber.R_load")
    return b.system


def _full_car(stem, absorber, fmu_dir):
    b = _Builder(stem, fmu_dir, VEHICLE_STEP[absorber], VEHICLE_STOP)
    b.add("car", FMU["full_car"])
    for c in CORNERS:
        # one random track per side; a rear wheel runs the front wheel's track later
        seed = 1.0 if c.endswith("l") else 2.0
        x_offset = 0.0 if c.startswith("f") else -WHEELBASE
        b.add(f"road_{c}", FMU["road"], {"seed": seed, "x_offset": x_offset})
        b.add(f"absorber_{c}", absorber, VEHICLE_PARAMETERS.get(absorber))
    for c in CORNERS:
        b.connect(f"road_{c}.z_r", f"car.z_r_{c}")
        b.connect(f"road_{c}.dz_r", f"car.dz_r_{c}")
        b.connect(f"car.x_{c}", f"absorber_{c}.x")
        b.connect(f"car.v_{c}", f"absorber_{c}.v")
        b.connect(f"absorber_{c}.F", f"car.F_{c}")
    return b.system


def scenario_systems(dest, fmu_dir=None):
    """File stem -> :class:`System` of every shipped scenario (writes the ``.ssv`` files).

    Parameters
    ----------
    dest : path-like
        The folder the files go to (created; ``.ssv`` files are written there now).
    fmu_dir : path-like, optional
        Folder of the FMUs (default ``dest/../fmus``).

    Returns
    -------
    dict
        File stem -> :class:`~shockfmu.ssp.model.System`.
    """
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else dest.parent / "fmus"
    out = {stem: _bench(stem, dest, fmu_dir) for stem in BENCH}
    for a in ABSORBERS:
        out[f"quarter_car_{a}"] = _quarter_car(f"quarter_car_{a}", a, fmu_dir)
    out["full_car_mmr"] = _full_car("full_car_mmr", "mmr", fmu_dir)
    out["quarter_car_semiactive"] = _quarter_car("quarter_car_semiactive", SEMIACTIVE_ABSORBER,
                                                 fmu_dir, semiactive=True)
    return out


def scenario_fmus(system):
    """Names of the FMUs a scenario system uses.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        A system of :func:`scenario_systems`.

    Returns
    -------
    list of str
        The FMU file stems, sorted.
    """
    return sorted({Path(c.source).stem for c in system.components})


def _checkout_ssp():
    """``ssp/`` of the source checkout this package runs from, or ``None`` when installed."""
    from shockfmu.fmu.build import repo_root

    root = repo_root()
    return root / "ssp" if root is not None and (root / "ssp").is_dir() else None


def default_dest():
    """Where :func:`write_scenarios` writes by default: ``ssp/`` of the checkout.

    Returns
    -------
    pathlib.Path
        ``ssp/`` beside ``src/`` (for an installed package, which has no
        checkout, ``ssp/`` in the current folder).
    """
    return _checkout_ssp() or Path.cwd() / "ssp"


def source_dir():
    """The folder the shipped files are read from.

    Returns
    -------
    pathlib.Path
        The checkout's ``ssp/`` when the package runs from one, else the
        package data :data:`PACKAGE_DATA`.
    """
    return _checkout_ssp() or PACKAGE_DATA


def _shipped_files(folder):
    return sorted(p for pattern in SHIPPED_PATTERNS for p in Path(folder).glob(pattern))


def shipped_dir():
    """A folder holding the shipped files, ready to run (FMU sources resolvable).

    From a checkout, its ``ssp/`` (whose ``../fmus/`` is the FMU folder).
    Installed, the package data copied to ``<FMU folder>/systems/`` with each
    ``source="../fmus/<name>.fmu"`` pointing at the FMU folder instead; a copy
    is rewritten only when it differs, so a second call writes nothing.

    Returns
    -------
    pathlib.Path
        The folder (``*.ssd``, ``*.ssv`` and ``sweeps/*.toml``).
    """
    checkout = _checkout_ssp()
    if checkout is not None:
        return checkout
    from shockfmu.fmu.build import default_fmu_dir

    fmu_dir = Path(default_fmu_dir())
    dest = fmu_dir / "systems"
    to_fmus = Path(os.path.relpath(fmu_dir, dest)).as_posix()
    for src in _shipped_files(PACKAGE_DATA):
        rel = src.relative_to(PACKAGE_DATA)
        text = src.read_text(encoding="utf-8")
        if src.suffix == ".ssd":
            text = re.sub(r'(\bsource=")\.\./fmus/', rf"\g<1>{to_fmus}/", text)
        out = dest / rel
        if out.is_file() and out.read_text(encoding="utf-8") == text:
            continue
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out)
    return dest


def shipped_systems():
    """The shipped system descriptions, ready to run.

    Returns
    -------
    dict
        File stem (``"quarter_car_mmr"``) -> path of its ``.ssd`` in
        :func:`shipped_dir`.
    """
    return {p.stem: p for p in sorted(shipped_dir().glob("*.ssd"))}


def find_system(name):
    """The file a ``shockfmu cosim SYSTEM`` argument means.

    Parameters
    ----------
    name : str or path-like
        A path; or, when no such file exists, the name of a shipped system:
        its stem (``"quarter_car_mmr"``), its file name, or ``ssp/<file>``
        as the README writes it.

    Returns
    -------
    pathlib.Path
        ``name`` itself when it exists or names no shipped system (the
        reader then reports what is wrong with it), else the shipped file.

    Examples
    --------
    >>> find_system("no_such_system.ssd")
    PosixPath('no_such_system.ssd')
    """
    path = Path(name)
    if path.exists() or path.suffix.lower() not in ("", ".ssd") \
            or path.parent.name not in ("", "ssp"):
        return path
    if path.stem not in {p.stem for p in _shipped_files(source_dir()) if p.suffix == ".ssd"}:
        return path
    return shipped_systems()[path.stem]


def prebuild_fmus(path):
    """Build the project's FMUs an SSD names in the default FMU folder, before it is read.

    A shipped system refers to ``../fmus/<name>.fmu``; when that FMU is not
    built yet (or stale) it is built here, so that reading the file does not
    stop at "FMU file not found". Only names of this project's units in the
    default FMU folder are built; any other source is left to the reader.

    Parameters
    ----------
    path : path-like
        The system description (``.ssd``); a file that cannot be read is
        left to the reader to report.
    """
    from quarter_car.c_build import MODEL_IDENTIFIER, ensure_c_quarter_car
    from shockfmu.fmu import registry
    from shockfmu.fmu.build import default_fmu_dir, ensure_built

    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return  # the reader reports it
    fmu_dir = Path(default_fmu_dir()).resolve()
    names = set()
    for uri in re.findall(r"""\bsource\s*=\s*["']([^"']+\.fmu)["']""", text):
        p = (Path(path).parent / uri).resolve()
        if p.parent == fmu_dir and (p.stem in registry.UNITS or p.stem == MODEL_IDENTIFIER):
            names.add(p.stem)
    if MODEL_IDENTIFIER in names:
        names.discard(MODEL_IDENTIFIER)
        ensure_c_quarter_car(fmu_dir)
    if names:
        ensure_built(sorted(names))


def write_scenarios(dest=None, fmu_dir=None):
    """Write every shipped system file.

    Parameters
    ----------
    dest : path-like, optional
        Output folder (created if needed); default :func:`default_dest`.
    fmu_dir : path-like, optional
        Folder of the FMUs the files reference (default ``dest/../fmus``,
        so the files say ``../fmus/<name>.fmu``).

    Returns
    -------
    list of Path
        The files written (``.ssv`` first).
    """
    dest = Path(dest) if dest is not None else default_dest()
    systems = scenario_systems(dest, fmu_dir)
    written = sorted(dest / f"{stem}.ssv" for stem in BENCH_SSV)
    for stem, system in systems.items():
        path = dest / f"{stem}.ssd"
        write_ssd(system, path)
        written.append(path)
    return written


if __name__ == "__main__":
    for p in write_scenarios():
        print(p)
