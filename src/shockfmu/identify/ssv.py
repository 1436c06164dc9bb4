"""Write an identified model as an SSP 1.0 parameter set (``.ssv``).

Format (SSP 1.0, SystemStructureParameterValues)::

    <ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
                      version="1.0" name="...">
      <ssv:Parameters>
        <ssv:Parameter name="<component>.<param>">
          <ssv:Real value="..." unit="..."/>
        </ssv:Parameter>
      </ssv:Parameters>
    </ssv:ParameterSet>

The parameters are FMU parameters already (and the input start values
``R_load``, ``R_jounce``, ``R_rebound``): :mod:`shockfmu.identify.calibrate`
calibrates the FMU's own physics core, and the report writes every value
that differs from the FMU's defaults.
"""

import math

from shockfmu.identify.models import UNITS
from shockfmu.physics.registry import ABSORBERS
from shockfmu.ssp import ssv as ssp_ssv

#: unit of every FMU parameter and input (from the cores' declarations)
FMU_UNITS = {v.name: v.unit for cls in ABSORBERS.values()
             for v in cls.PARAMETERS + cls.INPUTS}

NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"

def write_ssv(path, parameters, component, name="identified"):
    """Write ``parameters`` as an SSP 1.0 ParameterSet for ``component`` (via :mod:`shockfmu.ssp.ssv`).

    Parameters
    ----------
    path : str
        Output file.
    parameters : dict
        Parameter name (without the component prefix) to value [SI]; non-finite
        values are left out.
    component : str
        Component (FMU instance) name; parameters are ``component.param``.
    name : str
        ``name`` attribute of the ParameterSet.

    Examples
    --------
    >>> import tempfile, os
    >>> folder = tempfile.TemporaryDirectory()
    >>> p = os.path.join(folder.name, "x.ssv")
    >>> write_ssv(p, {"k_v": 12.5}, "rack_pinion")
    >>> read_ssv(p)
    {'rack_pinion.k_v': (12.5, 'N.s/m')}
    >>> folder.cleanup()
    """
    values = {}
    for k in sorted(parameters):
        v = float(parameters[k])
        if math.isfinite(v):
            values[f"{component}.{k}"] = (v, FMU_UNITS.get(k, UNITS.get(k)))
    ssp_ssv.write_ssv(path, name, values)


def read_ssv(path):
    """Read back a parameter set.

    Parameters
    ----------
    path : str
        The ``.ssv`` file.

    Returns
    -------
    dict
        ``{name: (value, unit)}``.
    """
    return ssp_ssv.read_ssv(path, units=True)
