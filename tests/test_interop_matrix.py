"""The interop matrix (ftlm study interop): the cells CI runs, each 20 s at 1 ms in a child process.

CI runs (cost per cell measured on the shared 2-core machine: docs/interop.md, "The interop matrix"):
the all-native FTLM_native.ssp with the default binding and tuned-virtual-rig (an Integer, a Boolean
and Reals that differ from the start values) in ours (both couplings), libcosim and Ecos, and in
fmpy with tuned-virtual-rig; the pythonfmu FTLM.ssp with tuned-simulation (Integer variant = 1) in
ours (Jacobi) and libcosim; the FMI 3.0 all-native SSP in libcosim and fmpy (both refuse it);
CoFmuPy on FTLM_PSF_native.ssp where a Python with cofmupy is found. The command runs every cell.
"""
from __future__ import annotations

import pytest

from ftlm.studies import interop_matrix as im
from ftlm.systems import DEFAULT_SET
from test_interop_support import product  # noqa: F401

H = 1e-3


@pytest.fixture(scope="module")
def cells(product):
    cache = {}

    def cell(ssp, set_name, importer):
        key = (ssp, set_name, importer)
        if key not in cache:
            cache[key] = im.run_cell(importer, product[ssp], set_name, DEFAULT_SET)
        return cache[key]
    return cell


def _integer_probe_is_the_sets(cell) -> bool:
    """The Integer value of the set read back from the FMUs is the set's (the probe the matrix chose)."""
    key = next(k for k, v in cell["expected"].items() if isinstance(v, int) and not isinstance(v, bool))
    return cell["probes"][key] == cell["expected"][key]


@pytest.mark.long
@pytest.mark.parametrize("set_name", [DEFAULT_SET, "tuned-virtual-rig"])
def test_native_ssp_in_ours_libcosim_and_ecos(cells, set_name):
    ours = cells("FTLM_native", set_name, "ours")
    jacobi = cells("FTLM_native", set_name, "ours-jacobi")
    lc = cells("FTLM_native", set_name, "libcosim")
    assert ours["status"] == "completes", ours.get("error")
    if set_name == DEFAULT_SET:
        # the FMUs' defaults: the sampled law with the computation delay, on the shaped reference;
        # both couplings compute one loop (to rounding at 1 ms: tests/test_out_of_the_box.py)
        assert jacobi["status"] == "completes", jacobi.get("error")
        assert im.compare_cells(ours, jacobi, H)["max_difference"] < 1e-12
    else:
        assert jacobi["status"] == "completes", jacobi.get("error")
        assert 0.0 < im.compare_cells(ours, jacobi, H)["max_difference"] < 0.1   # the one-step delay
    cmp = im.compare_cells(lc, jacobi, H)
    assert cmp["same_outcome"], (lc, jacobi)
    if lc["status"] == "completes":   # libcosim is ftlm run --coupling jacobi bit for bit
        assert cmp["max_difference"] == 0.0 and cmp["applied"] is True
    for importer in ("ours", "ecos"):
        c = cells("FTLM_native", set_name, importer)
        assert c["status"] == "completes", (importer, c.get("error"))
        # the Integer and the Real value of the set, read back, are the set's (Ecos reads a parameter
        # it did not set as 0: with no set named it has nothing to read back)
        applied = im.compare_cells(c, c, H)["applied"]
        assert applied is (None if (importer, set_name) == ("ecos", DEFAULT_SET) else True), (importer, c)
    if set_name != DEFAULT_SET:
        assert _integer_probe_is_the_sets(cells("FTLM_native", set_name, "ecos"))
        # Ecos's master is neither of ours bit for bit (its initialization: docs/interop.md)
        ecos = im.compare_cells(cells("FTLM_native", set_name, "ecos"), jacobi, H)
        assert ecos["same_outcome"] and 0.0 < ecos["max_difference"] < 0.1


@pytest.mark.long
def test_fmpy_applies_the_set_from_read_ssv_and_differs_by_its_clock_only(cells):
    c = cells("FTLM_native", "tuned-virtual-rig", "fmpy")
    assert c["status"] == "completes", c.get("error")
    cmp = im.compare_cells(c, cells("FTLM_native", "tuned-virtual-rig", "ours-jacobi"), H)
    assert cmp["applied"] is True and _integer_probe_is_the_sets(c)
    # fmpy adds its time up in floats: the reference it hands the FMUs rounds differently
    assert 0.0 <= cmp["max_difference"] < 1e-6


@pytest.mark.long
def test_pythonfmu_ssp_with_an_integer_carrying_set(cells):
    jacobi = cells("FTLM", "tuned-simulation", "ours-jacobi")
    assert jacobi["status"] == "completes" and _integer_probe_is_the_sets(jacobi)
    lc = im.compare_cells(cells("FTLM", "tuned-simulation", "libcosim"), jacobi, H)
    assert lc == {"same_outcome": True, "max_difference": 0.0, "applied": True}


@pytest.mark.long
def test_fmi3_ssps_outside_our_master(cells):
    lc = cells("FTLM_native_fmi3", DEFAULT_SET, "libcosim")
    assert lc["status"] == "fails" and "Unable to create execution" in lc["error"]
    fm = cells("FTLM_native_fmi3", DEFAULT_SET, "fmpy")
    assert fm["status"] == "fails" and "binaries/linux64" in fm["error"]
    ours = cells("FTLM_PSF_native_fmi3", DEFAULT_SET, "ours-jacobi")
    assert ours["status"] == "completes"
    # Ecos runs them, but what it reads from the native FMI 3.0 FMUs is not yet what they hold
    # (zero torque and parameters read back as 0 in our runs, once a failed run): the doc records
    # the command's cells; CI does not assert them until the native FMI 3.0 layer is fixed


@pytest.mark.long
def test_cofmupy_drops_the_integer_values(cells):
    if im.cofmupy_python() is None:
        pytest.skip("no Python with cofmupy 1.0.0: it pins fmpy 0.3.20, pythonfmu 0.6.3 and pythonfmu3 0.3.3, so it "
                    "cannot share the project's venv, and its own venv (949 MB, 10 min to install here) is not part "
                    f"of .ci/run; set ${im.COFMUPY_ENV} or create .venv-cofmupy (docs/interop.md)")
    c = cells("FTLM_PSF_native", "tuned-virtual-rig", "cofmupy")
    assert c["status"] == "completes", c.get("error")
    # the set's Reals arrive, its Integer (variant = 1) does not: the run is silently another loop
    assert c["probes"]["controller.Gamma_1" if "controller.Gamma_1" in c["probes"] else "controller.K1_1"] == \
        c["expected"].get("controller.Gamma_1", c["expected"].get("controller.K1_1"))
    assert c["expected"]["controller.variant"] == 1 and c["probes"]["controller.variant"] == 0


def test_the_report_replaces_only_its_section(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(f"# Title\n\nbefore\n\n{im.BEGIN}\nold table\n{im.END}\n\nafter\n")
    ref = {"status": "completes", "time": 20.0, "end": dict.fromkeys(im.STATE, 0.5), "probes": {"a.x": 1.0},
           "expected": {"a.x": 1.0}, "wall_s": 1.0}
    other = dict(ref, end=dict(ref["end"], **{"plant.theta1": 0.5 + 2e-12}), probes={"a.x": 0.0})
    results = {("FTLM", "s", "ours"): ref, ("FTLM", "s", "ours-jacobi"): ref, ("FTLM", "s", "libcosim"): ref,
               ("FTLM", "s", "fmpy"): other}
    text = im.render(results, ["FTLM"], {"FTLM": ["s"]}, ["ours", "ours-jacobi", "libcosim", "fmpy"], H,
                     "ftlm study interop", [])
    im.write_report(doc, text)
    new = doc.read_text()
    assert new.startswith("# Title\n\nbefore\n\n" + im.BEGIN) and new.endswith(im.END + "\n\nafter\n")
    assert "old table" not in new
    row, = [line for line in new.splitlines() if line.startswith("| s |")]
    assert row == "| s | completes | completes | = (bit for bit) | 2.0e-12 **set not applied** |"
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n")
    with pytest.raises(Exception, match="has no interop matrix markers"):
        im.write_report(bare, text)
    assert bare.read_text() == "no markers\n"


def test_the_document_shows_a_generated_matrix_for_every_ssp():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "interop.md").read_text()
    section = text.split(im.BEGIN, 1)[1].split(im.END, 1)[0]
    assert "Generated by `ftlm study interop" in section
    for ssp in im.SSPS:
        assert f"**{ssp}.ssp**" in section, ssp


def test_cells_are_recorded_and_reused_for_the_same_ssp(product, tmp_path):
    record = tmp_path / "cells.jsonl"
    args = (product["dir"], ["FTLM_PSF_native"], ["ours-jacobi"], [DEFAULT_SET], 0.05, H)
    first = im.run_matrix(*args, log=lambda _m: None, cells_file=record)
    lines = record.read_text().splitlines()
    assert len(lines) == 1
    said = []
    again = im.run_matrix(*args, log=said.append, cells_file=record)   # nothing runs: no log line
    assert said == [] and again["results"] == first["results"]
    assert first["results"][("FTLM_PSF_native", DEFAULT_SET, "ours-jacobi")]["status"] == "completes"
