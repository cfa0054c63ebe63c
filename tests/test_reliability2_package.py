"""Reliability II, item 2 and the package probes of item 4 (issue 16; docs/reliability.md).

Every name read from a package that becomes a filesystem path stays inside the
extraction folder (component sources were checked already: test_reliability_archives.py);
this adds the FMU's modelIdentifier (the library the master loads), binding
sources, an aggregate extraction limit across components and an FMI 3.0 FMU.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from ftlm.cli import main
from ftlm_io.errors import FtlmError
from ssp.package import MAX_EXTRACTED_BYTES, SSPPackage
from ssp_fixtures import NSDECL, chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401


def rewrite_fmu(src: Path, dst: Path, edit) -> Path:
    """A copy of FMU ``src`` whose modelDescription.xml text went through ``edit``."""
    with zipfile.ZipFile(src) as zf:
        members = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    members["modelDescription.xml"] = edit(members["modelDescription.xml"].decode()).encode()
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return dst


def one_error_line(capsys, code) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("ftlm: error: ") and "Traceback" not in err, err
    return lines[0]


def _with_identifier(identifier):
    return lambda md: re.sub(r'modelIdentifier="[^"]*"', f'modelIdentifier="{identifier}"', md)


@pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("cc") is None, reason="needs Linux and cc")
def test_model_identifier_cannot_load_a_library_outside_the_fmu(tmp_path, sandbox, test_fmus, capsys):
    """modelIdentifier ``../../../../tmp/x`` made the master dlopen a library outside the
    package, whose constructor ran. A bait library with a constructor that leaves a
    marker file is put where the traversal points: refused at open, never loaded."""
    bait_dir = tmp_path / "bait"
    bait_dir.mkdir()
    marker = tmp_path / "constructor-ran"
    (bait_dir / "x.c").write_text(
        '#include <stdio.h>\n__attribute__((constructor)) static void ran(void) '
        f'{{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n')
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(bait_dir / "x.so"), str(bait_dir / "x.c")], check=True)
    traversal = "../" * 40 + str(bait_dir / "x").lstrip("/")   # resolves to bait/x(.so) from any depth
    fmu = rewrite_fmu(test_fmus["Gain"], tmp_path / "Gain.fmu", _with_identifier(traversal))
    ssp = make_ssp(tmp_path / "evil.ssp", chain_ssd(), chain_files(test_fmus, **{"resources/Gain.fmu": fmu}))
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert "component gain" in line and "modelIdentifier" in line and "not a C identifier" in line
    assert not marker.exists() and not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("identifier, message", [
    ("a/b", "not a C identifier"),
    ("/abs/lib", "not a C identifier"),
    ("", "not a C identifier"),
    ("Other", "has no binaries/linux64/Other.so"),
])
def test_model_identifier_must_name_a_library_inside_the_fmu(tmp_path, sandbox, test_fmus, identifier, message):
    fmu = rewrite_fmu(test_fmus["Gain"], tmp_path / "Gain.fmu", _with_identifier(identifier))
    ssp = make_ssp(tmp_path / "c.ssp", chain_ssd(), chain_files(test_fmus, **{"resources/Gain.fmu": fmu}))
    with pytest.raises(FtlmError, match=re.escape(message)):
        SSPPackage(ssp)


@pytest.mark.parametrize("source, message", [
    ("../outside.ssv", "points outside the package"),
    ("resources/../../outside.ssv", "points outside the package"),
    ("/etc/passwd", "absolute path"),
    ("file:///etc/passwd", "absolute path"),
    ("http://example.com/p.ssv", "only relative URIs"),
])
def test_binding_sources_stay_inside_the_package(tmp_path, sandbox, test_fmus, source, message):
    """A ParameterBinding's source (an .ssv reference) resolves inside the extraction folder
    only; a bait .ssv next to the package is never read."""
    (tmp_path / "outside.ssv").write_bytes(ssv("bait", {"gain.k": 99.0}))
    binding = f'<ssd:ParameterBindings><ssd:ParameterBinding source="{source}"/></ssd:ParameterBindings>'
    ssp = make_ssp(tmp_path / "b.ssp", chain_ssd(system_binding=binding), chain_files(test_fmus))
    with pytest.raises(FtlmError, match=re.escape(message)):
        SSPPackage(ssp)


def test_aggregate_extraction_limit_across_components(tmp_path, sandbox, test_fmus, capsys):
    """An SSP of 1,500 components (one FMU of about 0.75 MB each) used to extract 1.2 GB:
    refused when opened, before any FMU is extracted; the limit is for the whole package."""
    gain = test_fmus["Gain"]
    with zipfile.ZipFile(gain) as zf:
        per_copy = sum(i.file_size for i in zf.infolist())
    count = max(1500, MAX_EXTRACTED_BYTES // per_copy + 10)      # 1,500 of our FMUs is 1.2 GB
    assert count * per_copy > MAX_EXTRACTED_BYTES > 100 * per_copy   # refused here; a normal SSP fits
    components = "".join(
        f'<ssd:Component name="g{i}" source="resources/Gain.fmu"><ssd:Connectors>'
        '<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>'
        '<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>'
        '</ssd:Connectors></ssd:Component>' for i in range(count))
    ssd = (f'<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription {NSDECL} name="many" '
           f'version="1.0"><ssd:System name="root"><ssd:Elements>{components}</ssd:Elements></ssd:System>'
           '</ssd:SystemStructureDescription>')
    ssp = make_ssp(tmp_path / "many.ssp", ssd, {"resources/Gain.fmu": gain})
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert f"its {count} components would unpack more than {MAX_EXTRACTED_BYTES} bytes in all" in line
    assert not (tmp_path / "r.csv").exists()


FMI3_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Gain" instantiationToken="{12345678-1234-1234-1234-123456789012}">
  <CoSimulation modelIdentifier="Gain"/>
  <ModelVariables>
    <Float64 name="u" valueReference="0" causality="input" start="0"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="tunable" start="1"/>
    <Float64 name="y" valueReference="2" causality="output"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/></ModelStructure>
</fmiModelDescription>
"""


@pytest.mark.parametrize("version, expected", [
    # FMI 3.0 is read now (issue 18): this one's binary is the FMI 2.0 FMU's, in FMI 2.0's folder
    ("3.0", "the FMU has no binaries/x86_64-linux/Gain.so (modelIdentifier 'Gain', platform x86_64-linux)"),
    ("4.0", "is not an FMI 2.0 or 3.0 FMU (fmiVersion '4.0'"),
])
def test_fmi3_or_unknown_fmu_inside_an_ssp_is_one_line(tmp_path, sandbox, test_fmus, capsys, version, expected):
    """Used to end in a bare KeyError 'ScalarVariable' (fmpy reading an FMI 3.0 description)."""
    fmu = rewrite_fmu(test_fmus["Gain"], tmp_path / "Gain.fmu",
                      lambda md: FMI3_MD.replace('fmiVersion="3.0"', f'fmiVersion="{version}"'))
    ssp = make_ssp(tmp_path / "c.ssp", chain_ssd(), chain_files(test_fmus, **{"resources/Gain.fmu": fmu}))
    line = one_error_line(capsys, main(["info", str(ssp)]))
    assert "component gain" in line and expected in line
