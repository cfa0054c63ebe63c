"""``ftlm bench`` runs end to end with tiny settings and writes the documented JSON.

No assertion on speed: the benchmark reports, it does not judge.
"""
import json

from ftlm import bench
from ftlm.cli import build_parser


def test_bench_tiny_run_reports_the_fmu_costs_and_the_targets(tmp_path, built_products):
    ssp_dir = built_products["FTLM"].parent
    out = tmp_path / "bench"
    lines = []
    res = bench.run_bench(out_dir=out, repeats=1, stop_time=0.02, ssp_dir=ssp_dir,
                          tools=("ftlm_run", "fmu_cost"), systems=("fixed_time", "fixed_time_native"),
                          ssp_paths={"fixed_time_native": tmp_path / "absent" / "FTLM_native.ssp"},
                          log=lines.append)
    data = json.loads((out / "bench.json").read_text())
    assert data == json.loads(json.dumps(res))
    assert {"machine", "settings", "systems", "targets"} <= set(data)
    for key in ("cpu_model", "cpu_count", "python", "numpy", "fmpy", "pyarrow", "env", "load_average_1_5_15"):
        assert key in data["machine"]
    ft = data["systems"]["fixed_time"]
    for tool in ("ftlm_run", "ftlm_run_memory"):     # in memory: the recorded inputs of the FMU costs
        e = ft["tools"][tool]
        assert "error" not in e, e
        assert len(e["wall_s"]) == 1 and e["median_wall_s"] > 0 and e["median_run_s"] > 0
        assert len(e["load_1min"]) == 1
    cost = ft["fmu_cost"]
    assert "error" not in cost, cost
    assert set(cost["components"]) == {"reference", "controller", "plant"}
    for comp in cost["components"].values():
        assert comp["steps"] == 20 and comp["step_mean_us"] > 0 and comp["calls"] == "raw"
        assert comp["doStep"]["p99_us"] >= comp["doStep"]["median_us"] > 0
    assert cost["components"]["controller"]["inputs"] == 14 and cost["components"]["reference"]["inputs"] == 0
    assert cost["sum_s"] == sum(c["median_total_s"] for c in cost["components"].values())
    assert ft["ratios"]["ftlm_run_over_fmu_cost"] == ft["tools"]["ftlm_run"]["median_run_s"] / cost["sum_s"]
    # the controller's whole sample, in both discretisations, each with the parameters it set
    for key, parameters in bench.CONTROLLER_DISCRETISATIONS.items():
        sample = ft[key]
        assert "error" not in sample, sample
        assert sample["calls"] == "fmpy" and sample["outputs"] == 2 and sample["model"] == "FixedTimeController"
        assert sample["parameters"] == parameters and sample["sample"]["median_us"] > 0
    assert ft["controller_sample_fmpy"]["parameters"]["discretisation_1"] == 1
    assert ft["controller_sample_fmpy_explicit"]["parameters"]["discretisation_1"] == 0
    # an SSP that was not built is a row saying so, and its targets are not judged
    assert "not built" in data["systems"]["fixed_time_native"]["not_built"]
    targets = {t["name"]: t for t in data["targets"]}
    assert set(targets) == set(bench.TARGETS)
    # measured, but not judged: the targets are stated for 20 s at 1 ms
    assert targets["pythonfmu_run_over_fmu_cost"]["value"] > 0 and targets["pythonfmu_run_over_fmu_cost"]["ok"] is None
    assert "not judged" in targets["pythonfmu_run_over_fmu_cost"]["note"]
    assert targets["native_run_wall_s"]["ok"] is None and "not built" in targets["native_run_wall_s"]["note"]
    md = (out / "bench.md").read_text()
    assert "| system | route |" in md and "not built" in md and "Targets" in md
    for label in bench.CONTROLLER_DISCRETISATION_LABEL.values():
        assert f"controller (tau only; {label})" in md
    for name in bench.TARGETS:
        assert name in md
    assert any("FMU cost" in line for line in lines)          # progress lines


def test_bench_subcommand_is_registered():
    args = build_parser().parse_args(["bench", "--quick", "--repeats", "2", "--ssp", "fixed_time_native=x.ssp"])
    assert args.command == "bench" and args.quick and args.repeats == 2
    assert dict(args.ssp) == {"fixed_time_native": __import__("pathlib").Path("x.ssp")}


def test_targets_are_judged_only_for_the_stated_span():
    """_targets on a synthetic result: judged at 20 s / 1 ms, reported but not judged otherwise."""
    def result(stop_time):
        native = {"ssp": "FTLM_native.ssp", "tools": {"ftlm_run": {"median_wall_s": 0.19, "median_run_s": 0.15,
                                                                   "load_1min": [1.0]}},
                  "ratios": {"libcosim_over_ftlm_run": 0.9}, "controller_sample_fmpy":
                  {"model": "FixedTimeControllerNative", "sample": {"median_us": 4.5}, "load_1min": [1.0]}}
        return {"settings": {"stop_time": stop_time, "step_size": 1e-3},
                "systems": {"fixed_time": {"not_built": "FTLM.ssp not built"}, "fixed_time_native": native}}

    judged = {t["name"]: t for t in bench._targets(result(20.0))}
    assert judged["native_run_wall_s"]["ok"] is True and judged["native_run_stepping_s"]["ok"] is True
    assert judged["native_libcosim_over_ftlm_run"]["ok"] is False
    assert judged["native_controller_sample_median_us"]["ok"] is True
    assert judged["pythonfmu_run_over_fmu_cost"]["ok"] is None and "not built" in judged["pythonfmu_run_over_fmu_cost"]["note"]
    short = {t["name"]: t for t in bench._targets(result(1.0))}
    assert short["native_run_wall_s"]["value"] == 0.19 and short["native_run_wall_s"]["ok"] is None
    assert "not judged" in short["native_run_wall_s"]["note"]
    assert short["native_controller_sample_median_us"]["ok"] is True      # a per-sample figure: any span


def test_bench_lockstep_from_c_and_the_foreign_tools_on_the_ssp_as_built(tmp_path, built_products):
    """fmpy and libcosim run the fixed-time SSP as built (it binds the FMUs' start values), the whole
    span, and are compared with ftlm run of that same SSP; the lockstep row comes from C."""
    import pytest

    if "FTLM_native" not in built_products:
        pytest.skip("the native FMUs need a C compiler")
    out = tmp_path / "bench"
    res = bench.run_bench(out_dir=out, repeats=1, stop_time=0.02, ssp_dir=built_products["FTLM"].parent,
                          tools=("fmu_lockstep", "fmpy", "libcosim"), systems=("fixed_time_native",),
                          log=lambda msg: None)
    nat = res["systems"]["fixed_time_native"]
    assert nat["foreign_ssp"] == str(built_products["FTLM_native"]) and nat["ssp"] != nat["foreign_ssp"]
    for tool in ("fmu_lockstep", "fmpy", "libcosim"):
        assert "error" not in nat["tools"][tool], nat["tools"][tool]
        assert nat["tools"][tool]["stop_time"] == 0.02
    assert nat["tools"]["fmu_lockstep"]["median_run_s"] > 0
    for key in ("ftlm_run_as_foreign", "ftlm_run_memory_as_foreign"):
        assert nat[key]["stop_time"] == 0.02 and nat[key]["median_wall_s"] > 0
    ratios = nat["ratios"]
    assert ratios["libcosim_over_ftlm_run"] == (nat["tools"]["libcosim"]["median_wall_s"]
                                                / nat["ftlm_run_as_foreign"]["median_wall_s"])
    assert "the SSP as built" in (out / "bench.md").read_text()


def test_a_failed_in_memory_run_leaves_the_lockstep_a_row_saying_why(tmp_path, monkeypatch):
    """Without the recorded run (ftlm run in memory failed) the lockstep cannot replay its inputs:
    its entry says so, with the span, instead of the benchmark stopping."""
    measured = []

    def failed_measure(tool, *args, **kwargs):   # writes no record, as a failed run does not
        measured.append(tool)
        return {"error": "exit code 1", "wall_s": [], "median_wall_s": None, "load_1min": []}

    monkeypatch.setattr(bench, "_measure", failed_measure)
    monkeypatch.setattr(bench, "_ratios", lambda sysres: None)
    sysres = {"tools": {}}
    bench._bench_system("fixed_time_native", tmp_path / "x.ssp", tmp_path / "x.ssp", sysres,
                        ["fmu_lockstep"], 2.0, 1e-3, 1, tmp_path, 10, lambda *a: None)
    assert measured == ["ftlm_run_memory"]
    entry = sysres["tools"]["fmu_lockstep"]
    assert entry["stop_time"] == 2.0 and "no recorded run" in entry["error"]
