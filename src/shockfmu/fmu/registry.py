"""The FMUs that ``shockfmu build`` makes: FMU name -> unit class.

Each entry maps the *FMU name* to the unit class as ``"module:Class"``. The
FMU name must equal the unit's ``NAME``; it fixes every name derived from it:

============================  ====================================================
file                          ``fmus/<name>.fmu``               (``fmus/rack_pinion.fmu``)
model identifier              ``Shockfmu`` + CamelCase name     (``ShockfmuRackPinion``)
slave module in the FMU       ``<name>_<hash8>.py``              (``rack_pinion_1f0c9a2e.py``)
bundled runtime package       ``shockfmu_rt_<hash8>``
============================  ====================================================

``hash8`` is a content hash of the bundled sources and the unit (see
:mod:`shockfmu.fmu.build`), so two builds from different sources never share
Python modules inside one process.

Units live in ``shockfmu.physics`` (absorbers) or in the top-level
``quarter_car`` package (vehicle and road units); both follow the protocol of
:mod:`shockfmu.physics.unit`. To export a new unit, add one line below.
"""

#: FMU name -> ``"module:Class"`` of the unit it wraps.
UNITS = {
    # --- absorbers (src/shockfmu/physics) -------------------------------------
    "viscous": "shockfmu.physics.viscous:ViscousAbsorber",
    "rack_pinion": "shockfmu.physics.rack_pinion:RackPinionAbsorber",
    "mmr": "shockfmu.physics.mmr:MMRAbsorber",
    "ball_screw_mmr": "shockfmu.physics.mmr:BallScrewMMRAbsorber",
    # --- bench rig, electrical loads and controllers (src/shockfmu/physics) ----
    "bench_rig": "shockfmu.physics.rig:BenchRig",
    "load_constant": "shockfmu.physics.loads:ConstantLoad",
    "load_asymmetric": "shockfmu.physics.loads:AsymmetricLoad",
    "skyhook": "shockfmu.physics.loads:SkyhookController",
    # --- vehicle and road (quarter_car/) --------------------------------------
    "quarter_car": "quarter_car.quarter_car:QuarterCar",
    "full_car": "quarter_car.full_car:FullCar",
    "road_profile": "quarter_car.road:RoadProfile",
}


def model_identifier(name):
    """Model identifier of the FMU called ``name``: ``"rack_pinion"`` -> ``"ShockfmuRackPinion"``.

    Parameters
    ----------
    name : str
        FMU name (``snake_case``).

    Returns
    -------
    str
        The identifier (CamelCase after ``Shockfmu``).

    Examples
    --------
    >>> model_identifier("ball_screw_mmr")
    'ShockfmuBallScrewMmr'
    """
    return "Shockfmu" + "".join(part[:1].upper() + part[1:] for part in name.split("_") if part)
