"""The folder layout is the architecture: every top-level package imports only the
packages below it (README, "Architecture")."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# package -> the packages of ours it may import (everything else of ours is above it)
ALLOWED = {
    "ftlm_io": set(),
    "ftlm_plant": set(),
    "ftlm_controller": set(),
    "ftlm_analysis": {"ftlm_plant", "ftlm_controller", "ftlm_io"},
    # fmu_src/build.py writes its FMUs with ftlm_io's deterministic zip writer (the slaves
    # shipped in an FMU's resources/ import only ftlm_plant / ftlm_controller)
    "fmu_src": {"ftlm_plant", "ftlm_controller", "ftlm_io"},
    "ftlm_native": {"fmu_src", "ftlm_plant", "ftlm_io"},
    "ssp": {"ftlm_io"},
    "ftlm_cosim": {"ssp", "ftlm_io"},
    "ftlm_batch": {"ftlm_cosim", "ssp", "ftlm_analysis", "ftlm_io"},
    "ftlm": {"ftlm_batch", "ftlm_cosim", "ssp", "ftlm_analysis", "fmu_src", "ftlm_native",
             "ftlm_plant", "ftlm_controller", "ftlm_io"},
}
# modules that the pythonfmu slaves import by their bare names inside an FMU's resources/
FMU_RESOURCE_MODULES = {"adapter_core", "fmi2_adapter", "fmi3_adapter", "fmi3_description", "controller_io", "plant_io",
                        "reference_io"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_every_top_level_package_is_in_the_table():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"tests"}
    assert packages == set(ALLOWED)


def test_imports_go_downward_only():
    ours = set(ALLOWED)
    wrong = []
    for package, allowed in ALLOWED.items():
        for path in sorted((ROOT / package).rglob("*.py")):
            for name in _imports(path) & ours - {package} - allowed:
                wrong.append(f"{path.relative_to(ROOT)} imports {name}")
            if package != "fmu_src":
                for name in _imports(path) & FMU_RESOURCE_MODULES:
                    wrong.append(f"{path.relative_to(ROOT)} imports the FMU resource module {name}")
    assert not wrong, "\n".join(wrong)


def test_the_studies_sit_below_the_command_line():
    # ftlm/studies/: every study a module of its own, imported by the command line, never importing it
    studies = ROOT / "ftlm" / "studies"
    assert {p.stem for p in studies.glob("*.py")} >= {"compare", "robustness", "robust_tuning", "settling",
                                                       "rig_study", "shaping_sensitivity"}
    wrong = []
    for path in sorted(studies.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                module = node.module or ""
                base = {0: "", 1: "ftlm.studies", 2: "ftlm"}[node.level]
                absolute = ".".join(part for part in (base, module) if part)
                names = {a.name for a in node.names}
                if absolute == "ftlm.cli" or (absolute == "ftlm" and "cli" in names):
                    wrong.append(f"{path.relative_to(ROOT)} imports the command line")
            elif isinstance(node, ast.Import) and any(a.name == "ftlm.cli" for a in node.names):
                wrong.append(f"{path.relative_to(ROOT)} imports the command line")
    assert not wrong, "\n".join(wrong)


def test_the_table_has_no_cycle():
    # a layer order exists: repeatedly peel the packages whose allowed imports are all peeled
    left, order = dict(ALLOWED), []
    while left:
        ready = [p for p, deps in left.items() if deps <= set(order)]
        assert ready, f"cycle among {sorted(left)}"
        order += ready
        for p in ready:
            del left[p]


def test_every_package_says_what_it_is_and_what_it_must_not_import():
    for package in ALLOWED:
        doc = ast.get_docstring(ast.parse((ROOT / package / "__init__.py").read_text())) or ""
        assert "placeholder" not in doc.lower(), package
        assert len(doc.split()) >= 15, f"{package}/__init__.py: say what the package is"
        assert "import" in doc.lower(), f"{package}/__init__.py: say what it must not import"
