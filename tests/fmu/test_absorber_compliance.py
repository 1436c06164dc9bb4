"""Absorber-specific refusals through FMI: bad inputs and designs the thesis rules out.

The generic compliance of every unit (validation, units, dependencies, state,
isolation) is in ``test_fmu_compliance.py``.
"""

import math
import shutil

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2Error, fmi2OK

from shockfmu.fmu.build import ensure_built
from shockfmu.fmu.callbacks import logging_callbacks

ABSORBERS = ["rack_pinion", "mmr", "ball_screw_mmr", "viscous"]


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(ABSORBERS)


class Instance:
    """An fmpy slave with its log, freed by close()."""

    def __init__(self, path, name="inst", params=None):
        import fmpy

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = fmpy.extract(str(path))
        self.log = []

        cb = logging_callbacks(lambda status, category, message: self.log.append((status, message)))
        self._cb = cb  # keep the ctypes callbacks alive
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=cb)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in (params or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        try:
            self.fmu.exitInitializationMode()
            self.init_status = fmi2OK
        except FMICallException as exc:
            self.init_status = exc.status

    def set(self, **vals):
        self.fmu.setReal([self.vr[k] for k in vals], list(vals.values()))

    def get(self, *names):
        return self.fmu.getReal([self.vr[k] for k in names])

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.dir, ignore_errors=True)


@pytest.mark.parametrize("var, value", [("R_load", -2.0), ("R_load", 0.0), ("v", float("nan")),
                                        ("R_jounce", -1.0)],
                         ids=["negative_R", "zero_R", "nan_v", "negative_R_jounce"])
def test_bad_input_is_refused_and_names_variable(var, value, fmus):
    # Outside the declared range (R_load > 0, R_jounce >= 0) or not finite: refused at
    # fmi2SetReal, logged at Error with the variable and the value; the input keeps its
    # value, and the next step is refused until the input is set again.
    inst = Instance(fmus["rack_pinion"])
    try:
        with pytest.raises(FMICallException) as err:
            inst.set(**{var: value})
        assert err.value.status == fmi2Error
        shown = "nan" if math.isnan(value) else f"{value:g}"
        assert inst.get(var) == [{"v": 0.0, "R_load": 1.0, "R_jounce": 0.0}[var]]  # starts
        assert any(var in m and shown in m and "refused" in m and st == fmi2Error
                   for st, m in inst.log), inst.log
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, 1e-3)
        assert err.value.status == fmi2Discard
    finally:
        inst.close()


@pytest.mark.parametrize("params, text", [({"mu_t": 0.2}, "dead zone"),
                                           ({"R_internal": -1.0}, "R_internal = -1"),
                                           ({"eta_gear": float("nan")}, "eta_gear = nan")],
                         ids=["dead_zone", "negative_resistance", "nan_parameter"])
def test_bad_parameter_refused_with_message(params, text, fmus):
    # The design of ch. 5.2.1 with the sliding friction 0.2 locks (tan(theta) = 0.073).
    inst = Instance(fmus["ball_screw_mmr"], params=params)
    try:
        assert inst.init_status == fmi2Error  # refused where the core is built
        assert any(text in m for _, m in inst.log), inst.log
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, 1e-3)
        assert err.value.status in (fmi2Discard, fmi2Error)
    finally:
        inst.close()
    # Outside the dead zone it runs and harvests.
    ok = Instance(fmus["ball_screw_mmr"])
    try:
        for k in range(20):
            ok.set(v=0.05)
            ok.fmu.doStep(k * 1e-3, 1e-3)
        assert ok.get("E_harvested")[0] > 0
    finally:
        ok.close()
