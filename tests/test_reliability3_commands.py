"""Every command as safe as ``ftlm run`` (docs/reliability.md, section 7): targets checked,
numbers checked before any work, previous results kept, partial names of our own, any path.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.util import read_csv
from hypothesis import given, settings
from hypothesis import strategies as st

from ftlm import host_env
from ftlm.cli import main
from ftlm_io import options
from ftlm_io.errors import FtlmError
from ssp_fixtures import test_fmus  # noqa: F401
from test_reliability2_output import chain, one_error_line

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _ftlm(*args, **kw):
    """``ftlm`` in a subprocess (its argv may hold any bytes)."""
    return subprocess.run([sys.executable, "-m", "ftlm.cli", *args], stdout=kw.pop("stdout", subprocess.PIPE),
                          stderr=subprocess.PIPE, cwd=ROOT, timeout=300, env={**os.environ, **kw.pop("env", {})})


# -- study: targets and numbers before any run ---------------------------------------------------
def test_study_report_onto_an_input_ssp_is_refused_before_any_run(tmp_path, built_products, capsys):
    build = built_products["FTLM"].parent
    before = built_products["FTLM"].read_bytes()
    line = one_error_line(capsys, main(["study", "robustness", "--build-dir", str(build), "--output",
                                        str(tmp_path / "out"), "--report", str(build / "FTLM.ssp"), "--quiet"]))
    assert "FTLM.ssp: is an input of this command" in line and "study report" in line
    assert built_products["FTLM"].read_bytes() == before and not (tmp_path / "out").exists()


@pytest.mark.parametrize("args, message", [
    (["--step-sizes", "1e-300"], "--step-sizes 1e-300: step size 1e-300 s over 20 s is 2e+301 steps, more than 1e+10"),
    (["--step-sizes", "0.001", "nan"], "--step-sizes nan: step size nan must be a finite number"),
    (["--step-sizes", "-0.001"], "--step-sizes -0.001: step size must be a positive number, got -0.001"),
    (["--stop-time", "-1"], "--stop-time -1.0: stop time -1.0 must be greater than the start time 0.0"),
    (["--workers", "0"], "--workers 0: workers must be a whole number >= 1, got 0"),
    (["--stop-time", "1e6"], "a run would hold about 416 GB in memory (4000000000 steps x 13 values), more than "
                             "the limit of 20 GB: choose a larger step size or a shorter run"),
])
def test_study_numbers_are_refused_before_any_run(tmp_path, built_products, capsys, args, message):
    # --step-sizes 1e-300 used to exit 0 and publish "completes at no step size"
    out = tmp_path / "out"
    line = one_error_line(capsys, main(["study", "robustness", "--build-dir", str(built_products["FTLM"].parent),
                                        "--output", str(out), "--quiet", *args]))
    assert line == f"ftlm: error: {message}" or message in line, line
    assert not out.exists()


def test_a_sweep_whose_runs_would_not_fit_in_memory_is_refused_before_any_run(tmp_path, built_products, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(f'ssp = "{built_products["FTLM"].as_posix()}"\nstop_time = 1e6\n[grid]\n"plant.m_payload" = [0.0]\n'
                    f'[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    line = one_error_line(capsys, main(["sweep", str(spec), "--quiet"]))
    assert "s.toml: FTLM.ssp: a run would hold about 104 GB in memory (1000000000 steps x 13 values)" in line
    assert "--force" not in line and not (tmp_path / "out").exists()


# -- bench: numbers first, the last good bench kept -------------------------------------------------
@pytest.mark.parametrize("args, message", [
    (["--stop-time", "-1"], "--stop-time -1.0: stop time -1.0 must be greater than the start time 0.0"),
    (["--stop-time", "0"], "--stop-time 0.0: stop time 0.0 must be greater than the start time 0.0"),
    (["--stop-time", "nan"], "--stop-time nan: stop time nan must be a finite number"),
    (["--step-size", "1e-300"], "--step-size 1e-300: step size 1e-300 s over 20 s is 2e+301 steps"),
    (["--repeats", "0"], "--repeats 0: repeats must be a whole number >= 1, got 0"),
])
def test_bench_numbers_are_refused_and_the_previous_bench_is_kept(tmp_path, capsys, args, message):
    out = tmp_path / "bench"
    out.mkdir()
    (out / "bench.json").write_text('{"good": true}\n')
    line = one_error_line(capsys, main(["bench", "--output-dir", str(out), "--ssp-dir", str(tmp_path), *args]))
    assert message in line
    assert (out / "bench.json").read_text() == '{"good": true}\n' and sorted(os.listdir(out)) == ["bench.json"]


def test_bench_whose_every_measurement_fails_keeps_the_previous_bench(tmp_path, test_fmus):
    from ftlm.bench import run_bench

    ssps = tmp_path / "ssps"
    ssps.mkdir()
    chain(ssps, test_fmus, name="FTLM.ssp")
    out = tmp_path / "bench"
    out.mkdir()
    (out / "bench.json").write_text('{"good": true}\n')
    (out / "bench.md").write_text("good\n")
    with pytest.raises(FtlmError, match=r"every measurement failed .*bench.json and bench.md are unchanged"):
        run_bench(out_dir=out, ssp_dir=ssps, systems=("fixed_time",), tools=("ftlm_run",), repeats=1,
                  stop_time=0.05, step_size=0.01, timeout=1e-3, log=lambda message: None)
    assert (out / "bench.json").read_text() == '{"good": true}\n' and (out / "bench.md").read_text() == "good\n"


def test_bench_onto_an_input_is_refused(tmp_path, capsys):
    line = one_error_line(capsys, main(["bench", "--output-dir", str(tmp_path), "--ssp-dir", str(tmp_path)]))
    assert "is an input of this command" in line


# -- partial names that cannot collide with a user's file -------------------------------------------
def test_partial_rows_never_touch_a_users_file_named_like_an_old_partial(tmp_path, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    mine = tmp_path / "keep.partial.csv"
    mine.write_text("an earlier result of mine\n")
    my_lock = tmp_path / ".keep.csv.lock"                          # a lock file of the user's own tool
    my_lock.write_text("held by my script\n")
    out = tmp_path / "keep.csv"
    assert main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out)]) == 0
    assert mine.read_text() == "an earlier result of mine\n"      # was deleted without a word
    assert my_lock.read_text() == "held by my script\n"           # was truncated, then removed
    line = one_error_line(capsys, main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out),
                                        "--set", "integ.fail_at=0.305"]))
    assert "partial result kept in" in line and "keep.ftlm-partial.csv" in line
    assert mine.read_text() == "an earlier result of mine\n"
    assert len(read_csv(tmp_path / "keep.ftlm-partial.csv")) == 31
    assert main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out)]) == 0
    assert not (tmp_path / "keep.ftlm-partial.csv").exists() and mine.exists()   # ours, outdated: removed


def test_a_result_may_not_take_a_partial_name(tmp_path, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    line = one_error_line(capsys, main(["run", str(ssp), "--quiet", "--output", str(tmp_path / "x.ftlm-partial.csv")]))
    assert "names with .ftlm-partial are where ftlm keeps the rows of failed runs" in line
    assert not (tmp_path / "x.ftlm-partial.csv").exists()
    line = one_error_line(capsys, main(["run", str(ssp), "--quiet", "--output", str(tmp_path / ".y.csv.ftlm-lock")]))
    assert "names ending in .ftlm-lock are ftlm's lock files" in line


def test_a_legal_249_character_output_name_works_and_its_partial_fits(tmp_path, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    out = tmp_path / ("r" * 245 + ".csv")
    assert main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out)]) == 0
    assert len(read_csv(out)) == 101
    line = one_error_line(capsys, main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out),
                                        "--set", "integ.fail_at=0.305"]))
    partial = [p for p in tmp_path.iterdir() if p.name.endswith(".ftlm-partial.csv")]
    assert len(partial) == 1 and len(partial[0].name) <= 255 and "~" in partial[0].name
    assert partial[0].name in line and len(read_csv(partial[0])) == 31
    assert len(read_csv(out)) == 101                              # the good result kept
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["chain.ssp", out.name, partial[0].name])


# -- the output's size: estimated before the run, refused above the limit unless --force ----------
def test_a_run_of_ten_billion_steps_is_refused_with_an_estimate(tmp_path, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    out = tmp_path / "r.csv"
    line = one_error_line(capsys, main(["run", str(ssp), "--quiet", "--output", str(out),
                                        "--stop-time", "1e5", "--step-size", "1e-5"]))
    assert "the result would be about" in line and "TB written (csv): 10000000000 steps x" in line
    assert "give --force to run anyway" in line and not out.exists()


def test_force_runs_past_the_size_limit(tmp_path, test_fmus, capsys, monkeypatch):
    monkeypatch.setattr(options, "MAX_OUTPUT_BYTES", 1000)
    ssp = chain(tmp_path, test_fmus)
    out = tmp_path / "r.csv"
    line = one_error_line(capsys, main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out)]))
    assert "more than the limit of 1000 bytes" in line and not out.exists()
    assert main(["run", str(ssp), "--step-size", "0.01", "--quiet", "--output", str(out), "--force"]) == 0
    assert len(read_csv(out)) == 101


# -- paths that are not UTF-8 -----------------------------------------------------------------------
def test_a_non_utf8_path_works_and_leaves_no_lock(tmp_path, test_fmus, built_products):
    folder = os.fsencode(tmp_path) + b"/d\xff"
    os.mkdir(folder)
    ssp = chain(tmp_path, test_fmus)
    os.rename(ssp, folder + b"/S.ssp")
    done = _ftlm("run", folder + b"/S.ssp", "--step-size", "0.01", "--quiet")
    assert done.returncode == 0, done.stderr
    assert sorted(os.listdir(folder)) == [b"S.csv", b"S.ssp"]     # was refused, and left a stale lock
    assert len(read_csv(os.fsdecode(folder + b"/S.csv"))) == 101
    # printed as its bytes, also where standard output would refuse them (a strict UTF-8 locale)
    shown = _ftlm("info", folder + b"/S.ssp", env={"PYTHONIOENCODING": "utf-8:strict"})
    assert shown.returncode == 0 and shown.stdout.startswith(b"SSP " + folder + b"/S.ssp: system"), shown.stderr
    missing = _ftlm("run", folder + b"/missing.ssp", "--quiet")
    assert missing.returncode == 1 and b"d\\udcff/missing.ssp" in missing.stderr, missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1
    # a sweep into such a folder (pyarrow refused the path of runs.parquet)
    spec = tmp_path / "s.toml"
    spec.write_text(f'ssp = "{built_products["FTLM"].as_posix()}"\nstop_time = 0.02\n'
                    '[grid]\n"plant.m_payload" = [0.0, 0.1]\n')
    swept = _ftlm("sweep", str(spec), "--output", folder + b"/out", "--workers", "1", "--quiet")
    assert swept.returncode == 0, swept.stderr
    assert sorted(os.listdir(folder + b"/out")) == [b"boxplots.png", b"runs.csv", b"runs.parquet", b"summary.md"]


# -- a broken stdout pipe ------------------------------------------------------------------------
def test_a_broken_stdout_pipe_is_a_quiet_exit_with_sigpipes_status(tmp_path, test_fmus):
    ssp = chain(tmp_path, test_fmus)
    read_end, write_end = os.pipe()
    os.close(read_end)   # the reader went away (ftlm info X | head, head done)
    try:
        done = _ftlm("info", str(ssp), stdout=write_end)
    finally:
        os.close(write_end)
    assert done.returncode == 141 and done.stderr == b"", done.stderr   # was "[Errno 32] Broken pipe", 1


# -- seeds ----------------------------------------------------------------------------------------
def test_seeds_are_used_whole_and_negative_seeds_refused():
    from ftlm_batch.spec import Distribution, parse_spec

    d = Distribution("plant.m_payload", "uniform", {"low": 0.0, "high": 1.0})
    assert d.draw(2 ** 32, 0) != d.draw(0, 0)          # were the same draw (reduced mod 2^32)
    assert d.draw(2 ** 64 + 5, 3) != d.draw(5, 3)
    assert d.draw(7, 1) == d.draw(7, 1)
    with pytest.raises(FtlmError, match=r"spec: seed: must be a whole number >= 0, got -1"):
        parse_spec({"ssp": "build/FTLM.ssp", "seed": -1})


# -- host-env: safe to eval for any path ----------------------------------------------------------
def test_host_env_output_is_safe_to_eval_for_any_path(tmp_path):
    marker = tmp_path / "ran"
    python = f"/opt/py\ntouch {marker}\n"                         # a newline in the interpreter's path
    env = host_env.HostEnvironment(python, "3.11.7", Path("/o p/it's:x/libpython3.11.so"),
                                   {"PYTHONHOME": "/h$(touch " + str(marker) + ")", "PYTHONPATH": "/s\n`id`"})
    script = "\n".join(host_env.shell_lines(env))
    shown = subprocess.run(["sh", "-c", f'eval "$(cat)"\nprintf "%s|" "$LD_PRELOAD" "$PYTHONHOME" "$PYTHONPATH"'],
                           input=script, env={"PATH": os.environ["PATH"]}, capture_output=True, text=True, check=True)
    assert not marker.exists(), script                               # the comment ran the rest of the line
    assert shown.stdout == f"/o p/it's:x/libpython3.11.so|/h$(touch {marker})|/s\n`id`|"
    first = script.splitlines()[0]
    assert first.startswith("# ") and "/opt/py\\ntouch" in first                 # escaped, on one line


def test_host_env_warns_where_a_path_cannot_be_expressed():
    env = host_env.HostEnvironment("python", "3.11.7", Path("/o p/lib.so"),
                                   {"PYTHONHOME": "/h", "PYTHONPATH": "/a:b:/c"}, {"PYTHONPATH": ("/a:b", "/c")})
    warnings = host_env.shell_warnings(env)
    assert len(warnings) == 2
    assert warnings[0].startswith("LD_PRELOAD: the path '/o p/lib.so' holds ' ', which ld.so reads as a separator")
    assert warnings[1].startswith("PYTHONPATH: the path '/a:b' holds ':', which Python reads as a separator")
    plain = host_env.HostEnvironment("python", "3.11.7", Path("/o/lib.so"), {"PYTHONHOME": "/h"})
    assert host_env.shell_warnings(plain) == []


# -- --replace: no scratch file left, the user's files named ---------------------------------------
def _edited_fmu(source: Path, target: Path, description=None, extra=()):
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml" and description:
                data = description(data)
            zout.writestr(info, data)
        for name, data in extra:
            zout.writestr(name, data)
    return target


def test_refused_replace_leaves_no_scratch_file_and_names_the_users_files(tmp_path, sandbox, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    evil = _edited_fmu(test_fmus["Gain"], tmp_path / "Evil.fmu", extra=[("../../evil.txt", b"x")])
    line = one_error_line(capsys, main(["run", str(ssp), "--quiet", "--replace", f"gain={evil}",
                                        "--save", str(tmp_path / "saved.ssp")]))
    assert "chain.ssp with gain replaced by Evil.fmu" in line and "path traversal rejected" in line
    assert "ftlm-replaced" not in line and not (tmp_path / "saved.ssp").exists()
    # sandbox: nothing is left in the temporary folder


def test_replace_with_an_fmi1_fmu_says_so(tmp_path, test_fmus, capsys):
    ssp = chain(tmp_path, test_fmus)
    old = _edited_fmu(test_fmus["Gain"], tmp_path / "Old.fmu",
                      description=lambda d: d.replace(b'fmiVersion="2.0"', b'fmiVersion="1.0"', 1))
    line = one_error_line(capsys, main(["run", str(ssp), "--quiet", "--replace", f"gain={old}"]))
    assert "Old.fmu: FMI 1.0 FMU (fmiVersion '1.0' in modelDescription.xml); only FMI 2.0 and 3.0" in line
    assert "NoneType" not in line


# -- the one numeric check, on any numbers ------------------------------------------------------
_NUMBERS = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(2 ** 70), 2 ** 70) | st.none()


@settings(max_examples=60, deadline=None, derandomize=True)
@given(stop=_NUMBERS, step=_NUMBERS, repeats=st.integers(-3, 3) | st.none(), columns=st.integers(0, 100))
def test_check_numbers_returns_a_bounded_estimate_or_one_line_naming_the_option(stop, step, repeats, columns):
    try:
        estimate = options.check_numbers(start_time=0.0, stop_time=stop, step_size=step, repeats=repeats,
                                         values_per_step=columns)
    except FtlmError as e:
        text = str(e)
        assert "\n" not in text
        assert text.startswith(("--stop-time ", "--step-size ", "--repeats ")), text
        return
    # accepted: every given number was usable and the run is bounded
    assert stop is None or (math.isfinite(stop) and stop > 0)
    assert step is None or (math.isfinite(step) and step > 0)
    assert repeats is None or repeats >= 1
    assert estimate.steps <= options.MAX_STEPS and estimate.output_bytes <= options.MAX_OUTPUT_BYTES
    if stop is not None and step is not None:
        assert estimate.steps >= 1 and estimate.steps == pytest.approx(stop / step, abs=1)


def test_a_sweep_presets_report_target_is_checked_before_any_run(tmp_path, built_products, capsys):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.md"
    victim.write_text("precious\n")
    (out / "settling.md").symlink_to(victim)
    line = one_error_line(capsys, main(["sweep", "--preset", "settling", "--build-dir",
                                        str(built_products["FTLM"].parent), "--output", str(out), "--points", "2",
                                        "--stop-time", "0.05", "--quiet"]))
    assert "settling.md: is a symbolic link: the sweep report is not written through it" in line
    assert victim.read_text() == "precious\n" and sorted(p.name for p in out.iterdir()) == ["settling.md"]
