"""Documents that are generated from the code must match it."""
from pathlib import Path

from fmu_src.interface_doc import interface_tables

ROOT = Path(__file__).resolve().parents[1]


def test_interface_tables_match_the_fmus(built_products):
    fmu_dir = built_products["FTLMPlant"].parent
    assert (ROOT / "docs" / "interfaces.md").read_text() == interface_tables(fmu_dir), (
        "docs/interfaces.md is out of date: run `python -m fmu_src.interface_doc build/fmus > docs/interfaces.md`"
    )


def test_readme_names_the_two_commands_that_ci_runs():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install -e . && .venv/bin/ftlm compare" in readme
    assert ".venv/bin/pip install -e '.[test]' && .venv/bin/python -m pytest -q -n auto" in readme
    assert "pip install --quiet -e '.[test]'" in ci and "python -m pytest -q -n auto" in ci
