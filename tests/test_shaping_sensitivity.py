"""ftlm sweep --preset shaping-sensitivity: the cases, the scoring, a tiny end-to-end run."""
import json

import pytest

from ftlm.cli import main
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm.studies.shaping_sensitivity import MODE_SCALES, cases, score, sensitivity_spec
from ftlm_batch.sweep import read_rows
from ftlm_io.errors import FtlmError


def test_cases_scale_the_assumed_modes_or_change_the_plant():
    nominal = PARAMETER_SETS["shaped"]
    found = cases("shaped")
    assert found[0] == ("nominal", "nominal", {})
    modes = [c for c in found if c[1] == "assumed modes"]
    assert len(modes) == len(MODE_SCALES) == 4
    for (_, _, overrides), scale in zip(modes, MODE_SCALES):
        # every natural frequency of both modes and joints, times the scale; nothing else
        assert sorted(overrides) == sorted(k for k in nominal if "_omega_" in k) and len(overrides) == 4
        for key, value in overrides.items():
            assert value == pytest.approx(scale * nominal[key], rel=1e-15)
    plant = {label: overrides for label, group, overrides in found if group == "plant"}
    assert plant["Ks1 +20 %"] == {"plant.Ks1": pytest.approx(1.2 * 22.0)}
    assert plant["Ks2 -20 %"] == {"plant.Ks2": pytest.approx(0.8 * 2.5)}
    assert plant["payload 0.1 kg"] == {"plant.m_payload": 0.1}
    with pytest.raises(FtlmError, match="shaped set"):
        sensitivity_spec(parameter_set="paper-simulation")


def test_a_failed_run_fails_its_case():
    spec = sensitivity_spec(parameter_set="shaped")
    rows = [{"case": "nominal", "controller": "FTLM", "status": "failed", "error": "barrier"},
            {"case": "nominal", "controller": "FTLM_PSF", "status": "ok"}]
    scored = score(rows, spec)
    nominal = scored[0]
    assert nominal["case"] == "nominal" and not nominal["all_hold"] and "barrier" in nominal["problem"]
    assert all(not e["all_hold"] for e in scored[1:])   # no runs at all for the other cases


def test_preset_end_to_end_writes_table_and_figure(tmp_path, built_products):
    build = built_products["FTLM"].parent
    out = tmp_path / "sens"
    assert main(["sweep", "--preset", "shaping-sensitivity", "--build-dir", str(build), "--output", str(out),
                 "--stop-time", "0.4", "--workers", "2", "--quiet"]) == 0
    rows = read_rows(out)
    assert len(rows) == 2 * 11 and all(r["status"] == "ok" for r in rows)
    document = json.loads((out / "sensitivity.json").read_text())
    assert [c["case"] for c in document["cases"]][:2] == ["nominal", "modes -20 %"]
    assert all(c["targets"] for c in document["cases"])
    assert (out / "sensitivity.png").stat().st_size > 0
    table = (out / "sensitivity.md").read_text()
    assert "| **all targets** |" in table and "run failed" not in table   # every run is ok
    for text in ("max tracking error lower", "vibration RMS lower", "peak torque <= 1.25 x"):
        assert f"| {text} |" in table, text
