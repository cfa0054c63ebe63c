"""Shared helpers for the ssp/master/cli tests: tiny pythonfmu FMUs and SSP builders.

Import from tests (``from ssp_fixtures import ...``); the session fixture
``test_fmus`` is re-exported by each test module with ``from ssp_fixtures import test_fmus``.
"""

from __future__ import annotations

import shutil
import textwrap
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from session_cache import shared_paths

# pythonfmu 0.7.0 writes into freed memory at process exit; whether the process then aborts
# ("corrupted double-linked list") depends on the heap's layout (fmu_src/pythonfmu_exit_guard.py).
# Our FMUs ship the guard; these test FMUs do too, so that a test's verdict does not depend
# on how the host's heap happened to be laid out (a helper thread, a longer path).
GUARD_MODULE = Path(__file__).resolve().parents[1] / "fmu_src" / "pythonfmu_exit_guard.py"
EXIT_GUARD = ("try:  # inside the FMU: shipped in resources/\n"
              "    from pythonfmu_exit_guard import guard_pythonfmu_exit\n"
              "except ImportError:  # imported by pythonfmu's builder\n"
              "    from fmu_src.pythonfmu_exit_guard import guard_pythonfmu_exit\n"
              "guard_pythonfmu_exit()\n")

SOURCES = {
    # y = a + b t  (no inputs); output updated at the end of each step
    "Ramp": """
        from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
        class Ramp(Fmi2Slave):
            def __init__(self, **kw):
                super().__init__(**kw)
                self.a = 0.0; self.b = 1.0; self.y = 0.0
                self.register_variable(Real("a", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("b", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("y", causality=Fmi2Causality.output))
            def exit_initialization_mode(self):
                self.y = self.a
            def do_step(self, t, h):
                self.y = self.a + self.b * (t + h)
                return True
    """,
    # y = k u  (direct feedthrough, computed on get)
    "Gain": """
        from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
        class Gain(Fmi2Slave):
            def __init__(self, **kw):
                super().__init__(**kw)
                self.k = 1.0; self.u = 0.0
                self.register_variable(Real("u", causality=Fmi2Causality.input))
                self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("y", causality=Fmi2Causality.output, getter=lambda: self.k * self.u))
            def do_step(self, t, h):
                return True
    """,
    # x' = u (forward Euler), x(0) = x0, fails when a step would pass fail_at
    "Integrator": """
        from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
        class Integrator(Fmi2Slave):
            def __init__(self, **kw):
                super().__init__(**kw)
                self.u = 0.0; self.x = 0.0; self.x0 = 0.0; self.fail_at = 1e300
                self.register_variable(Real("u", causality=Fmi2Causality.input))
                self.register_variable(Real("x0", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("fail_at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("x", causality=Fmi2Causality.output))
            def exit_initialization_mode(self):
                self.x = self.x0
            def do_step(self, t, h):
                if t + h > self.fail_at + 1e-12:
                    return False
                self.x += self.u * h
                return True
    """,
}

# per FMU: output -> dependencies ("" = none, "u" = on input u), units per variable
PATCHES = {
    "Ramp": ({"y": ""}, {"y": "m", "a": "m", "b": "m/s"}),
    "Gain": ({"y": "u"}, {"u": "m", "y": "m"}),
    "Integrator": ({"x": ""}, {"u": "m", "x": "m.s", "x0": "m.s"}),
}
_UNIT_DEFS = {"m": {"m": "1"}, "m/s": {"m": "1", "s": "-1"}, "m.s": {"m": "1", "s": "1"}}


def patch_model_description(fmu: Path, dependencies: dict[str, str], units: dict[str, str]) -> None:
    """Declare output dependencies (pythonfmu writes none) and units in an FMU, in place."""
    with zipfile.ZipFile(fmu) as zf:
        members = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    root = etree.fromstring(members["modelDescription.xml"])
    variables = root.findall("ModelVariables/ScalarVariable")
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
    for v in variables:
        if v.get("name") in units:
            v.find("Real").set("unit", units[v.get("name")])
    used = sorted(set(units.values()))
    if used:
        ud = etree.Element("UnitDefinitions")
        for u in used:
            e = etree.SubElement(ud, "Unit", name=u)
            etree.SubElement(e, "BaseUnit", **_UNIT_DEFS.get(u, {}))
        root.find("CoSimulation").addnext(ud)
    for unk in root.findall("ModelStructure/Outputs/Unknown"):
        name = variables[int(unk.get("index")) - 1].get("name")
        if name in dependencies:
            deps = dependencies[name]
            unk.set("dependencies", " ".join(str(index[d]) for d in deps.split()))
            if deps:
                unk.set("dependenciesKind", " ".join("dependent" for _ in deps.split()))
    members["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    tmp.replace(fmu)


def build_test_fmus(folder: Path) -> dict[str, Path]:
    """Build the SOURCES FMUs into ``folder`` (with units and dependencies declared): name -> path."""
    from pythonfmu.builder import FmuBuilder

    src, out = folder / "fmu_src", folder / "fmus"
    src.mkdir()
    out.mkdir()
    fmus = {}
    for name, code in SOURCES.items():
        script = src / f"{name}.py"
        script.write_text(EXIT_GUARD + textwrap.dedent(code))
        path = Path(FmuBuilder.build_FMU(script, dest=out, project_files=[GUARD_MODULE]))
        deps, units = PATCHES[name]
        patch_model_description(path, deps, units)
        fmus[name] = path
    return fmus


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory) -> dict[str, Path]:
    """The SOURCES FMUs, built once per session for every xdist worker (tests only read them)."""
    return shared_paths(tmp_path_factory, "test_fmus", build_test_fmus)


NSDECL = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
          'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')


def make_ssp(path: Path, ssd: str, files: dict[str, Path | bytes]) -> Path:
    """Zip an SSD text plus resources (name in zip -> file path or bytes)."""
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for name, data in files.items():
            zf.writestr(name, data if isinstance(data, bytes) else Path(data).read_bytes())
    return path


def chain_ssd(transformation: str = "", component_binding: str = "", system_binding: str = "",
              extra_connections: str = "", gain_source: str = "resources/Gain.fmu", stop: str = "1.0",
              annotations: str = "") -> str:
    """ramp.y -> gain.u ; gain.y -> integ.u : an SSD in a hand-written 'other tool' style."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {NSDECL} name="chain" version="1.0">
  <ssd:System name="root">
    {system_binding}
    <ssd:Elements>
      <ssd:Component name="integ" source="resources/Integrator.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m.s"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="gain" source="{gain_source}">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="k" kind="parameter"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        {component_binding}
      </ssd:Component>
      <ssd:Component name="ramp" source="resources/Ramp.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="gain" startConnector="y" endElement="integ" endConnector="u">{transformation}</ssd:Connection>
      <ssd:Connection startElement="ramp" startConnector="y" endElement="gain" endConnector="u"/>
      {extra_connections}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}">{annotations}</ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def chain_files(fmus, **extra):
    files = {"resources/Integrator.fmu": fmus["Integrator"], "resources/Gain.fmu": fmus["Gain"],
             "resources/Ramp.fmu": fmus["Ramp"]}
    files.update(extra)
    return files


def ssv(name: str, values: dict[str, float]) -> bytes:
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in values.items())
    return (f'<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet {NSDECL} version="1.0" name="{name}">'
            f"<ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>").encode()


# -- fault-injection FMUs (tests/test_reliability_*.py): built on demand, not by test_fmus ----------
FAULT_SOURCES = {
    # y = t. From t >= at on, mode 1 calls os._exit(3), mode 2 sends SIGKILL to its own process,
    # mode 3 hangs (sleeps), mode 0 is harmless. Kills the *host* process: run it in a worker.
    "Crasher": """
        import os, signal, time
        from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
        class Crasher(Fmi2Slave):
            def __init__(self, **kw):
                super().__init__(**kw)
                self.mode = 0.0; self.at = 0.0; self.y = 0.0
                self.register_variable(Real("mode", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("y", causality=Fmi2Causality.output))
            def do_step(self, t, h):
                if self.mode and t >= self.at:
                    if self.mode == 1:
                        os._exit(3)
                    if self.mode == 2:
                        os.kill(os.getpid(), signal.SIGKILL)
                    if self.mode == 3:
                        time.sleep(3600)
                self.y = t + h
                return True
    """,
    # y = t. Sleeps ``seconds`` in its first doStep of every run (t = 0): a slow run that is
    # otherwise fine (the timeout clock of a run queued behind it must start when it starts).
    "Sleeper": """
        import time
        from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
        class Sleeper(Fmi2Slave):
            def __init__(self, **kw):
                super().__init__(**kw)
                self.seconds = 0.0; self.y = 0.0
                self.register_variable(Real("seconds", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
                self.register_variable(Real("y", causality=Fmi2Causality.output))
            def do_step(self, t, h):
                if self.seconds and t < 0.5 * h:
                    time.sleep(self.seconds)
                self.y = t + h
                return True
    """,
}


def build_fault_fmu(name: str, out_dir: Path) -> Path:
    """Build one FAULT_SOURCES FMU into ``out_dir`` (with units and dependencies declared)."""
    from pythonfmu.builder import FmuBuilder

    out_dir = Path(out_dir)
    script = out_dir / "src" / f"{name}.py"
    script.parent.mkdir(parents=True, exist_ok=True)
    script.write_text(textwrap.dedent(FAULT_SOURCES[name]))
    path = Path(FmuBuilder.build_FMU(script, dest=out_dir))
    patch_model_description(path, {"y": ""}, {"y": "m"})
    return path


def add_component(ssp: Path, out: Path, name: str, fmu: Path, connectors: str) -> Path:
    """A copy of ``ssp`` with one more, unconnected component ``name`` (``connectors``: SSD XML)."""
    with zipfile.ZipFile(ssp) as zf:
        members = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    ssd = members["SystemStructure.ssd"].decode()
    element = (f'<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" '
               f'source="resources/{fmu.name}"><ssd:Connectors>{connectors}</ssd:Connectors></ssd:Component>')
    ssd = ssd.replace("<ssd:Elements>", "<ssd:Elements>" + element, 1)
    members["SystemStructure.ssd"] = ssd.encode()
    members[f"resources/{fmu.name}"] = Path(fmu).read_bytes()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        for member, data in members.items():
            zf.writestr(member, data)
    return out
