"""The SSPs' default binding is the FMUs' own start values, generated at build time.

An importer that ignores bindings (fmpy's simulate_ssp, Ecos without --parameterSet, CoFmuPy)
then runs the same loop as one that applies them (ours, libcosim, OMSimulator), and FTLM.ssp and
FTLM_PSF.ssp run the same reference. SystemStructure.ssd also carries every shipped set inline
per component after the default one, which is how Ecos selects a set by name.
"""
from __future__ import annotations

import zipfile

import pytest
from fmpy import read_model_description
from lxml import etree

from ftlm import parameter_sets, systems
from ssp.package import SSPPackage
from ssp.schema import NS

SSPS = ["FTLM", "FTLM_PSF", "FTLM_native", "FTLM_PSF_native",
        "FTLM_fmi3", "FTLM_PSF_fmi3", "FTLM_native_fmi3", "FTLM_PSF_native_fmi3"]


def _fmu_start_values(ssp, tmp_path) -> dict[tuple[str, str], str]:
    """(component, variable) -> the start literal in the packaged FMU's modelDescription.xml, read
    with fmpy (not with the writer's code)."""
    out = {}
    with SSPPackage(ssp) as pkg:
        sources = {name: c.source for name, c in pkg.components.items()}
    with zipfile.ZipFile(ssp) as zf:
        for comp, source in sources.items():
            fmu = tmp_path / f"{comp}.fmu"
            fmu.write_bytes(zf.read(source))
            for v in read_model_description(str(fmu), validate=False).modelVariables:
                if v.causality == "parameter":
                    out[(comp, v.name)] = v.start
    return out


def _literal_value(literal: str):
    if literal in ("true", "false"):
        return float(literal == "true")
    return float(literal)


@pytest.mark.parametrize("name", SSPS)
def test_the_default_binding_equals_the_start_values_of_each_fmu(built_products, tmp_path, name):
    if name not in built_products:
        pytest.skip(f"{name} not built (the native FMUs need a C compiler)")
    ssp = built_products[name]
    starts = _fmu_start_values(ssp, tmp_path)
    with SSPPackage(ssp) as pkg:
        assert pkg.default_sets == [systems.DEFAULT_SET]
        bound = pkg.parameter_values
        assert bound, "the default binds nothing"
        for key, p in bound.items():
            assert key in starts, key
            assert float(p.value) == _literal_value(starts[key]), (key, p.value, starts[key])
        # it names everything any shipped set binds, so that it also undoes any of them
        for set_name in pkg.available_sets:
            assert set(pkg.parameter_set_values(set_name)) <= set(bound), set_name


def test_both_systems_run_the_same_default_reference(built_products):
    refs = []
    for name in ("FTLM", "FTLM_PSF"):
        with SSPPackage(built_products[name]) as pkg:
            refs.append({k: p.value for k, p in pkg.parameter_values.items() if k[0] == "reference"})
    assert refs[0] == refs[1]
    # the Reference's start values: ZVD on the first clamped-hub mode x ZV on the second, both joints
    assert [refs[0][("reference", f"mode{m}_shaper_{j}")] for m in (1, 2) for j in (1, 2)] == [2, 2, 1, 1]


@pytest.mark.parametrize("name", ["FTLM", "FTLM_native_fmi3"])
def test_every_shipped_set_is_inline_in_the_default_ssd_after_the_default(built_products, name):
    if name not in built_products:
        pytest.skip(f"{name} not built (the native FMUs need a C compiler)")
    with zipfile.ZipFile(built_products[name]) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    spec = {**systems.SYSTEMS, **systems.FMI3_NATIVE_SYSTEMS}[name]
    for comp in root.findall("ssd:System/ssd:Elements/ssd:Component", NS):
        sets = [ps.get("name") for ps in comp.findall(
            "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS)]
        # libcosim takes the first component-level set: the default
        assert sets[0] == systems.DEFAULT_SET, comp.get("name")
        assert sets[1:] == [s for s in spec.parameter_sets if any(
            k.startswith(comp.get("name") + ".") for k in parameter_sets.PARAMETER_SETS[s])], comp.get("name")
    # SSP 1.0 semantics: the system-level binding (the default) comes after them and wins
    system_bindings = root.findall("ssd:System/ssd:ParameterBindings/ssd:ParameterBinding", NS)
    assert [b.get("source") for b in system_bindings] == [f"resources/{systems.DEFAULT_SET}.ssv"]


def test_a_set_named_like_the_generated_default_is_refused(tmp_path, built_products):
    from ftlm_io.errors import FtlmError
    from ssp.writer import build_ssp

    with pytest.raises(FtlmError, match="the generated default set 'paper-simulation' is also a shipped set"):
        build_ssp(systems.FTLM, built_products["FTLMPlant"].parent, tmp_path / "x.ssp",
                  parameter_sets.PARAMETER_SETS, default_set="paper-simulation")
    assert not (tmp_path / "x.ssp").exists()
