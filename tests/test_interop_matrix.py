"""The interop matrix (ftlm study interop): its cells, each 20 s at 1 ms in a child process.

One test per row (an SSP with one set): ours under both couplings (the references, run once per
row and shared by every importer's cell), libcosim, fmpy's simulate_ssp, Ecos and CoFmuPy. Every
cell must complete where ours completes and stop where ours stops (a run an importer calls complete
that ends early or with NaN is a stop: Ecos's), libcosim must be ours bit for bit, an importer must
refuse only what it is known to refuse (FMI 3.0 in libcosim and fmpy, an Integer output in CoFmuPy),
and the set's Integer and Real values read back from the FMUs must be the set's.

Unmarked (CI's first step): the four all-native SSPs with `defaults` and `tuned-virtual-rig` (an
Integer and Reals that differ from the FMUs' start values). Marked `long` (CI's second step): the
four pythonfmu SSPs with the same two sets, and the native SSPs with every other shipped set. The
command (docs/interop.md, "The interop matrix") runs every SSP with every set.
"""
from __future__ import annotations

import math

import pytest

from ftlm.interop import values_only_reals_lose
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm.studies import interop_matrix as im
from ftlm.systems import DEFAULT_SET
from test_interop_support import product  # noqa: F401

H = 1e-3
STOP = 20.0
NATIVE = [s for s in im.SSPS if "native" in s]
PYTHONFMU = [s for s in im.SSPS if "native" not in s]
HEADLINE = (DEFAULT_SET, "tuned-virtual-rig")
OTHER_SETS = sorted(set(PARAMETER_SETS) - set(HEADLINE))
OTHERS = [i for i in im.IMPORTERS if i not in ("ours", "ours-jacobi", "cofmupy")]
COFMUPY_MISSING = ("no Python with cofmupy 1.0.0: it pins fmpy 0.3.20, pythonfmu 0.6.3 and pythonfmu3 0.3.3, so it "
                   "cannot share the project's venv, and its own venv (949 MB; 409 s to install from pip's cache "
                   "here at a load average of 14) is not created by the tests; set $FTLM_COFMUPY_PYTHON or create "
                   ".venv-cofmupy (docs/interop.md, 'The interop matrix')")

ROWS = [pytest.param(ssp, s, id=f"{ssp}-{s}") for ssp in NATIVE for s in HEADLINE]
LONG_ROWS = ([pytest.param(ssp, s, id=f"{ssp}-{s}", marks=pytest.mark.long) for ssp in PYTHONFMU for s in HEADLINE]
             + [pytest.param(ssp, s, id=f"{ssp}-{s}", marks=pytest.mark.long) for ssp in NATIVE for s in OTHER_SETS])

_CELLS: dict = {}


def cell(product, ssp, set_name, importer):
    """One cell, run once per test process (a row's references are shared by its importers)."""
    key = (ssp, set_name, importer)
    if key not in _CELLS:
        _CELLS[key] = im.with_withheld(im.run_cell(importer, product[ssp], set_name, DEFAULT_SET, STOP, H),
                                       importer, product[ssp], set_name, DEFAULT_SET)
    return _CELLS[key]


def known_refusal(ssp, importer) -> str | None:
    """What the importer says where it is known not to run the SSP (docs/interop.md)."""
    if "fmi3" in ssp and importer == "libcosim":
        return "Unable to create execution"   # libcosim loads FMI 2.0 only
    if "fmi3" in ssp and importer == "fmpy":
        return "binaries/linux64"              # simulate_ssp loads every FMU as FMI 2.0
    if importer == "cofmupy" and ssp in ("FTLM_native", "FTLM_native_fmi3", "FTLM_PSF_native_fmi3"):
        # it reads every output as a Real: the native FMUs refuse that for their Integer outputs
        return "fmi3GetFloat64 failed" if "fmi3" in ssp else "fmi2GetReal failed"
    return None


def check_cell(product, ssp, set_name, importer, c, jacobi):
    refusal = known_refusal(ssp, importer)
    kind = im.outcome(c, jacobi, H)
    if refusal is not None:
        assert kind == "cannot run" and refusal in c["error"], (importer, kind, c.get("error"))
        return
    if importer == "cofmupy" and set_name != DEFAULT_SET and values_only_reals_lose(product[ssp], set_name):
        # Reals only: the set's Integer or Boolean values stay at the start values, so CoFmuPy runs
        # another loop (its outcome is that loop's), and the matrix says the set is not applied
        assert c["status"] in ("completes", "fails"), c
        assert c["status"] == "fails" or (c["withheld"] and im.compare_cells(c, jacobi, H)["applied"] is False), c
        return
    if kind in ("fails as ours (another step)", "fails where ours completes", "completes where ours fails"):
        # only the importers with a float clock (time += h), where the law stops at its barrier: the
        # sampling instants fall otherwise. The other float-clock importer (or the FMI 2.0 twin's
        # cell) stops at the same step: the clock, not the importer, decides.
        assert importer in im.FLOAT_CLOCK, (importer, kind, c.get("error"), jacobi.get("error"))
        peer = cell(product, *im.float_clock_peer(ssp, importer, set_name))
        assert peer["status"] == c["status"] and peer["time"] == c["time"], (c, peer)
    else:   # every other cell that fails fails where ours (the same coupling) fails
        assert kind in ("bit for bit", "differs", "fails as ours"), (importer, kind, c.get("error"), jacobi.get("error"))
    if importer == "libcosim":   # ftlm run --coupling jacobi bit for bit, the same step refused
        assert kind in ("bit for bit", "fails as ours"), (kind, c, jacobi)
    if c["status"] != "completes":
        return   # a stopped run reads nothing back
    assert c["time"] == pytest.approx(STOP, abs=H / 2)
    assert all(math.isfinite(v) for v in c["end"].values())
    applied = im.compare_cells(c, jacobi, H)["applied"]
    if importer == "ecos" and set_name == DEFAULT_SET:
        assert applied is None   # Ecos reads a parameter it did not set as 0: nothing to read back
    else:
        assert applied is True, (importer, c["probes"], c["expected"])


def check_row(product, ssp, set_name):
    ours = cell(product, ssp, set_name, "ours")
    jacobi = cell(product, ssp, set_name, "ours-jacobi")
    assert ours["status"] == "completes", ours.get("error")   # every shipped set completes in ours
    for reference in (ours, jacobi):
        assert reference["status"] in ("completes", "fails"), reference
        if reference["status"] == "completes":
            assert im.compare_cells(reference, reference, H)["applied"] is True, reference
    expected = jacobi["expected"]
    if set_name != DEFAULT_SET:   # the probes are an Integer and a Real value that the set changes
        assert any(isinstance(v, int) for v in expected.values()) and any(isinstance(v, float)
                                                                          for v in expected.values()), expected
    for importer in OTHERS:
        check_cell(product, ssp, set_name, importer, cell(product, ssp, set_name, importer), jacobi)
    return ours, jacobi


def test_the_native_ssps_ship_the_sets_the_matrix_runs(product):
    from ssp.package import SSPPackage

    for ssp in im.SSPS:
        with SSPPackage(product[ssp]) as pkg:
            assert sorted(pkg.available_sets) == sorted({DEFAULT_SET, *PARAMETER_SETS}), ssp


@pytest.mark.parametrize("ssp,set_name", ROWS + LONG_ROWS)
def test_row_in_every_importer(product, ssp, set_name):
    check_row(product, ssp, set_name)


@pytest.mark.parametrize("ssp,set_name", ROWS + LONG_ROWS)
def test_row_in_cofmupy(product, ssp, set_name):
    if im.cofmupy_python() is None:
        pytest.skip(COFMUPY_MISSING)
    check_cell(product, ssp, set_name, "cofmupy", cell(product, ssp, set_name, "cofmupy"),
               cell(product, ssp, set_name, "ours-jacobi"))


@pytest.mark.parametrize("set_name", HEADLINE)
def test_the_native_fmi3_ssp_runs_in_ecos_with_the_fmi2_twins_floats(product, set_name):
    """FTLM_native_fmi3.ssp in Ecos: the same C sources behind another FMI layer give Ecos's
    FTLM_native.ssp run bit for bit (end state and the set's values read back)."""
    fmi3 = cell(product, "FTLM_native_fmi3", set_name, "ecos")
    fmi2 = cell(product, "FTLM_native", set_name, "ecos")
    assert fmi3["status"] == fmi2["status"] == "completes", (fmi3.get("error"), fmi2.get("error"))
    assert fmi3["end"] == fmi2["end"] and fmi3["probes"] == fmi2["probes"]


def test_couplings_on_the_native_default_binding(product):
    ours = cell(product, "FTLM_native", DEFAULT_SET, "ours")
    jacobi = cell(product, "FTLM_native", DEFAULT_SET, "ours-jacobi")
    # the FMUs' defaults: the sampled law with the computation delay, on the shaped reference; both
    # couplings compute one loop (to rounding at 1 ms: tests/test_out_of_the_box.py)
    assert im.compare_cells(ours, jacobi, H)["max_difference"] < 1e-12
    rig = im.compare_cells(cell(product, "FTLM_native", "tuned-virtual-rig", "ours"),
                           cell(product, "FTLM_native", "tuned-virtual-rig", "ours-jacobi"), H)
    assert 0.0 < rig["max_difference"] < 0.1   # the one-step delay through the controller


def test_a_run_called_complete_that_ends_early_or_with_nan_is_a_stop():
    end = dict.fromkeys(im.STATE, 0.5)
    done = {"status": "completes", "time": 20.0, "end": end}
    assert im.classify(done, 20.0, H) == done
    short = im.classify(dict(done, time=2.001), 20.0, H)
    assert short["status"] == "fails" and "ended at t = 2.001 s, before 20 s" in short["error"]
    nan = im.classify(dict(done, end=dict(end, **{"controller.tau1": float("nan")})), 20.0, H)
    assert nan["status"] == "fails" and "NaN in controller.tau1" in nan["error"]
    ours = {"status": "fails", "time": 2.0, "end": None}
    assert im.outcome(short, ours, H) == "fails as ours"
    assert im.outcome(nan, ours, H) == "fails as ours (another step)"
    assert im.outcome(short, done, H) == "fails where ours completes"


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
    assert row == "| s | completes | completes | = (bit for bit) | 2.0e-12 (f) **set not applied** |"
    counts = [line for line in new.splitlines() if line.startswith("| fmpy | ")][0]   # then the cost table's
    assert counts == "| fmpy | 0 | 0 | 1 | 1 |"   # columns: bit for bit, completes, "differs, set not applied", all
    assert "(f) fmpy, 1 cells differing by 2.0e-12 to 2.0e-12: fmpy adds its time up in floats" in new
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n")
    with pytest.raises(Exception, match="has no interop matrix markers"):
        im.write_report(bare, text)
    assert bare.read_text() == "no markers\n"


def test_the_document_shows_a_generated_matrix_for_every_ssp():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "interop.md").read_text()
    section = text.split(im.BEGIN, 1)[1].split(im.END, 1)[0]
    assert "Generated by `ftlm study interop" in section and "Cells per outcome" in section
    for ssp in im.SSPS:
        assert f"**{ssp}.ssp**" in section, ssp


def test_cells_are_recorded_and_reused_for_the_same_ssp(product, tmp_path):
    record = tmp_path / "cells.jsonl"
    args = (product["dir"], ["FTLM_PSF_native"], ["ours-jacobi", "ours"], [DEFAULT_SET], 0.05, H)
    first = im.run_matrix(*args, log=lambda _m: None, cells_file=record, jobs=2)
    lines = record.read_text().splitlines()
    assert len(lines) == 2
    said = []
    again = im.run_matrix(*args, log=said.append, cells_file=record)   # nothing runs: no log line
    assert said == [] and again["results"] == first["results"]
    assert first["results"][("FTLM_PSF_native", DEFAULT_SET, "ours-jacobi")]["status"] == "completes"
