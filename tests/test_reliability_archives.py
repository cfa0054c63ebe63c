"""Untrusted archives: SSP and FMU zips, SSD/SSV/modelDescription XML (issue 9, item 2).

Extends tests/test_ssp_package.py (traversal, absolute paths, symlinks and
duplicates in the SSP, DOCTYPE/XXE in the SSD, missing resource, unknown
connector or component, connector type mismatch). Every case here: one
FtlmError naming the problem, the extraction folder removed, nothing written
outside it (``tempfile.tempdir`` points at a folder of the test, which must be
empty afterwards, and the test's folder holds only what the test wrote).
"""
from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

import ssp.package as package
from ftlm_io.errors import FtlmError
from ftlm_cosim.master import Simulation
from ssp.package import SSPPackage, read_ssv, safe_extract
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

LAUGHS = (b'<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
          + b"".join(b'<!ENTITY lol%d "%s">' % (i, (b"&lol%d;" % (i - 1) if i > 1 else b"&lol;") * 10)
                     for i in range(1, 10))
          + b"]><lolz>&lol9;</lolz>")


def _zip(path: Path, entries, compression=zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression) as zf:
        for info, data in entries:
            zf.writestr(info, data)
    return path


def _files_outside(tmp_path: Path, allowed: set[str]) -> list[Path]:
    return [p for p in tmp_path.rglob("*") if p.is_file() and p.name not in allowed
            and not p.is_relative_to(tmp_path / "tmp")]


def _fmu_with(fmu: Path, out: Path, extra=(), replace=None, drop=()) -> Path:
    """A copy of an FMU zip with extra members, some replaced (name -> bytes), some dropped."""
    with zipfile.ZipFile(fmu) as zf:
        members = [(i.filename, zf.read(i.filename)) for i in zf.infolist() if i.filename not in drop]
    members = [(n, (replace or {}).get(n, d)) for n, d in members]
    return _zip(out, members + list(extra), zipfile.ZIP_DEFLATED)


# -- zip bombs and limits ------------------------------------------------------------------
def test_compression_ratio_bomb_rejected(tmp_path, sandbox):
    bomb = _zip(tmp_path / "bomb.ssp", [("SystemStructure.ssd", b"<x/>"), ("resources/zeros.bin", bytes(8 << 20))],
                zipfile.ZIP_DEFLATED)
    with pytest.raises(FtlmError, match=r"resources/zeros.bin.*compression ratio \d+:1 exceeds 200:1"):
        SSPPackage(bomb)
    assert _files_outside(tmp_path, {"bomb.ssp"}) == []


def test_member_over_the_size_limit_rejected(tmp_path, sandbox, monkeypatch):
    monkeypatch.setattr(package, "MAX_MEMBER_BYTES", 1000)
    p = _zip(tmp_path / "big.ssp", [("SystemStructure.ssd", b"<x/>"), ("resources/big.bin", b"x" * 2000)])
    with pytest.raises(FtlmError, match=r"'resources/big.bin': unpacked size 2000 bytes exceeds the limit of 1000"):
        SSPPackage(p)


def test_total_size_over_the_limit_rejected(tmp_path):
    p = _zip(tmp_path / "many.ssp", [(f"resources/{i}.bin", b"x" * 600) for i in range(3)])
    with pytest.raises(FtlmError, match="unpacked size exceeds 1000 bytes"):
        safe_extract(p, tmp_path / "out", max_bytes=1000)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_too_many_members_rejected(tmp_path, sandbox, monkeypatch):
    monkeypatch.setattr(package, "MAX_MEMBERS", 5)
    p = _zip(tmp_path / "many.ssp", [("SystemStructure.ssd", b"<x/>")] + [(f"r/{i}", b"") for i in range(9)])
    with pytest.raises(FtlmError, match=r"too many members \(10 > 5\)"):
        SSPPackage(p)


# -- damaged zips --------------------------------------------------------------------------
def test_not_a_zip_rejected(tmp_path, sandbox):
    p = tmp_path / "noise.ssp"
    p.write_bytes(b"PK\x03\x04 this is not really a zip" * 10)
    with pytest.raises(FtlmError, match="not a valid zip file"):
        SSPPackage(p)


def test_corrupt_member_data_rejected(tmp_path, sandbox):
    p = _zip(tmp_path / "c.ssp", [("SystemStructure.ssd", b"<x/>"),
                                  ("resources/data.bin", bytes(range(256)) * 400)], zipfile.ZIP_DEFLATED)
    raw = bytearray(p.read_bytes())
    middle = raw.find(b"resources/data.bin") + 200          # inside the deflated data
    raw[middle:middle + 64] = bytes(64)
    p.write_bytes(bytes(raw))
    with pytest.raises(FtlmError, match="corrupt or unsupported zip member"):
        SSPPackage(p)


def test_encrypted_member_rejected(tmp_path, sandbox):
    p = _zip(tmp_path / "e.ssp", [("SystemStructure.ssd", b"<x/>")])
    raw = bytearray(p.read_bytes())                          # set the "encrypted" flag bit
    for signature, offset in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
        raw[raw.find(signature) + offset] |= 0x1
    p.write_bytes(bytes(raw))
    with pytest.raises(FtlmError, match="corrupt or unsupported zip member.*encrypted"):
        SSPPackage(p)


# -- XML -----------------------------------------------------------------------------------
@pytest.mark.parametrize("ssd, message", [
    (b"<ssd:SystemStructureDescription", "not well-formed XML"),
    (b"\xff\xfe\x00garbage", "not well-formed XML"),
    (b"", "not well-formed XML"),
    (LAUGHS, "DOCTYPE declarations are not allowed"),
    (b'<?xml version="1.0"?><!DOCTYPE x SYSTEM "http://example.invalid/x.dtd"><x/>', "DOCTYPE"),
    (b"<x/>", "schema violation"),
])
def test_malformed_or_hostile_ssd(tmp_path, sandbox, ssd, message):
    with pytest.raises(FtlmError, match=f"SystemStructure.ssd: .*{message}"):
        SSPPackage(_zip(tmp_path / "x.ssp", [("SystemStructure.ssd", ssd)]))


def test_billion_laughs_in_a_bound_ssv(tmp_path, sandbox, test_fmus):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    p = make_ssp(tmp_path / "b.ssp", chain_ssd(system_binding=binding),
                 chain_files(test_fmus, **{"resources/p.ssv": LAUGHS}))
    with pytest.raises(FtlmError, match=r"resources/p.ssv: DOCTYPE declarations are not allowed"):
        SSPPackage(p)


def test_billion_laughs_in_a_standalone_ssv(tmp_path):
    p = tmp_path / "laughs.ssv"
    p.write_bytes(LAUGHS)
    with pytest.raises(FtlmError, match="laughs.ssv: DOCTYPE declarations are not allowed"):
        read_ssv(p)


def test_bad_values_in_ssv(tmp_path):
    p = tmp_path / "v.ssv"
    p.write_bytes(ssv("v", {"gain.k": 1.0}).replace(b'value="1.0"', b'value="fast"'))
    with pytest.raises(FtlmError, match="v.ssv: line 1: schema violation .*'fast' is not a valid value"):
        read_ssv(p)


# -- FMUs inside the SSP -------------------------------------------------------------------
@pytest.mark.parametrize("case, message", [
    ("traversal", r"component gain: Gain.fmu: member '../../evil.txt': path traversal rejected"),
    ("absolute", r"component gain: Gain.fmu: member '/evil.txt': absolute"),
    ("symlink", r"component gain: Gain.fmu: member 'resources/link': symbolic links"),
    ("bomb", r"component gain: Gain.fmu: member 'resources/zeros.bin': compression ratio"),
    ("entities", r"component gain: Gain.fmu:modelDescription.xml: DOCTYPE declarations are not allowed"),
    ("no_description", r"component gain: Gain.fmu: no modelDescription.xml"),
    ("not_zip", r"component gain: Gain.fmu is not a valid FMU \(zip\) file"),
])
def test_hostile_fmu_inside_the_ssp(tmp_path, sandbox, test_fmus, case, message):
    gain = test_fmus["Gain"]
    out = tmp_path / "Gain.fmu"
    link = zipfile.ZipInfo("resources/link")
    link.external_attr = 0o120777 << 16
    if case == "traversal":
        _fmu_with(gain, out, extra=[(zipfile.ZipInfo("../../evil.txt"), b"x")])
    elif case == "absolute":
        _fmu_with(gain, out, extra=[(zipfile.ZipInfo("/evil.txt"), b"x")])
    elif case == "symlink":
        _fmu_with(gain, out, extra=[(link, b"/etc/passwd")])
    elif case == "bomb":
        _fmu_with(gain, out, extra=[("resources/zeros.bin", bytes(8 << 20))])
    elif case == "entities":
        _fmu_with(gain, out, replace={"modelDescription.xml": LAUGHS})
    elif case == "no_description":
        _fmu_with(gain, out, drop=("modelDescription.xml",))
    else:
        out.write_bytes(b"not a zip")
    p = make_ssp(tmp_path / "h.ssp", chain_ssd(), chain_files(test_fmus, **{"resources/Gain.fmu": out}))
    with pytest.raises(FtlmError, match=message):
        SSPPackage(p)
    assert _files_outside(tmp_path, {"h.ssp", "Gain.fmu"}) == []
    assert not (tmp_path.parent / "evil.txt").exists() and not Path("/evil.txt").exists()


@pytest.mark.parametrize("source, message", [
    ("file:///etc/passwd", "missing resource|outside|absolute"),
    ("http://example.invalid/Gain.fmu", "only relative URIs"),
    ("../Gain.fmu", "points outside the package"),
    ("/etc/passwd", "absolute path"),
])
def test_component_source_outside_the_package(tmp_path, sandbox, test_fmus, source, message):
    p = make_ssp(tmp_path / "s.ssp", chain_ssd(gain_source=source), chain_files(test_fmus))
    (tmp_path / "Gain.fmu").write_bytes(test_fmus["Gain"].read_bytes())   # bait next to the package
    with pytest.raises(FtlmError, match=message):
        SSPPackage(p)


def test_component_name_cannot_steer_the_fmu_extraction_folder(tmp_path, sandbox, test_fmus):
    """The master extracts each FMU under the package folder; a component named '../../x'
    must not put it elsewhere (it used to: .fmus/<name>)."""
    ssd = chain_ssd().replace('name="gain"', 'name="../../escaped"').replace(
        'Element="gain"', 'Element="../../escaped"')
    p = make_ssp(tmp_path / "n.ssp", ssd, chain_files(test_fmus))
    with Simulation(p) as sim:
        r = sim.run(stop_time=0.05, step_size=0.01)
        assert r.rows == 6
        inside = sim.package.root
        assert all(d.resolve().is_relative_to(inside.resolve()) for d in (inside / ".fmus").iterdir())
    assert not (sandbox / "escaped").exists() and not (tmp_path / "escaped").exists()


# -- connections and types -----------------------------------------------------------------
@pytest.mark.parametrize("extra, message", [
    ('<ssd:Connection startElement="gain" startConnector="u" endElement="integ" endConnector="x"/>',
     r"gain.u -> integ.x: must go from an output to an input"),
    ('<ssd:Connection startElement="ramp" startConnector="y" endElement="integ" endConnector="u"/>',
     r"input integ.u is driven by two connections"),
    ('<ssd:Connection startConnector="nowhere" endElement="integ" endConnector="u"/>',
     r"system has no connector 'nowhere'"),
])
def test_bad_connections(tmp_path, sandbox, test_fmus, extra, message):
    p = make_ssp(tmp_path / "c.ssp", chain_ssd(extra_connections=extra), chain_files(test_fmus))
    with pytest.raises(FtlmError, match=message):
        SSPPackage(p)


def test_connection_type_mismatch(tmp_path, sandbox, test_fmus):
    # declare gain.u as Integer in the SSD: the FMU says Real -> mismatch named with the connector
    ssd = chain_ssd().replace('<ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>\n'
                              '          <ssd:Connector name="y"', '<ssd:Connector name="u" kind="input"><ssc:Integer/>'
                              '</ssd:Connector>\n          <ssd:Connector name="y"', 1)
    p = make_ssp(tmp_path / "t.ssp", ssd, chain_files(test_fmus))
    with pytest.raises(FtlmError, match=r"connector u: type mismatch: SSD says Integer, FMU says Real"):
        SSPPackage(p)


def test_binding_to_an_unknown_variable_and_a_missing_ssv(tmp_path, sandbox, test_fmus):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    p = make_ssp(tmp_path / "u.ssp", chain_ssd(system_binding=binding),
                 chain_files(test_fmus, **{"resources/p.ssv": ssv("p", {"gain.nope": 1.0})}))
    with pytest.raises(FtlmError, match="component gain has no variable 'nope'"):
        SSPPackage(p)
    p = make_ssp(tmp_path / "m.ssp", chain_ssd(system_binding=binding), chain_files(test_fmus))
    with pytest.raises(FtlmError, match="missing resource 'resources/p.ssv'"):
        SSPPackage(p)


def test_extraction_folders_removed_after_success_and_after_a_failed_run(tmp_path, sandbox, test_fmus):
    p = make_ssp(tmp_path / "ok.ssp", chain_ssd(), chain_files(test_fmus))
    with Simulation(p) as sim:
        assert any(sandbox.iterdir())                          # extracted while open
        sim.run(stop_time=0.05, step_size=0.01, overrides={"integ.fail_at": 1e300})
        with pytest.raises(FtlmError, match="component integ: fmi2DoStep returned discard"):
            sim.run(stop_time=0.05, step_size=0.01, overrides={"integ.fail_at": 0.02})
    assert list(sandbox.iterdir()) == []
