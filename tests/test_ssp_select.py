"""ftlm ssp select: an SSP whose default binding is a shipped set, for importers that apply only
SystemStructure.ssd; and what the command tells the user about the importers that cannot."""
from __future__ import annotations

import zipfile

import pytest

from ftlm.cli import main
from ftlm.interop import run_libcosim, values_only_reals_lose
from ftlm_cosim.master import simulate
from ssp.package import SSPPackage
from ssp.schema import validate


def _run(argv, capsys):
    code = main(argv)
    return code, capsys.readouterr()


def test_select_writes_a_valid_ssp_whose_default_is_the_set(built_products, tmp_path, capsys):
    out = tmp_path / "FTLM-tuned-virtual-rig.ssp"
    code, printed = _run(["ssp", "select", str(built_products["FTLM"]), "tuned-virtual-rig", "-o", str(out)], capsys)
    assert code == 0, printed.err
    lines = printed.out.splitlines()
    assert lines[0] == f"{out}: SystemStructure.ssd binds tuned-virtual-rig"
    assert any(f"--parameterSet tuned-virtual-rig" in line for line in lines)   # Ecos needs the name
    # CoFmuPy sets Reals only: the two non-Real values of the set that change the run are named
    cofmupy, = [line for line in lines if line.startswith("CoFmuPy")]
    assert "controller.variant = 1 (start 0)" in cofmupy and "plant.saturation_enabled = true (start false)" in cofmupy
    with zipfile.ZipFile(out) as zf:
        for name in zf.namelist():
            if name.endswith(".ssd"):
                validate(zf.read(name), "ssd", name)
        assert zf.read("SystemStructure.ssd") == zf.read("tuned-virtual-rig.ssd")
    with SSPPackage(out) as selected, SSPPackage(built_products["FTLM"]) as original:
        assert selected.default_sets == ["tuned-virtual-rig"]
        chosen = original.parameter_set_values("tuned-virtual-rig")
        assert {k: p.value for k, p in selected.parameter_values.items()} == {k: p.value for k, p in chosen.items()}


def test_the_selected_default_runs_like_the_set_by_name_in_ours_and_in_libcosim(built_products, tmp_path, capsys):
    out = tmp_path / "sel.ssp"
    assert _run(["ssp", "select", str(built_products["FTLM_native"]), "virtual-rig", "-o", str(out)], capsys)[0] == 0
    signals = ["plant.theta1", "plant.alpha2", "controller.tau1"]
    by_name = simulate(built_products["FTLM_native"], stop_time=0.2, parameter_set="virtual-rig", progress=False,
                       signals=signals, coupling="jacobi")
    default = simulate(out, stop_time=0.2, progress=False, signals=signals, coupling="jacobi")
    assert (by_name.data == default.data).all()
    _t, lc = run_libcosim(out, 0.2, None, signals=signals + ["plant.encoder_lines"])   # reads only the default
    assert lc["plant.encoder_lines"][-1] == 1024.0
    for i, name in enumerate(signals, start=1):
        assert (lc[name] == by_name.data[1:, i]).all(), name


def test_a_set_without_non_real_changes_loses_nothing_in_cofmupy(built_products):
    # the default binding is the start values: an importer that sets Reals only loses nothing
    assert values_only_reals_lose(built_products["FTLM"], "defaults") == []
    # every paper set selects the law as written (Integer switches off the start values), so a
    # Reals-only importer runs the sampled-data law instead, and the plain sets keep the shaper
    sampled = ["controller.computation_delay", "controller.discretisation_1", "controller.discretisation_2"]
    assert [n for n, _v, _s in values_only_reals_lose(built_products["FTLM"], "shaped")] == sampled
    assert [n for n, _v, _s in values_only_reals_lose(built_products["FTLM"], "robust-shaped")] == \
        sampled + ["controller.variant"]
    assert [n for n, _v, _s in values_only_reals_lose(built_products["FTLM"], "paper-experiment")] == sampled + [
        "reference.mode1_shaper_1", "reference.mode1_shaper_2", "reference.mode2_shaper_1", "reference.mode2_shaper_2"]


@pytest.mark.parametrize("case", ["input", "unknown", "missing"])
def test_select_refuses_with_one_error_line_and_writes_nothing(built_products, tmp_path, capsys, case):
    src = tmp_path / "in.ssp"
    src.write_bytes(built_products["FTLM"].read_bytes())
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = {"input": ["ssp", "select", str(src), "shaped", "-o", str(src)],
            "unknown": ["ssp", "select", str(src), "nope", "-o", str(tmp_path / "x.ssp")],
            "missing": ["ssp", "select", str(tmp_path / "none.ssp"), "shaped", "-o", str(tmp_path / "x.ssp")]}[case]
    code, printed = _run(argv, capsys)
    assert code == 1
    line, = printed.err.splitlines()
    assert line.startswith("ftlm: error: ")
    assert {"input": "is an input of this command", "unknown": "no variant 'nope'",
            "missing": "none.ssp"}[case] in line
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert src.read_bytes() == built_products["FTLM"].read_bytes()
