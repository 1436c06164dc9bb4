"""A raw FMI 2.0 co-simulation instance for status tests: every call returns its status.

fmpy's ``FMU2Slave`` methods raise on a status worse than Warning; the
tests here need the status itself and the messages the unit logged.
"""

import ctypes

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from shockfmu.fmu.callbacks import logging_callbacks

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


class Raw:
    """One instance of the FMU at ``path`` (extracted into ``unzipdir``)."""

    def __init__(self, path, unzipdir, name="unit"):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        d = extract(str(path), unzipdir=str(unzipdir))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=d,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.log = []
        self._cb = logging_callbacks(lambda st, cat, text: self.log.append((st, text)))
        self.fmu.instantiate(callbacks=self._cb, loggingOn=True)
        self.dll, self.c = self.fmu.dll, self.fmu.component

    def call(self, name, *args):
        return getattr(self.dll, name)(self.c, *args)

    def set(self, **values):
        vr = (ctypes.c_uint * len(values))(*[self.vr[k] for k in values])
        val = (ctypes.c_double * len(values))(*values.values())
        return self.call("fmi2SetReal", vr, len(values), val)

    def get(self, *names):
        vr = (ctypes.c_uint * len(names))(*[self.vr[k] for k in names])
        val = (ctypes.c_double * len(names))()
        st = self.call("fmi2GetReal", vr, len(names), val)
        return st, list(val)

    def init(self, t0=0.0, **params):
        sts = [self.call("fmi2SetupExperiment", 0, 0.0, t0, 0, 0.0)]
        if params:
            sts.append(self.set(**params))
        sts.append(self.call("fmi2EnterInitializationMode"))
        sts.append(self.call("fmi2ExitInitializationMode"))
        return max(sts)

    def step(self, t, h):
        return self.call("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(h), 1)

    def messages(self, worst=ERROR):
        """Messages logged with status ``worst`` or worse."""
        return [text for st, text in self.log if st >= worst]

    def free(self):
        self.call("fmi2Terminate")
        self.call("fmi2FreeInstance")
        self.fmu.freeLibrary()
