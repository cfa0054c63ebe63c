"""The native FMUs for every platform in one FMU: linux64 and, when the cross compilers are
installed, win64 (mingw-w64) and linux-aarch64 (GNU's aarch64 cross gcc). What the build
writes; the binaries run on their platforms in tests/test_native_emulated.py."""
from __future__ import annotations

import struct
import zipfile

import pytest

from ftlm_native import build as native_build
from ftlm_native.build import CROSS_TARGETS, NATIVE_MODELS, Target, build_targets

CROSS = {t.name: t for t in CROSS_TARGETS}


def _cross_missing():
    """Why the three-platform tests cannot run here (one line), or None."""
    import fmpy

    if fmpy.platform_tuple != "x86_64-linux":
        return f"cross builds are made from x86-64 Linux only (this is {fmpy.platform_tuple})"
    missing = native_build.missing_cross_compilers()
    return f"cross compilers not installed: {', '.join(t.compiler for t in missing)}" if missing else None


needs_cross = pytest.mark.skipif(_cross_missing() is not None, reason=_cross_missing() or "")


def _binaries(fmu):
    with zipfile.ZipFile(fmu) as zf:
        return {n: zf.read(n) for n in zf.namelist() if n.startswith("binaries/")}


@pytest.mark.parametrize("model", NATIVE_MODELS)
@pytest.mark.parametrize("fmi_version", [2, 3])
def test_each_native_fmu_has_a_binary_for_every_platform_built_here(built_products, model, fmi_version):
    fmu = built_products[model if fmi_version == 2 else f"fmi3:{model}"]
    expected = sorted(f"binaries/{t.folder(fmi_version)}/{model}{t.extension}" for t in build_targets())
    assert sorted(_binaries(fmu)) == expected


@needs_cross
def test_three_platforms_with_their_fmi_folder_names(built_products):
    assert sorted(_binaries(built_products["FTLMPlantNative"])) == [
        "binaries/aarch64-linux/FTLMPlantNative.so", "binaries/linux64/FTLMPlantNative.so",
        "binaries/win64/FTLMPlantNative.dll"]
    assert sorted(_binaries(built_products["fmi3:FTLMPlantNative"])) == [
        "binaries/aarch64-linux/FTLMPlantNative.so", "binaries/x86_64-linux/FTLMPlantNative.so",
        "binaries/x86_64-windows/FTLMPlantNative.dll"]


def _pe_header(dll: bytes):
    """(machine, link time stamp, imported DLL names) of a PE32+ DLL, read from its headers."""
    pe = struct.unpack_from("<I", dll, 0x3C)[0]
    assert dll[pe:pe + 4] == b"PE\0\0"
    machine, n_sections, stamp = struct.unpack_from("<HHI", dll, pe + 4)
    optional = pe + 24
    size_optional = struct.unpack_from("<H", dll, pe + 20)[0]
    assert struct.unpack_from("<H", dll, optional)[0] == 0x20B   # PE32+
    import_rva = struct.unpack_from("<I", dll, optional + 112 + 8)[0]   # data directory 1: imports
    sections = []
    for i in range(n_sections):
        s = optional + size_optional + 40 * i
        vsize, vaddr, _, raw = struct.unpack_from("<IIII", dll, s + 8)
        sections.append((vaddr, max(vsize, 1), raw))

    def offset(rva):
        return next(raw + rva - va for va, size, raw in sections if va <= rva < va + size)

    names, entry = [], offset(import_rva)
    while True:
        name_rva = struct.unpack_from("<I", dll, entry + 12)[0]
        if name_rva == 0:
            break
        start = offset(name_rva)
        names.append(dll[start:dll.index(b"\0", start)].decode())
        entry += 20
    return machine, stamp, names


@needs_cross
@pytest.mark.parametrize("model", NATIVE_MODELS)
def test_windows_dlls_need_only_the_system_and_carry_no_time_stamp(built_products, model):
    for key, folder in ((model, "win64"), (f"fmi3:{model}", "x86_64-windows")):
        dll = _binaries(built_products[key])[f"binaries/{folder}/{model}.dll"]
        machine, stamp, imports = _pe_header(dll)
        assert machine == 0x8664 and stamp == 0
        # static libgcc: no libgcc_s_seh-1.dll, no libwinpthread; KERNEL32 and the C runtime only
        assert sorted(i.lower() for i in imports) == ["kernel32.dll", "msvcrt.dll"], imports


@needs_cross
def test_aarch64_libraries_are_arm64_elf(built_products):
    for key, folder in (("FTLMPlantNative", "aarch64-linux"), ("fmi3:FTLMPlantNative", "aarch64-linux")):
        so = _binaries(built_products[key])[f"binaries/{folder}/FTLMPlantNative.so"]
        assert so[:4] == b"\x7fELF" and struct.unpack_from("<H", so, 18)[0] == 183   # EM_AARCH64


def test_no_build_path_reaches_a_binary(built_products):
    # the compilers run in sources/ on relative paths: the temporary folder is named nowhere
    for model in NATIVE_MODELS:
        for name, data in _binaries(built_products[model]).items():
            assert b"ftlm-" + model.encode() not in data and b"/tmp" not in data, name


def test_a_missing_cross_compiler_is_named_in_one_line(monkeypatch):
    import fmpy

    if fmpy.platform_tuple != "x86_64-linux":
        pytest.skip("cross builds are made from x86-64 Linux only")
    missing = Target("win64", "win64", "x86_64-windows", "no-such-mingw-gcc", ".dll")
    monkeypatch.setattr(native_build, "CROSS_TARGETS", (missing, CROSS["linux-aarch64"]))
    notice = native_build.native_build_notice()
    assert notice is not None and "\n" not in notice
    assert notice.startswith("ftlm build: native FMUs built for linux64")
    assert "skipped win64 (no-such-mingw-gcc not found)" in notice
    assert [t.name for t in build_targets()][0] == "linux64" and "win64" not in [t.name for t in build_targets()]
    monkeypatch.setattr(native_build, "CROSS_TARGETS", ())
    assert native_build.native_build_notice() is None


def test_a_failing_cross_compiler_names_the_platform(monkeypatch, tmp_path):
    import fmpy

    from ftlm_io.errors import FtlmError

    if fmpy.platform_tuple != "x86_64-linux":
        pytest.skip("cross builds are made from x86-64 Linux only")
    # `false` exists everywhere and fails: the error names the FMU, the platform and the compiler
    broken = Target("win64", "win64", "x86_64-windows", "false", ".dll")
    monkeypatch.setattr(native_build, "CROSS_TARGETS", (broken,))
    with pytest.raises(FtlmError, match=r"cannot build ReferenceNative.fmu for win64: false failed"):
        native_build.build_native_fmu("ReferenceNative", tmp_path)
    assert not (tmp_path / "ReferenceNative.fmu").exists()
