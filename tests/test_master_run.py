import zipfile
import numpy as np
import pytest
from fmpy.util import read_csv

import ftlm_cosim.result_writers as result_writers
from ftlm_io.errors import FtlmError
from ftlm_cosim.master import Simulation, parse_override, simulate
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401


def chain(tmp_path, fmus, **kw):
    sys_binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0, "ramp.b": 0.0, "gain.k": 2.0})})
    return make_ssp(tmp_path / "chain.ssp", chain_ssd(system_binding=sys_binding, **kw), files)


def test_gauss_seidel_order(tmp_path, test_fmus):
    # SSD lists integ, gain, ramp; the integrator (no feedthrough) and the ramp come before the gain
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        order = sim._order
        assert order.index("ramp") < order.index("gain")
        c = sim._by_name["integ"]
        assert (c.n1, c.n2) == (0, 1)      # its input is set after the gain is evaluated
        g = sim._by_name["gain"]
        assert (g.n1, g.n2) == (1, 0)      # feedthrough input set before its output is read
        r = sim.run(stop_time=0.1, step_size=0.01)
    # gain.y at t is k * ramp.y at the same t (no one-step delay)
    assert np.allclose(r.data[:, r.columns.index("gain.y")], 2.0)
    assert r.data[-1, r.columns.index("integ.x")] == pytest.approx(0.2)


def test_algebraic_loop_detected(tmp_path, test_fmus):
    ssd = chain_ssd().replace(
        '<ssd:Connection startElement="ramp" startConnector="y" endElement="gain" endConnector="u"/>',
        '<ssd:Connection startElement="gain" startConnector="y" endElement="gain2" endConnector="u"/>'
        '<ssd:Connection startElement="gain2" startConnector="y" endElement="gain" endConnector="u"/>').replace(
        '<ssd:Component name="ramp" source="resources/Ramp.fmu">',
        '<ssd:Component name="gain2" source="resources/Gain.fmu"><ssd:Connectors>'
        '<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>'
        '<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>'
        '<ssd:Component name="ramp" source="resources/Ramp.fmu">')
    p = make_ssp(tmp_path / "loop.ssp", ssd, chain_files(test_fmus))
    with pytest.raises(FtlmError, match=r"algebraic loop.*gain\.y -> gain2\.u -> gain2\.y -> gain\.u -> gain\.y"):
        Simulation(p)


def test_loop_broken_by_integrator_is_fine(tmp_path, test_fmus):
    # feedback through the integrator (no feedthrough): x' = k x  -> geometric growth
    # x [m.s] into u [m]: different quantities, connected on purpose without unit conversion
    ssd = chain_ssd(extra_connections="").replace(
        '<ssd:Connection startElement="ramp" startConnector="y" endElement="gain" endConnector="u"/>',
        '<ssd:Connection startElement="integ" startConnector="x" endElement="gain" endConnector="u" '
        'suppressUnitConversion="true"/>')
    p = make_ssp(tmp_path / "fb.ssp", ssd, chain_files(test_fmus))
    r = simulate(p, stop_time=1.0, step_size=0.1, overrides={"gain.k": "-1", "integ.x0": "1"}, progress=False)
    assert r.data[-1, r.columns.index("integ.x")] == pytest.approx(0.9 ** 10, rel=1e-12)


def test_reuse_with_reset_is_deterministic(tmp_path, test_fmus):
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        a = sim.run(stop_time=0.2, step_size=0.01).data
        b = sim.run(stop_time=0.2, step_size=0.01, overrides={"gain.k": 4.0}).data
        c = sim.run(stop_time=0.2, step_size=0.01).data
    assert np.array_equal(a, c)
    assert not np.array_equal(a, b)


def test_interrupted_run_leaves_readable_partial_csv(tmp_path, test_fmus, monkeypatch):
    # an interrupt arrives between blocks of rows (the compiled loop returns after each block)
    original = result_writers.CsvWriter.advance

    def advance(self, n):
        original(self, n)
        if self.rows == 1500:
            raise KeyboardInterrupt

    monkeypatch.setattr(result_writers.CsvWriter, "advance", advance)
    out = tmp_path / "res.csv"
    out.write_text("previous result\n")
    with pytest.raises(KeyboardInterrupt), Simulation(chain(tmp_path, test_fmus)) as sim:
        sim.run(stop_time=3.0, step_size=0.001, output=out, flush_rows=500)
    assert out.read_text() == "previous result\n"          # the old final file is untouched
    partial = tmp_path / "res.ftlm-partial.csv"
    data = read_csv(partial)
    assert len(data) == 1500 and data["time"][-1] == pytest.approx(1.499)
    assert list(data.dtype.names)[:1] == ["time"]


def test_failing_fmu_mid_run(tmp_path, test_fmus):
    out = tmp_path / "fail.csv"
    with pytest.raises(FtlmError, match=r"component integ: fmi2DoStep returned (discard|error) at t = 0\.3\d* s.*partial"):
        simulate(chain(tmp_path, test_fmus), stop_time=1.0, step_size=0.01, output=out,
                 overrides={"integ.fail_at": 0.305}, progress=False)
    assert not out.exists()
    data = read_csv(tmp_path / "fail.ftlm-partial.csv")
    assert data["time"][-1] == pytest.approx(0.30)
    assert data["integ.x"][-1] == pytest.approx(0.60)


def test_successful_csv_is_fmpy_readable_and_atomic(tmp_path, test_fmus):
    out = tmp_path / "ok.csv"
    r = simulate(chain(tmp_path, test_fmus), stop_time=0.05, step_size=0.01, output=out,
                 signals=["integ.x", "gain.y"], progress=False)
    assert r.output == out and not (tmp_path / "ok.ftlm-partial.csv").exists()
    assert out.read_text().splitlines()[0] == '"time","integ.x","gain.y"'
    data = read_csv(out)
    assert np.allclose(data["time"], np.arange(6) * 0.01)
    assert data["integ.x"][-1] == pytest.approx(0.1)


@pytest.mark.parametrize("kwargs, message", [
    ({"overrides": {"gain.nope": 1}}, "component gain has no variable 'nope'"),
    ({"overrides": {"ghost.k": 1}}, "not 'component.variable'"),
    ({"overrides": {"gain.k": "abc"}}, "not a valid Real"),
    ({"step_size": -1.0}, "step size must be a positive"),
    ({"step_size": float("nan")}, "step size nan must be a finite number"),
    ({"stop_time": -1.0}, "stop time"),
    ({"parameter_set": "nope"}, "parameter set 'nope'"),
    ({"signals": ["gain.zzz"]}, "--signals"),
])
def test_bad_run_arguments(tmp_path, test_fmus, kwargs, message):
    with pytest.raises(FtlmError, match=message):
        simulate(chain(tmp_path, test_fmus), progress=False, **kwargs)


def test_parse_override():
    assert parse_override("controller.K11_1=40") == ("controller.K11_1", "40")
    for bad in ("K11_1=3", "controller.K11_1", "controller.K11_1=", ".x=1"):
        with pytest.raises(FtlmError):
            parse_override(bad)


@pytest.mark.parametrize("system", ["FTLM.ssp", "FTLM_native.ssp", "FTLM_fmi3.ssp"])
def test_fmus_extracted_with_only_what_they_run_on(built_products, system):
    """Each FMU's folder holds its modelDescription.xml, this platform's binaries and its
    resources, nothing else: no sources, documentation or other platforms' libraries to write
    and remove on every opening (the pythonfmu FMUs also carry a win64 library)."""
    from fmpy import platform, platform_tuple

    with Simulation(built_products[system.removesuffix(".ssp")]) as sim:
        for c in sim._comps:
            folder = platform_tuple if c.fmi_version == 3 else platform
            top = {p.name for p in c.unzipdir.iterdir()}
            assert top <= {"modelDescription.xml", "binaries", "resources"}, (c.name, top)
            assert [p.name for p in (c.unzipdir / "binaries").iterdir()] == [folder]
            with zipfile.ZipFile(c.spec.fmu_path) as z:
                wanted = {n for n in z.namelist() if not n.endswith("/") and (
                    n == "modelDescription.xml" or n.startswith((f"binaries/{folder}/", "resources/")))}
                assert len(wanted) < len([n for n in z.namelist() if not n.endswith("/")])   # something was left out
            got = {p.relative_to(c.unzipdir).as_posix() for p in c.unzipdir.rglob("*") if p.is_file()}
            assert got == wanted
        assert sim.run(stop_time=0.01).rows == 11
