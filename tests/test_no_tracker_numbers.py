"""User-facing text never cites tracker numbers ("issue 17", "#8", "the issue's plant.b_r"): a
reader outside the project cannot look them up. Checked in README, docs, examples, the command
line's and studies' sources (their docstrings are shown in --help, their strings printed) and
every package's sources; the tests, read by developers only, are not checked."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TRACKER = re.compile(r"\bissues?(?:\s+|\s*-\s*)#?\d+|\bissue's\b|\bissues?\s+(?:item|number)\b|(?<![\w&/#])#\d+\b", re.IGNORECASE)
SUFFIXES = {".py", ".md", ".toml", ".txt", ".c", ".h", ".cfg", ".ini", ".xml", ".json"}
FOLDERS = ("docs", "examples", "ftlm", "ftlm_analysis", "ftlm_batch", "ftlm_cosim", "ftlm_io", "ftlm_plant", "ssp", "bench",
           "ftlm_controller", "fmu_src", "ftlm_native")
# Files of another engineer's concern, cleaned there: remove an entry once its citation is gone
# (the test fails on an entry that no longer cites one, so the list only shrinks).
PENDING: set[str] = set()


def _files():
    yield ROOT / "README.md"
    yield ROOT / "pyproject.toml"
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*")):
            if path.is_file() and path.suffix in SUFFIXES and "__pycache__" not in path.parts:
                yield path


def _citations(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    return [f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
            for m in TRACKER.finditer(text)]


def test_no_user_facing_text_cites_a_tracker_number():
    found = [c for path in _files() if str(path.relative_to(ROOT)) not in PENDING for c in _citations(path)]
    assert found == [], "\n".join(found)


def test_the_pending_list_only_names_files_that_still_cite_one():
    assert all(_citations(ROOT / name) for name in PENDING), PENDING


def test_the_pattern_catches_the_forms_it_is_for():
    for text in ("issue 17", "Issues 9 and 16", "the issue's plant.b_r", "see #8", "issue #3",
                 "the issue-17 targets", "issue - 5", "Issue-5's"):
        assert TRACKER.search(text), text
    for text in ("an issue with the step", "C#", "x#1y", "&#8212;", "tissue 5"):
        assert not TRACKER.search(text), text
