"""Open an FMU through fmpy with its log messages captured (test helper)."""
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from ftlm_cosim import fmu_log


class OpenedFMU:
    """An instantiated FMU2Slave, its value references by name and its log."""

    def __init__(self, path, instance_name="instance", unzip_dir=None):
        self.description = read_model_description(path)
        self.unzip_dir = unzip_dir or extract(path)
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []
        self._callbacks, self._log_key = fmu_log.callbacks(self._log)
        self.slave = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=self.unzip_dir,
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)

    def _log(self, status, message):
        self.messages.append((status, message))

    def initialize(self, start_values=None, start_time=0.0):
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def set(self, name, value):
        kind = self.kind(name)
        if kind == "Real":
            self.slave.setReal([self.vr[name]], [value])
        elif kind == "Integer":
            self.slave.setInteger([self.vr[name]], [int(value)])
        else:
            self.slave.setBoolean([self.vr[name]], [bool(value)])

    def kind(self, name):
        return next(v.type for v in self.description.modelVariables if v.name == name)

    def get(self, *names):
        return self.slave.getReal([self.vr[n] for n in names])

    def log_text(self):
        return "\n".join(message for _, message in self.messages)

    def close(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()
        fmu_log.release(self._log_key)



def assert_parameter_refused(path, name, value, message, step_size=None):
    """An FMI 2.0 FMU given parameter ``name`` = ``value`` in initialization mode refuses it:
    fmi2ExitInitializationMode returns fmi2Error and the log has ``message``; with ``step_size``
    the instance then also refuses to step."""
    fmu = OpenedFMU(str(path))
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.set(name, value)
        with pytest.raises(FMICallException) as raised:
            fmu.slave.exitInitializationMode()
        assert raised.value.status == 3   # fmi2Error
        assert message in fmu.log_text()
        if step_size is not None:
            with pytest.raises(FMICallException):
                fmu.slave.doStep(0.0, step_size)      # the instance refuses to step
    finally:
        fmu.close()

class OpenedFMU3:
    """An instantiated FMU3Slave with the interface of OpenedFMU (set, get, initialize, log)."""

    def __init__(self, path, instance_name="instance", unzip_dir=None):
        from fmpy.fmi3 import FMU3Slave

        self.description = read_model_description(path)
        self.unzip_dir = unzip_dir or extract(path)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []
        self.slave = FMU3Slave(
            guid=self.description.guid,
            unzipDirectory=self.unzip_dir,
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.slave.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, environment, status, category, message):
        self.messages.append((status, message.decode("utf-8", "replace")))

    def initialize(self, start_values=None, start_time=0.0):
        self.slave.enterInitializationMode(startTime=start_time)
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def kind(self, name):
        return self.variables[name].type

    def set(self, name, value):
        kind = self.kind(name)
        if kind == "Float64":
            self.slave.setFloat64([self.vr[name]], [value])
        elif kind == "Int32":
            self.slave.setInt32([self.vr[name]], [int(value)])
        else:
            self.slave.setBoolean([self.vr[name]], [bool(value)])

    def get(self, *names):
        return self.slave.getFloat64([self.vr[n] for n in names])

    def log_text(self):
        return "\n".join(message for _, message in self.messages)

    def close(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()
