"""ftlm run --replace/--map/--save: the native plant and a rigid arm in the plant's place,
and the one-line mismatch report."""
from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm.cli import main
from ftlm_io.errors import FtlmError
from ftlm.interop import RIGID_ARM_MAP
from ftlm.parameter_sets import PARAMETER_SETS
from ssp.package import SSPPackage
from ssp.replace import replace_component
from ssp.schema import validate
from ssp.variants import variant_names, with_default_variant
from test_interop_support import product  # noqa: F401

RIGID_ARGS = [a for k, v in RIGID_ARM_MAP.items() for a in ("--map", f"{k}={v}")]


def _run(argv, capsys):
    code = main(argv)
    return code, capsys.readouterr()


def test_native_plant_swap_from_cli_equals_python_plant(product, tmp_path, capsys):
    ours = tmp_path / "python.csv"
    swapped = tmp_path / "native.csv"
    saved = tmp_path / "FTLM_native.ssp"
    code, _ = _run(["run", str(product["FTLM"]), "--stop-time", "0.3", "--output", str(ours), "--quiet"], capsys)
    assert code == 0
    code, out = _run(["run", str(product["FTLM"]), "--replace", f"plant={product['FTLMPlantNative']}",
                      "--save", str(saved), "--stop-time", "0.3", "--output", str(swapped), "--quiet"], capsys)
    assert code == 0, out.err
    a, b = read_csv(str(ours)), read_csv(str(swapped))
    # the same outputs (the native plant has the Python plant's interface)
    assert b.dtype.names == a.dtype.names and len(a) == len(b) == 301
    for name in b.dtype.names:
        assert np.array_equal(a[name], b[name]), name   # bit-identical closed loop
    with zipfile.ZipFile(saved) as zf:
        names = set(zf.namelist())
    assert "resources/FTLMPlantNative.fmu" in names and "resources/FTLMPlant.fmu" not in names
    with SSPPackage(saved) as pkg:
        assert pkg.components["plant"].source == "resources/FTLMPlantNative.fmu"
        assert pkg.parameter_values[("plant", "b_r1")].value == 1.0


def test_rigid_arm_swap_through_map(product, tmp_path, capsys):
    out_csv = tmp_path / "rigid.csv"
    saved = tmp_path / "FTLM_rigid.ssp"
    code, out = _run(["run", str(product["FTLM_PSF"]), "--replace", f"plant={product['RigidArm2']}", *RIGID_ARGS,
                      "--save", str(saved), "--stop-time", "1.0", "--output", str(out_csv), "--quiet",
                      "--set", "plant.deadband_hi1=0.5"], capsys)
    assert code == 0, out.err
    r = read_csv(str(out_csv))
    assert "plant.q1" in r.dtype.names and "plant.theta1" not in r.dtype.names
    # the controller sees the rigid arm's angles and drives it towards the reference (15 deg)
    assert np.array_equal(r["controller.theta1"], r["plant.q1"])
    assert np.array_equal(r["plant.torque1"], r["controller.tau1"])
    assert np.all(r["controller.alpha1"] == 0.0)   # unconnected: the controller's start value
    assert 0.05 < r["plant.q1"][-1] < 0.35 and 0.03 < r["plant.q2"][-1] < 0.3
    with SSPPackage(saved) as pkg:
        pairs = {str(c) for c in pkg.connections}
        assert "plant.q1 -> controller.theta1" in pairs and "controller.tau2 -> plant.torque2" in pairs
        assert not any("alpha" in p for p in pairs)
        assert pkg.parameter_values[("plant", "deadband_lo2")].value == -1.0
        assert pkg.parameter_set_values("paper-experiment")[("plant", "deadband_hi2")].value == 1.0


def test_rigid_arm_without_map_lists_every_mismatch_in_one_line(product, capsys):
    code, out = _run(["run", str(product["FTLM"]), "--replace", f"plant={product['RigidArm2']}",
                      "--stop-time", "0.01", "--quiet"], capsys)
    assert code == 1
    assert out.err.count("ftlm: error:") == 1
    line = out.err.strip().splitlines()[-1]
    assert line.startswith("ftlm: error: cannot replace plant with RigidArm2.fmu: missing output theta1; ")
    for item in ("missing output dalpha2", "missing input tau1", "missing input tau2"):
        assert item in line
    # connections must match; the unmatched bound parameters are not errors (see below)
    assert line.count(";") == 9 and "parameter" not in line   # 8 outputs + 2 inputs


CONNECTIONS_ONLY = [a for k, v in RIGID_ARM_MAP.items() if not k.startswith("b_") for a in ("--map", f"{k}={v}")]
# every plant parameter bound by some shipped set (the rig's sensor settings included) that RigidArm2 lacks
# (J_link2, Ks2, lc2: the paper-decoupled sets' link 2)
RIGID_ARM_LACKS = ("J_link2, Ks2, b_l1, b_l2, b_r1, b_r2, deflection_noise_std1, deflection_noise_std2, "
                   "deflection_velocity_cutoff, encoder_lines, encoder_velocity_cutoff, lc2, noise_seed, "
                   "saturation_enabled, tau_max1, tau_max2, velocity_filter_damping")


def test_third_party_plant_parameters_it_lacks_are_dropped_with_one_warning(product, tmp_path, capsys):
    saved, out_csv = tmp_path / "rigid.ssp", tmp_path / "rigid.csv"
    code, out = _run(["run", str(product["FTLM_PSF"]), "--replace", f"plant={product['RigidArm2']}", *CONNECTIONS_ONLY,
                      "--save", str(saved), "--stop-time", "0.2", "--output", str(out_csv), "--quiet"], capsys)
    assert code == 0, out.err
    assert out.err == ("ftlm: warning: replacing plant with RigidArm2.fmu: dropped 17 parameters bound for plant that "
                       f"RigidArm2.fmu does not have: {RIGID_ARM_LACKS}\n")
    with zipfile.ZipFile(saved) as zf:
        texts = {n: zf.read(n).decode() for n in zf.namelist() if n.endswith((".ssd", ".ssv"))}
    # the default and one variant per shipped set
    assert len([n for n in texts if n.endswith(".ssd")]) == 1 + len(PARAMETER_SETS)
    for name, text in texts.items():
        assert 'name="b_l1"' not in text and 'name="plant.b_l1"' not in text, name
        assert 'name="plant.encoder_lines"' not in text and "FTLMPlant.fmu" not in text, name
        validate(text.encode(), "ssd" if name.endswith(".ssd") else "ssv", name)
    # every set still runs on the rigid arm, which keeps its own deadband defaults
    for set_name in variant_names(saved):
        with SSPPackage(with_default_variant(saved, set_name, tmp_path / f"{set_name}.ssp")) as pkg:
            assert pkg.components["plant"].source == "resources/RigidArm2.fmu"
            assert not [v for c, v in pkg.parameter_values if c == "plant"]
            assert pkg.parameter_values[("controller", "K1_1")].value == PARAMETER_SETS[set_name]["controller.K1_1"]
    r = read_csv(str(out_csv))
    assert np.array_equal(r["controller.theta1"], r["plant.q1"]) and np.abs(r["plant.q1"]).max() > 0


def test_strict_refuses_the_parameters_the_new_fmu_lacks(product, tmp_path, capsys):
    saved = tmp_path / "strict.ssp"
    code, out = _run(["run", str(product["FTLM_PSF"]), "--replace", f"plant={product['RigidArm2']}", *CONNECTIONS_ONLY,
                      "--strict", "--save", str(saved), "--stop-time", "0.01", "--quiet"], capsys)
    assert code == 1 and out.err.count("\n") == 1 and not saved.exists()
    assert out.err.startswith("ftlm: error: cannot replace plant with RigidArm2.fmu: missing parameter J_link2; "
                              "missing parameter Ks2; missing parameter b_l1; ")
    assert out.err.count("missing parameter") == len(RIGID_ARM_LACKS.split(", ")) == 17
    code, out = _run(["run", str(product["FTLM"]), "--strict", "--stop-time", "0.01", "--quiet"], capsys)
    assert code == 1 and "--map, --save and --strict need --replace" in out.err


def test_a_mapped_parameter_must_exist_in_the_new_fmu(product, tmp_path):
    # --map names the parameter explicitly: a missing target is a mismatch, not the old model's business
    with pytest.raises(FtlmError, match=r"missing parameter deadband_x \(for b_r1\)"):
        replace_component(product["FTLM_PSF"], "plant", product["RigidArm2"],
                          {**{k: v for k, v in RIGID_ARM_MAP.items() if not k.startswith("b_")}, "b_r1": "deadband_x"},
                          tmp_path / "m.ssp", warn=lambda m: None)


def test_native_plant_swap_keeps_every_variant(product, tmp_path):
    messages = []
    saved = replace_component(product["FTLM"], "plant", product["FTLMPlantNative"], {}, tmp_path / "n.ssp",
                              warn=messages.append)
    # the native plant has every parameter of the Python plant, the rig's sensor models included
    assert messages == []
    assert variant_names(saved) == variant_names(product["FTLM"])
    with SSPPackage(with_default_variant(saved, "virtual-rig", tmp_path / "rig.ssp")) as pkg:
        assert pkg.components["plant"].source == "resources/FTLMPlantNative.fmu"
        assert pkg.parameter_values[("plant", "saturation_enabled")].value is True
        assert pkg.parameter_values[("plant", "tau_max2")].value == PARAMETER_SETS["virtual-rig"]["plant.tau_max2"]
        for name in ("encoder_lines", "noise_seed", "deflection_velocity_cutoff", "velocity_filter_damping"):
            assert pkg.parameter_values[("plant", name)].value == PARAMETER_SETS["virtual-rig"][f"plant.{name}"]


def _patched_native(product, tmp_path):
    """FTLMPlantNative with tau2 in N and theta1 demoted to a local variable."""
    src = product["FTLMPlantNative"]
    dst = tmp_path / "Odd.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                i = text.index('name="tau2"')
                j = text.index('unit="N.m"', i)
                text = text[:j] + 'unit="N"' + text[j + len('unit="N.m"'):]
                i = text.index('name="theta1"')
                j = text.index('causality="output"', i)
                text = text[:j] + 'causality="local"' + text[j + len('causality="output"'):]
                text = text.replace("<UnitDefinitions>", '<UnitDefinitions>\n    <Unit name="N">\n'
                                    '      <BaseUnit kg="1" m="1" s="-2"/>\n    </Unit>')
                data = text.encode()
            zout.writestr(item, data)
    return dst


def test_unit_causality_and_map_mismatches(product, tmp_path):
    odd = _patched_native(product, tmp_path)
    with pytest.raises(FtlmError) as e:
        replace_component(product["FTLM"], "plant", odd, {"nonsense": "x"}, tmp_path / "x.ssp")
    msg = str(e.value)
    assert msg.startswith("cannot replace plant with Odd.fmu: ")
    assert "input tau2 has unit N but the connection carries N.m" in msg
    assert "theta1 has causality local, expected output" in msg
    assert "--map nonsense=...: component plant has no variable 'nonsense'" in msg
    assert "\n" not in msg and not (tmp_path / "x.ssp").exists()


def test_missing_fmu_and_unknown_component(product, tmp_path):
    # one clear error each
    with pytest.raises(FtlmError, match="file not found"):
        replace_component(product["FTLM"], "plant", tmp_path / "none.fmu", {}, tmp_path / "y.ssp")
    with pytest.raises(FtlmError, match="has no component 'arm'"):
        replace_component(product["FTLM"], "arm", product["RigidArm2"], {}, tmp_path / "y.ssp")


def test_map_and_save_need_replace(product, capsys):
    code, out = _run(["run", str(product["FTLM"]), "--map", "a=b", "--stop-time", "0.01", "--quiet"], capsys)
    assert code == 1 and "--map, --save and --strict need --replace" in out.err
    code, out = _run(["run", str(product["FTLM"]), "--replace", "plant", "--quiet"], capsys)
    assert code == 1 and "expected COMPONENT=PATH.fmu" in out.err


def test_replaced_ssp_is_self_contained(product, tmp_path):
    # the 17 of RIGID_ARM_LACKS but the deadzone b_l1, b_l2, b_r1, b_r2, which RIGID_ARM_MAP maps
    with pytest.warns(UserWarning, match="dropped 13 parameters bound for plant that RigidArm2.fmu does not have"):
        saved = replace_component(product["FTLM"], "plant", product["RigidArm2"], RIGID_ARM_MAP, tmp_path / "r.ssp")
    moved = tmp_path / "elsewhere" / "r.ssp"
    moved.parent.mkdir()
    shutil.copy(saved, moved)
    with SSPPackage(moved) as pkg:
        assert pkg.components["plant"].source == "resources/RigidArm2.fmu"
        assert {k.unit for k in pkg.components["plant"].connectors.values() if k.kind == "input"} == {"N.m"}


def test_two_of_ours_mapped_to_one_of_theirs_is_refused(product, tmp_path, capsys):
    # a saved SSV would hold plant.deadband_hi1 twice (1.0 and -1.0): which one an importer kept
    # would decide the run, so nothing is written and one line names both mappings
    saved = tmp_path / "twice.ssp"
    args = [a for k, v in RIGID_ARM_MAP.items() if k not in ("b_l1",) for a in ("--map", f"{k}={v}")]
    code, out = _run(["run", str(product["FTLM_PSF"]), "--replace", f"plant={product['RigidArm2']}", *args,
                      "--map", "b_l1=deadband_hi1", "--save", str(saved), "--stop-time", "0.01", "--quiet",
                      "--output", str(tmp_path / "twice.csv")], capsys)
    assert code == 1
    line, = out.err.splitlines()
    assert line.startswith("ftlm: error: --map b_r1=deadband_hi1 and --map b_l1=deadband_hi1 give two of our "
                           "variables the one name 'deadband_hi1'"), line
    assert not saved.exists() and not (tmp_path / "twice.csv").exists()


def test_mapping_onto_a_name_that_another_of_ours_keeps_is_refused(product, tmp_path):
    # --map b_r1=b_l1 with the native plant: b_l1 is bound and keeps its own name
    with pytest.raises(FtlmError) as e:
        replace_component(product["FTLM"], "plant", product["FTLMPlantNative"], {"b_r1": "b_l1"},
                          tmp_path / "x.ssp")
    assert "--map b_r1=b_l1 and b_l1 (unmapped, keeps its name) give two of our variables the one name 'b_l1'" \
        in str(e.value) or "b_l1 (unmapped, keeps its name) and --map b_r1=b_l1" in str(e.value)
    assert not (tmp_path / "x.ssp").exists()


def test_one_of_ours_mapped_twice_is_refused(product, capsys):
    code, out = _run(["run", str(product["FTLM"]), "--replace", f"plant={product['RigidArm2']}",
                      "--map", "b_r1=deadband_hi1", "--map", "b_r1=deadband_hi2", "--quiet"], capsys)
    assert code == 1
    line, = out.err.splitlines()
    assert line == ("ftlm: error: --map b_r1=deadband_hi1 and --map b_r1=deadband_hi2: b_r1 is mapped twice"), line


def test_several_of_ours_left_out_is_not_a_collision():
    from ssp.replace import parse_mapping

    assert parse_mapping(["alpha1=", "alpha2=", "theta1=q1"]) == {"alpha1": "", "alpha2": "", "theta1": "q1"}
