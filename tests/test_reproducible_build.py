"""Reproducible builds: the same sources give the same FMU and SSP bytes, the guid
follows the content, and the release is stamped into every generationTool.

(tests/test_wheel.py compares a build from the installed wheel with the
checkout's build as well: other paths, other file dates, same bytes.)
"""
from __future__ import annotations

import re
import uuid
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import pythonfmu
import pythonfmu3
from fmu_src.build import MODELS, build_fmu, content_guid, make_reproducible
from ftlm_io.version import version

SSPS = ("FTLM", "FTLM_PSF", "FTLM_fmi3", "FTLM_PSF_fmi3")


def _root_tag(fmu) -> str:
    with zipfile.ZipFile(fmu) as zf:
        text = zf.read("modelDescription.xml").decode("utf-8")
    return re.search(r"<fmiModelDescription\s[^>]*>", text).group(0)


@pytest.fixture(scope="module")
def second_build(tmp_path_factory, built_products):
    from ftlm.build import build_all

    # a second build, seconds later, into another folder: pythonfmu's uuid1 guid and
    # build time, and any file date, would differ
    return build_all(tmp_path_factory.mktemp("second-build"))


def test_two_builds_are_byte_identical(built_products, second_build):
    from ftlm_native.build import NATIVE_MODELS

    # the native FMUs too, with every platform's binary (built when their compilers are present)
    native = [key for m in NATIVE_MODELS for key in (m, f"fmi3:{m}") if key in built_products]
    for name in list(MODELS) + [f"fmi3:{m}" for m in MODELS] + list(SSPS) + native:
        assert built_products[name].read_bytes() == second_build[name].read_bytes(), name


@pytest.mark.parametrize("model", list(MODELS))
def test_pythonfmu_fmu_is_stamped_and_its_guid_is_its_content(built_products, model):
    fmu = built_products[model]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.generationTool == f"ftlm {version()} (pythonfmu {pythonfmu.__version__})"
    assert md.generationDateAndTime is None
    assert uuid.UUID(md.guid).version == 5
    with zipfile.ZipFile(fmu) as zf:
        infos = zf.infolist()
        members = {i.filename: zf.read(i) for i in infos}
    assert [i.filename for i in infos] == sorted(members)
    assert {i.date_time for i in infos} == {(2020, 1, 1, 0, 0, 0)}
    text = members.pop("modelDescription.xml").decode("utf-8")
    assert content_guid(members, text.replace(f'guid="{md.guid}"', 'guid=""', 1)) == md.guid


@pytest.mark.parametrize("model", list(MODELS))
def test_pythonfmu3_fmu_is_stamped_and_its_token_is_its_content(built_products, model):
    fmu = built_products[f"fmi3:{model}"]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "3.0"
    assert md.generationTool == f"ftlm {version()} (pythonfmu3 {pythonfmu3.__version__})"
    assert md.generationDateAndTime is None
    assert uuid.UUID(md.guid).version == 5   # fmpy reads instantiationToken as guid
    with zipfile.ZipFile(fmu) as zf:
        infos = zf.infolist()
        members = {i.filename: zf.read(i) for i in infos}
    assert [i.filename for i in infos] == sorted(members)
    assert {i.date_time for i in infos} == {(2020, 1, 1, 0, 0, 0)}
    text = members.pop("modelDescription.xml").decode("utf-8")
    blank = text.replace(f'instantiationToken="{md.guid}"', 'instantiationToken=""', 1)
    assert content_guid(members, blank) == md.guid
    assert md.guid != read_model_description(str(built_products[model])).guid


def test_guids_differ_between_fmus_and_change_with_the_content(built_products, tmp_path):
    guids = {read_model_description(str(built_products[m])).guid for m in MODELS}
    assert len(guids) == len(MODELS)
    fmu = built_products["Reference"]
    # rewriting our own output changes nothing
    again = make_reproducible(fmu, tmp_path / "again.fmu")
    assert again.read_bytes() == fmu.read_bytes()
    # one more byte in one resource: another guid
    changed = tmp_path / "changed.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(changed, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            dst.writestr(info.filename, data + b"\n" if info.filename == "resources/slavemodule.txt" else data)
    new_guid = read_model_description(str(make_reproducible(changed, tmp_path / "rewritten.fmu"))).guid
    assert new_guid != read_model_description(str(fmu)).guid


def test_source_date_epoch_dates_the_fmu_without_changing_its_guid(built_products, tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")   # 2023-11-14T22:13:20Z
    fmu = build_fmu("Reference", tmp_path)
    md = read_model_description(str(fmu))
    assert md.generationDateAndTime == "2023-11-14T22:13:20Z"
    assert md.guid == read_model_description(str(built_products["Reference"])).guid
    with zipfile.ZipFile(fmu) as zf:
        assert {i.date_time for i in zf.infolist()} == {(2023, 11, 14, 22, 13, 20)}
    assert validate_fmu(str(fmu)) == []
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    with pytest.raises(ValueError, match="SOURCE_DATE_EPOCH='yesterday' is not an integer"):
        build_fmu("Reference", tmp_path / "bad")


def test_every_ssp_and_native_fmu_names_the_release(built_products):
    for name in SSPS:
        with zipfile.ZipFile(built_products[name]) as zf:
            ssds = {n: zf.read(n).decode("utf-8") for n in zf.namelist() if n.endswith(".ssd")}
        assert "SystemStructure.ssd" in ssds
        for ssd_name, ssd in ssds.items():                  # the default SSD and every variant
            assert f'generationTool="ftlm {version()} (ssp.writer)"' in ssd, (name, ssd_name)
    from ftlm_native.build import NATIVE_MODELS

    for name in NATIVE_MODELS:
        for key in (name, f"fmi3:{name}"):
            if key in built_products:                   # built when a C compiler is present
                assert read_model_description(str(built_products[key])).generationTool == \
                    f"ftlm {version()} (ftlm_native)"


def test_version_comes_from_our_pyproject_only(tmp_path):
    from ftlm_io.version import _checkout_version

    path = tmp_path / "pyproject.toml"
    path.write_text('[project]\nname = "someone-else"\nversion = "9.9"\n')
    assert _checkout_version(path) is None              # another project's file beside site-packages
    path.write_text('[project]\nname = "ftlm"\nversion = "1.2.3"\n')
    assert _checkout_version(path) == "1.2.3"
    assert _checkout_version(tmp_path / "missing.toml") is None


def test_a_replaced_ssp_names_the_release_that_rewrote_it(built_products, tmp_path):
    from ssp.replace import replace_component

    out = replace_component(built_products["FTLM"], "reference", built_products["Reference"],
                            out_path=tmp_path / "replaced.ssp")
    with zipfile.ZipFile(out) as zf:
        ssds = [zf.read(n).decode("utf-8") for n in zf.namelist() if n.endswith(".ssd")]
    assert ssds and all(f'generationTool="ftlm {version()} (ssp.replace)"' in ssd for ssd in ssds)
