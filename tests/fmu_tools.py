"""Open an FMU through fmpy with its log messages captured (test helper)."""
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from ftlm_cosim import fmu_log


class _Opened:
    """What OpenedFMU and OpenedFMU3 share: the description, the variables and value
    references by name, the captured log, initialize/set/get by name and close."""

    # per FMI version: variable type -> (the slave's setter's name, conversion); the real getter's name
    SETTERS: dict = {}
    REAL_GETTER = ""

    def __init__(self, path, unzip_dir=None):
        self.description = read_model_description(path)
        self.unzip_dir = unzip_dir or extract(path)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []

    def _slave(self, slave_class, instance_name):
        return slave_class(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                           modelIdentifier=self.description.coSimulation.modelIdentifier,
                           instanceName=instance_name)

    def enter_initialization(self, start_time=0.0):
        raise NotImplementedError

    def initialize(self, start_values=None, start_time=0.0):
        self.enter_initialization(start_time)
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def kind(self, name):
        return self.variables[name].type

    def set(self, name, value):
        setter, convert = self.SETTERS.get(self.kind(name), ("setBoolean", bool))
        getattr(self.slave, setter)([self.vr[name]], [convert(value)])

    def get(self, *names):
        return getattr(self.slave, self.REAL_GETTER)([self.vr[n] for n in names])

    def log_text(self):
        return "\n".join(message for _, message in self.messages)

    def close(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()


def _same(value):
    return value


class OpenedFMU(_Opened):
    """An instantiated FMU2Slave, its value references by name and its log."""

    SETTERS = {"Real": ("setReal", _same), "Integer": ("setInteger", int)}
    REAL_GETTER = "getReal"

    def __init__(self, path, instance_name="instance", unzip_dir=None):
        super().__init__(path, unzip_dir)
        self._callbacks, self._log_key = fmu_log.callbacks(self._log)
        self.slave = self._slave(FMU2Slave, instance_name)
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)

    def _log(self, status, message):
        self.messages.append((status, message))

    def enter_initialization(self, start_time=0.0):
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()

    def close(self):
        super().close()
        fmu_log.release(self._log_key)


def assert_parameter_refused(path, name, value, message, step_size=None):
    """An FMI 2.0 FMU given parameter ``name`` = ``value`` in initialization mode refuses it:
    fmi2ExitInitializationMode returns fmi2Error and the log has ``message``; with ``step_size``
    the instance then also refuses to step."""
    fmu = OpenedFMU(str(path))
    try:
        fmu.enter_initialization()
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


class OpenedFMU3(_Opened):
    """An instantiated FMU3Slave with the interface of OpenedFMU (set, get, initialize, log)."""

    SETTERS = {"Float64": ("setFloat64", _same), "Int32": ("setInt32", int)}
    REAL_GETTER = "getFloat64"

    def __init__(self, path, instance_name="instance", unzip_dir=None):
        from fmpy.fmi3 import FMU3Slave

        super().__init__(path, unzip_dir)
        self.slave = self._slave(FMU3Slave, instance_name)
        self.slave.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, environment, status, category, message):
        self.messages.append((status, message.decode("utf-8", "replace")))

    def enter_initialization(self, start_time=0.0):
        self.slave.enterInitializationMode(startTime=start_time)
