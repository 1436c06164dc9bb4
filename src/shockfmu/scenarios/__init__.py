"""The scenarios layer: the only part of the package that names a vehicle, an absorber or a road.

* :mod:`~shockfmu.scenarios.builtin` -- the built-in quarter-car scenario
  (:func:`default_system`) and the FMUs it is made of;
* :mod:`~shockfmu.scenarios.systems` -- the shipped system files in ``ssp/``:
  written from data, found from a checkout or an installed package;
* :mod:`~shockfmu.scenarios.vehicles` -- what the summaries need of the
  shipped vehicles (static tire loads);
* :mod:`~shockfmu.scenarios.cosim_cli` -- ``shockfmu cosim``.

The bench rig (:mod:`shockfmu.bench`), ``shockfmu reproduce``
(:mod:`shockfmu.reproduce`, :mod:`shockfmu.validation`) and the sweeps
(:mod:`shockfmu.sweep`) belong to this layer too. Below it, the master
(:mod:`shockfmu.cosim`) and the SSP format (:mod:`shockfmu.ssp`) know none
of them; ``tests/test_layers.py`` holds the layer table and checks it.
"""

from shockfmu.scenarios.builtin import default_system
from shockfmu.scenarios.vehicles import static_tire_load

__all__ = ["default_system", "static_tire_load"]
