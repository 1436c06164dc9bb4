"""The force port against the energy each absorber FMU books, through fmpy.

The table of the issue that found the motion rectifiers' port carrying 7-13 %
more power than they took in: each FMU is driven by a sine displacement (``x``,
``v`` set, zero-order hold) at a small communication step and ``sum(F v_held h)``
is compared with the FMU's own ``E_mech`` at the end. ``F`` is read after each
``fmi2DoStep`` (the value at ``t + h``), as a host recording outputs does.

Tolerance: 1e-4, the issue's acceptance. Read after the step, ``F`` is the force
at ``t + h`` and the sum is the rectangle rule of the booked work: measured
8e-6 relative at 1e-5 s for the rectifiers, first order in the step (the exact
identity, for ``F`` read after setting the inputs, is tested on the cores in
``tests/physics/test_energy_port.py``). Before the fix the rectifier rows gave
1.075, 1.129 and 1.077.
"""

import math
import shutil

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from shockfmu.fmu.build import ensure_built

# (FMU, parameters, frequency [Hz], amplitude [m], R_load [ohm], step [s], duration [s])
# The rows: 3 s at 1e-5 s for the rectifiers; the identity does not depend on
# the step, so the rows at 1e-5 s run 1 s, three cycles (the FMU's E_mech over that span is checked
# against the same identity, and the long rows add only run time).
TABLE = {
    "mmr-ideal-23.4": ("mmr", {}, 3.0, 0.005, 23.4, 1e-5, 1.0),
    "mmr-ideal-93.4": ("mmr", {}, 3.0, 0.005, 93.4, 1e-5, 1.0),
    "ball_screw_mmr-20": ("ball_screw_mmr", {}, 3.0, 0.005, 20.0, 1e-5, 1.0),
    "mmr-compliant": ("mmr", {"K_c": 5e6, "C_c": 2000.0}, 3.0, 0.005, 23.4, 1e-5, 0.6),
    "rack_pinion-1": ("rack_pinion", {}, 0.25, 0.05, 1.0, 1e-4, 4.0),
    "viscous": ("viscous", {}, 3.0, 0.005, 10.0, 1e-5, 0.6),
}


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(sorted({row[0] for row in TABLE.values()}))


def port_energy(path, params, f, X, R, h, T):
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    where = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=where,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="port")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for k, v in params.items():
            fmu.setReal([vr[k]], [v])
        fmu.setReal([vr["R_load"]], [R])
        fmu.exitInitializationMode()
        xv = [vr["x"], vr["v"]]
        out = [vr["F"]]
        w = 2.0 * math.pi * f
        W = 0.0
        for k in range(int(round(T / h))):
            t = k * h
            v = X * w * math.cos(w * t)
            fmu.setReal(xv, [X * math.sin(w * t), v])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            W += fmu.getReal(out)[0] * v * h
        E_mech = fmu.getReal([vr["E_mech"]])[0]
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(where, ignore_errors=True)
    return W, E_mech


@pytest.mark.parametrize("row", sorted(TABLE))
def test_force_port_carries_the_booked_energy(fmus, row):
    name, params, f, X, R, h, T = TABLE[row]
    W, E_mech = port_energy(fmus[name], params, f, X, R, h, T)
    assert E_mech > 0.0
    assert W / E_mech == pytest.approx(1.0, abs=1e-4)
