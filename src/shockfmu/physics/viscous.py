"""Passive viscous (hydraulic) absorber: the reference every regenerative one is compared with.

``F = c_rebound v`` in rebound (``v > 0``), ``F = c_jounce v`` in jounce
(``v < 0``), plus the housing terms of :mod:`shockfmu.physics.absorber`.

Default ``c = 5000 N s/m`` both ways: thesis Table 1.1 estimates the power of
four absorbers as ``4 c v_rms^2``; e.g. 0.090 m/s RMS and 162.0 W give
``c = 162.0 / (4 * 0.090^2) = 5000 N s/m``.
"""

from shockfmu.physics.absorber import AbsorberBase, housing_parameters
from shockfmu.physics.ports import absorber_inputs
from shockfmu.physics.unit import Var


class ViscousAbsorber(AbsorberBase):
    """Linear viscous damper with separate jounce and rebound coefficients."""

    NAME = "viscous"
    DESCRIPTION = "Passive viscous (hydraulic) shock absorber with jounce/rebound coefficients"
    PARAMETERS = (
        Var("c_rebound", "N.s/m", "Damping coefficient in rebound (v > 0)", 5000.0, min=0.0),
        Var("c_jounce", "N.s/m", "Damping coefficient in jounce (v < 0)", 5000.0, min=0.0),
    ) + housing_parameters(x_max=0.25)
    INPUTS = absorber_inputs(R_load_start=10.0)

    def _trans_force(self, v, R):
        c = self.p["c_rebound"] if v > 0.0 else self.p["c_jounce"]
        return c * v, 0.0, 0.0, 0.0

    def _trans_step(self, h, v, R):
        c = self.p["c_rebound"] if v > 0.0 else self.p["c_jounce"]
        J = c * v * h
        return J, 0.0, J * v, None
