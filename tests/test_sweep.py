"""ftlm sweep: spec parsing, seeded draws, local pool (failure, timeout, resume), Dask LocalCluster, preset.

Tiny sweeps only (2-4 runs of 0.2-0.3 s simulated).
"""
from __future__ import annotations

import csv
import math
import textwrap
from pathlib import Path

import pytest

from ftlm.cli import main
from ftlm_io.errors import FtlmError
from ftlm_batch.sweep import read_rows, run_sweep
from ftlm_batch.spec import expand_runs, load_spec, parse_spec, validate_names


@pytest.fixture(scope="module")
def build(built_products):
    """The folder ``ftlm build`` wrote (the session's build: the sweeps only read it)."""
    return built_products["FTLM"].parent


def _spec(tmp_path, build, body, name="spec.toml", ssp=None):
    ssp = ssp or f'"{(build / "FTLM.ssp").as_posix()}"'
    text = f"ssp = {ssp}\nparameter_set = \"paper-simulation\"\nstop_time = 0.2\nstep_size = 0.001\nseed = 1\n"
    text += textwrap.dedent(body)
    if "[output]" not in text:
        text += f'\n[output]\npath = "{(tmp_path / "out").as_posix()}"\n'
    p = tmp_path / name
    p.write_text(text)
    return p


def _csv_rows(folder):
    with open(Path(folder) / "runs.csv", newline="") as f:
        return list(csv.DictReader(f))


# -- spec -----------------------------------------------------------------------------------
def test_unknown_distribution_is_one_line_naming_key(tmp_path, build, capsys):
    p = _spec(tmp_path, build, """
        samples = 2
        [random]
        "plant.b_r1" = { dist = "foo", low = 0.5, high = 1.5 }
    """)
    assert main(["sweep", str(p)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith("ftlm: error: spec.toml: [random] plant.b_r1: unknown distribution 'foo'")
    assert not (tmp_path / "out").exists()   # nothing ran


def test_issue_name_plant_b_r_lists_the_per_joint_names(tmp_path, build):
    p = _spec(tmp_path, build, """
        samples = 2
        [random]
        "plant.b_r" = { dist = "uniform", low = 0.5, high = 1.5 }
    """)
    spec = load_spec(p)
    with pytest.raises(FtlmError, match=r"\[random\] plant.b_r: .*no parameter 'b_r' \(per joint: plant.b_r1, plant.b_r2\)"):
        validate_names(spec)


@pytest.mark.parametrize("body, message", [
    ("bogus = 1\n", "unknown key(s) bogus"),
    ("samples = 3\n", "[random] is empty"),
    ("[grid]\n\"plant.Ks2\" = []\n", "[grid] plant.Ks2: expected a non-empty list"),
    ("samples = 1\n[random]\n\"plant.Ks2\" = { dist = \"uniform\", low = 2, high = 1 }\n", "needs low < high"),
    ("samples = 1\n[random]\n\"plant.Ks2\" = { dist = \"normal\", mean = 2 }\n", "needs std"),
    ("[grid]\nKs2 = [1.0]\n", "expected 'component.variable'"),
])
def test_spec_errors(tmp_path, build, body, message):
    with pytest.raises(FtlmError) as e:
        load_spec(_spec(tmp_path, build, body))
    assert message in str(e.value)


def test_unknown_component_or_non_parameter_is_an_error_before_running(tmp_path, build):
    for key, msg in (("robot.Ks2", "no component 'robot'"), ("plant.theta1", "is not a parameter")):
        spec = load_spec(_spec(tmp_path, build, f'[grid]\n"{key}" = [1.0]\n'))
        with pytest.raises(FtlmError, match=msg):
            run_sweep(spec, quiet=True)
        assert not (tmp_path / "out" / "runs.csv").exists()


def test_draws_are_seeded_and_prefix_stable(tmp_path):
    ssp = tmp_path / "x.ssp"
    ssp.write_bytes(b"model, first build")
    base = {"ssp": str(ssp), "seed": 7, "grid": {"plant.Ks2": [2.0, 3.0]},
            "random": {"plant.b_r1": {"dist": "uniform", "low": 0.5, "high": 1.5},
                       "plant.m_payload": {"dist": "choice", "values": [0.0, 0.1, 0.2]},
                       "plant.substeps": {"dist": "randint", "low": 1, "high": 4}}}
    a = expand_runs(parse_spec({**base, "samples": 3}))
    b = expand_runs(parse_spec({**base, "samples": 3}))
    c = expand_runs(parse_spec({**base, "samples": 5}))
    d = expand_runs(parse_spec({**base, "samples": 3, "seed": 8}))
    assert len(a) == 2 * 3 and len(c) == 2 * 5
    assert [r.values for r in a] == [r.values for r in b]
    assert [r.run_id for r in a] == [r.run_id for r in b]
    assert [r.values for r in a[:3]] == [r.values for r in c[:3]]        # more samples: same first draws
    assert [r.values for r in a] != [r.values for r in d]
    for r in a:
        assert 0.5 <= r.values["plant.b_r1"] <= 1.5
        assert r.values["plant.m_payload"] in (0.0, 0.1, 0.2)
        assert isinstance(r.values["plant.substeps"], int) and 1 <= r.values["plant.substeps"] <= 4
    assert len({r.run_id for r in a}) == len(a)
    # a rebuilt model (other bytes in the SSP) gets new run ids: no stale result is reused
    ssp.write_bytes(b"model, second build")
    rebuilt = expand_runs(parse_spec({**base, "samples": 3}))
    assert [r.values for r in rebuilt] == [r.values for r in a]
    assert not {r.run_id for r in rebuilt} & {r.run_id for r in a}


# -- local pool -----------------------------------------------------------------------------
def test_local_sweep_survives_failure_and_resumes(tmp_path, build):
    # theta1_0 = 1 rad starts outside the barrier k_b_1 = 0.6 rad: an injected failing run
    p = _spec(tmp_path, build, """
        samples = 1
        [grid]
        "plant.theta1_0" = [0.0, 1.0]
        [random]
        "plant.b_r1" = { dist = "uniform", low = 0.5, high = 1.5 }
    """)
    spec = load_spec(p)
    report = run_sweep(spec, workers=2, quiet=True)
    rows = {r["plant.theta1_0"]: r for r in read_rows(spec.output)}
    assert report.counts == {"ok": 1, "failed": 1, "timeout": 0}
    assert rows[0.0]["status"] == "ok" and rows[0.0]["error"] is None
    assert rows[1.0]["status"] == "failed" and "barrier" in rows[1.0]["error"]
    ok = rows[0.0]
    assert math.isfinite(ok["tracking_error_max_deg_1"]) and ok["tracking_error_max_deg_1"] > 0
    assert ok["barrier_margin_min_rad_1"] > 0 and ok["wall_time_s"] > 0

    import pyarrow.parquet as pq
    table = pq.read_table(spec.output / "runs.parquet").to_pylist()
    assert [r["run_id"] for r in table] == [r["run_id"] for r in read_rows(spec.output)]
    assert table[0]["tracking_error_max_deg_1"] == ok["tracking_error_max_deg_1"]   # same float
    summary = (spec.output / "summary.md").read_text()
    assert "## FTLM" in summary and "runs: 2 (ok 1, failed 1, timeout 0)" in summary
    assert (spec.output / "boxplots.png").stat().st_size > 0

    again = run_sweep(load_spec(p), workers=2, quiet=True)
    assert again.skipped == 2 and again.counts == {"ok": 0, "failed": 0, "timeout": 0}
    _csv_rows_before = _csv_rows(spec.output)
    assert len(_csv_rows_before) == 2

    retry = run_sweep(load_spec(p), workers=1, quiet=True, retry_failed=True)
    assert retry.skipped == 1 and retry.counts["failed"] == 1
    after = _csv_rows(spec.output)
    assert len(after) == 3                                   # append-only: the retry's row is added
    assert after[:2] == _csv_rows_before and after[2]["run_id"] == rows[1.0]["run_id"]
    assert len(read_rows(spec.output)) == 2                  # read_rows: the last row per run id
    assert {r["run_id"]: r["tracking_error_max_deg_1"] for r in after if r["status"] == "ok"} == \
        {ok["run_id"]: repr(ok["tracking_error_max_deg_1"])}


def test_metrics_use_the_plants_true_state_on_the_rig(build):
    """On a plant with sensor models (virtual-rig: quantised angles, noisy deflections) the sweep's
    metrics are those of the true state, as in ftlm compare, not of the measured outputs."""
    import numpy as np

    from ftlm_analysis.metrics import run_metrics
    from ftlm_batch.sweep import execute
    from ftlm_cosim.master import simulate

    ssp = build / "FTLM_PSF.ssp"
    task = {"run_id": "rig", "ssp_key": ssp.name, "stop_time": 0.3, "step_size": 1e-3,
            "parameter_set": "virtual-rig", "overrides": {}, "k_b": [0.5, 0.4], "band_deg": 0.5}
    row = execute(task, str(ssp))
    assert row["status"] == "ok", row["error"]
    r = simulate(ssp, stop_time=0.3, parameter_set="virtual-rig", progress=False)
    col = {c: r.data[:, i] for i, c in enumerate(r.columns)}
    pair = lambda f: np.vstack([col[f.format(1)], col[f.format(2)]])
    expected = {kind: run_metrics(col["time"], pair(f"plant.theta{{}}{kind}"), pair("reference.theta{}_ref"),
                                  pair("reference.dtheta{}_ref"), pair(f"plant.alpha{{}}{kind}"),
                                  pair("controller.tau{}"), k_b=[0.5, 0.4])
                for kind in ("_true", "")}
    for key in ("vibration_max_deg", "tracking_error_max_deg"):
        assert [row[f"{key}_1"], row[f"{key}_2"]] == expected["_true"][key], key
    assert expected["_true"]["vibration_max_deg"] != expected[""]["vibration_max_deg"]   # noise differs


def test_hung_run_times_out_and_its_worker_is_replaced(tmp_path, build):
    # substeps = 200000 makes one 0.2 s run take minutes: a "hung" run; one worker, so the
    # second run can only finish if the killed worker was replaced
    p = _spec(tmp_path, build, """
        [grid]
        "plant.substeps" = [200000, 1]
    """)
    report = run_sweep(load_spec(p), workers=1, timeout=3.0, quiet=True)
    rows = {r["plant.substeps"]: r for r in read_rows(tmp_path / "out")}
    assert rows[200000]["status"] == "timeout" and "killed" in rows[200000]["error"]
    assert rows[1]["status"] == "ok"
    assert report.counts == {"ok": 1, "failed": 0, "timeout": 1}


# -- Dask -------------------------------------------------------------------------------------
def test_dask_local_cluster_gives_the_same_rows_as_the_local_pool(tmp_path, build, monkeypatch):
    from distributed import Client, LocalCluster

    scratch = tmp_path / "tmp"   # the Dask worker processes' temporary files (TMPDIR)
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))

    ssps = f'["{(build / "FTLM.ssp").as_posix()}", "{(build / "FTLM_PSF.ssp").as_posix()}"]'
    body = """
        [grid]
        "plant.theta1_0" = [0.05, 1.0]
    """
    local = load_spec(_spec(tmp_path, build, body + f'[output]\npath = "{(tmp_path / "local").as_posix()}"\n',
                            "a.toml", ssps))
    run_sweep(local, workers=2, quiet=True)
    dask_spec = load_spec(_spec(tmp_path, build, body + f'[output]\npath = "{(tmp_path / "dask").as_posix()}"\n',
                                "b.toml", ssps))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        report = run_sweep(dask_spec, scheduler=client, quiet=True)
        workers = {r["worker"] for r in report.rows}
    assert report.counts == {"ok": 3, "failed": 1, "timeout": 0}   # FTLM with theta1_0 = 1 rad fails
    assert list(scratch.iterdir()) == []   # the workers removed their SSP copies and extractions on exit
    a, b = read_rows(tmp_path / "local"), read_rows(tmp_path / "dask")
    assert len(workers) >= 1
    assert [r["run_id"] for r in a] == [r["run_id"] for r in b]
    for ra, rb in zip(a, b):
        assert ra["status"] == rb["status"]
        for k, v in ra.items():
            if k.endswith(("_1", "_2")) and isinstance(v, float):
                assert v == rb[k] or (math.isnan(v) and math.isnan(rb[k])), k   # bit-identical floats


# -- settling preset ----------------------------------------------------------------------------
def test_settling_preset_writes_figure_and_verdict(tmp_path, build, capsys):
    out = tmp_path / "settling"
    rc = main(["sweep", "--preset", "settling", "--build-dir", str(build), "--output", str(out),
               "--points", "2", "--stop-time", "0.3", "--workers", "2", "--quiet"])
    assert rc == 0
    rows = read_rows(out)
    assert len(rows) == 4 and {r["controller"] for r in rows} == {"FTLM", "FTLM_PSF"}
    assert sorted({r["initial_error_fraction"] for r in rows}) == [0.05, 0.95]
    r5 = [r for r in rows if r["initial_error_fraction"] == 0.05][0]
    assert r5["plant.theta1_0"] == pytest.approx(0.05 * 0.6) and r5["plant.theta2_0"] == pytest.approx(0.05 * 0.4)
    assert (out / "settling_time.png").stat().st_size > 0
    text = (out / "settling.md").read_text()
    assert "**Verdict:** " in text and "T_max = " in text


def test_settling_verdict_logic():
    from ftlm.studies.settling import verdict

    flat = {"FTLM": {"fraction": [0.1, 0.5, 0.9], "t": [1.0, 1.1, 1.2], "settled": [True] * 3, "failed": []}}
    steep = {"FTLM": {"fraction": [0.1, 0.5, 0.9], "t": [1.0, 2.0, 5.0], "settled": [True] * 3, "failed": []}}
    over = {"FTLM": {"fraction": [0.1, 0.9], "t": [1.0, 50.0], "settled": [True, True], "failed": []}}
    assert "roughly independent" in verdict(flat, 10.0, 0.5)[0] and "every ok run settled below" in verdict(flat, 10, .5)[0]
    assert "depends on" in verdict(steep, 10.0, 0.5)[0]
    assert "NOT every run" in verdict(over, 10.0, 0.5)[0]


# -- experiment settings per run -----------------------------------------------------------------
def test_coupling_and_step_size_can_be_swept(tmp_path):
    ssp = tmp_path / "x.ssp"
    ssp.write_bytes(b"model")
    base = {"ssp": str(ssp), "stop_time": 0.2, "grid": {"plant.Ks2": [2.0, 3.0]}}
    plain = expand_runs(parse_spec(base))
    runs = expand_runs(parse_spec({**base, "grid": {**base["grid"], "coupling": ["gauss-seidel", "jacobi"],
                                                     "step_size": [0.001, 0.002]}}))
    assert len(runs) == 8 and len({r.run_id for r in runs}) == 8
    assert {(r.experiment["coupling"], r.experiment["step_size"]) for r in runs} == \
        {(c, h) for c in ("gauss-seidel", "jacobi") for h in (0.001, 0.002)}
    assert all(set(r.overrides) == {"plant.Ks2"} for r in runs)   # settings are not FMU parameters
    assert all(r.setting(parse_spec(base), "coupling") in ("gauss-seidel", "jacobi") for r in runs)
    # a spec-level coupling; without one the run ids are those of a spec without the setting
    jacobi = expand_runs(parse_spec({**base, "coupling": "jacobi"}))
    assert [r.run_id for r in expand_runs(parse_spec(base))] == [r.run_id for r in plain]
    assert not {r.run_id for r in jacobi} & {r.run_id for r in plain}
    for body, message in (({"coupling": "jakobi"}, "coupling: expected one of gauss-seidel, jacobi"),
                          ({"grid": {"coupling": ["gs"]}}, "[grid] coupling: expected one of"),
                          ({"grid": {"step_size": [-1.0]}}, "[grid] step_size: must be > 0"),
                          ({"grid": {"stop_time": [1.0]}}, "or in [grid] one of parameter_set, step_size, coupling")):
        with pytest.raises(FtlmError) as e:
            parse_spec({**base, **body})
        assert message in str(e.value)


def test_a_sweep_over_the_coupling_records_failure_time_and_the_law_margin(tmp_path, build):
    # the paper's law under Jacobi coupling at 2 ms reaches its barrier at t = 0.196 s (runs of 0.2 s)
    p = _spec(tmp_path, build, """
        [grid]
        coupling = ["gauss-seidel", "jacobi"]
        step_size = [0.002]
    """)
    report = run_sweep(load_spec(p), workers=2, quiet=True)
    rows = {r["coupling"]: r for r in read_rows(tmp_path / "out")}
    assert report.counts == {"ok": 1, "failed": 1, "timeout": 0}
    gs, jacobi = rows["gauss-seidel"], rows["jacobi"]
    assert gs["status"] == "ok" and gs["step_size"] == 0.002 and gs["failure_time_s"] is None
    assert 0 < gs["barrier_margin_law_min_rad_2"] < 0.4
    # the law's f1 is the hub error for the law as written (no sensor model): the same margin
    assert gs["barrier_margin_law_min_rad_1"] == gs["barrier_margin_min_rad_1"]
    assert jacobi["status"] == "failed" and "barrier violated on joint 2" in jacobi["error"]
    assert jacobi["failure_time_s"] == pytest.approx(0.196)
