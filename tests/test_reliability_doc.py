"""docs/reliability.md names a test for every row: each named test must exist."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_test_named_in_the_reliability_table_exists():
    text = (ROOT / "docs" / "reliability.md").read_text()
    named = set(re.findall(r"(test_[a-z0-9_]+\.py)::(test_[a-z0-9_]+)", text))
    assert len(named) > 40
    missing = [f"{f}::{t}" for f, t in sorted(named)
               if not re.search(rf"^def {t}\(", (ROOT / "tests" / f).read_text(), re.M)]
    assert missing == []
