""".ci/run, CI's entry point: it runs the README's two test commands, the suite and then the long
matrices, both whatever the first gave, and fails when either fails or collects nothing. Run in a
copy of the script with stand-ins for python3, the venv's pip and python, and .ci/cross-tools that
record their calls (nothing is installed or tested)."""
from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# python3 -m venv .venv: a venv whose pip succeeds and whose python records its arguments (one a
# line, then "--") and exits with $SUITE_STATUS for the suite's step, $LONG_STATUS for the other
PYTHON3 = """#!/bin/bash
[ "$1 $2 $3" = "-m venv .venv" ] || exit 2
mkdir -p .venv/bin
printf '#!/bin/bash\\nexit 0\\n' > .venv/bin/pip
cat > .venv/bin/python <<'STUB'
#!/bin/bash
printf '%s\\n' "$@" -- >> "$CALLS"
case " $* " in *" not long "*) exit "$SUITE_STATUS";; *) exit "$LONG_STATUS";; esac
STUB
chmod +x .venv/bin/pip .venv/bin/python
"""


def _readme_test_commands() -> list[list[str]]:
    """The README's test commands (after its set-up), as argument lists."""
    text = (ROOT / "README.md").read_text()
    lines = re.findall(r"^(?:python3 -m venv .*&& )?(\.venv/bin/python -m pytest .*)$", text, re.M)
    return [shlex.split(line) for line in lines]


def _run(tmp_path, suite_status, long_status):
    clone = tmp_path / "clone"
    (clone / ".ci").mkdir(parents=True)
    shutil.copy2(ROOT / ".ci" / "run", clone / ".ci" / "run")
    (clone / ".ci" / "cross-tools").write_text("#!/bin/bash\nexit 0\n")
    (clone / ".ci" / "cross-tools").chmod(0o755)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python3").write_text(PYTHON3)
    (bin_dir / "python3").chmod(0o755)
    calls = tmp_path / "calls"
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "CALLS": str(calls), "SUITE_STATUS": str(suite_status),
           "LONG_STATUS": str(long_status)}
    done = subprocess.run(["bash", str(clone / ".ci" / "run")], env=env, capture_output=True, text=True, timeout=60)
    words = calls.read_text().splitlines() if calls.exists() else []
    runs, run = [], []
    for word in words:
        if word == "--":
            runs.append(run)
            run = []
        else:
            run.append(word)
    return done, runs


def test_the_readme_names_the_suite_and_the_long_step():
    commands = _readme_test_commands()
    assert [c[:6] for c in commands] == [[".venv/bin/python", "-m", "pytest", "-q", "-n", "auto"]] * 2
    assert [c[6:] for c in commands] == [["-m", "not long"], ["-m", "long"]]


@pytest.mark.parametrize("suite, long, expected", [(0, 0, 0), (1, 0, 1), (0, 1, 1), (1, 1, 1), (5, 0, 1), (0, 5, 1)])
def test_both_steps_run_and_both_count(tmp_path, suite, long, expected):
    done, runs = _run(tmp_path, suite, long)
    # the README's commands, with pytest's cache folder off (nothing written into the clone)
    assert runs == [c[1:] + ["-p", "no:cacheprovider"] for c in _readme_test_commands()], done.stderr
    assert done.returncode == expected, done.stderr
    if 5 in (suite, long):
        step = "the suite" if suite == 5 else "the long matrices"
        assert done.stderr.strip() == f"ci: {step}: pytest collected no tests"
