"""SSP 1.0 system files: read, write, validate.

* :func:`read_ssd`, :func:`read_ssp` -- SSD / SSP archive -> :class:`System`
  (paths, parameter bindings, units and transformations resolved);
* :func:`read_ssv`, :func:`write_ssv` -- parameter sets;
* :func:`write_ssd`, :func:`pack_ssp`, :func:`unpack_ssp` -- files that
  libcosim, fmpy and the shockfmu master all read;
* :func:`validate` -- every problem of a file, with file and line;

Every reading function raises :class:`~shockfmu.errors.SSPError` whose
``problems`` list each :class:`Problem` (file, line, message).
"""

from shockfmu.ssp._xml import Problem
from shockfmu.ssp.model import Component, Connection, Connector, System
from shockfmu.ssp.ssd import read_ssd, read_ssp
from shockfmu.ssp.ssv import read_ssv, write_ssv
from shockfmu.ssp.validate import validate
from shockfmu.ssp.write import pack_ssp, unpack_ssp, write_ssd

__all__ = [
    "Component", "Connection", "Connector", "Problem", "System",
    "pack_ssp", "read_ssd", "read_ssp", "read_ssv", "unpack_ssp", "validate",
    "write_ssd", "write_ssv",
]
