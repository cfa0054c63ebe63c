"""Render the FMUs' interfaces as Markdown tables, straight from their modelDescription.xml.

    python -m fmu_src.interface_doc build/fmus > docs/interfaces.md

A test regenerates the tables from freshly built FMUs and compares them with
docs/interfaces.md, so the document cannot drift from the FMUs.
"""
from __future__ import annotations

import sys
from pathlib import Path

from fmu_src.build import MODELS

_ORDER = {"input": 0, "output": 1, "parameter": 2}


def interface_tables(fmu_dir: Path) -> str:
    from fmpy import read_model_description

    parts = [
        "# FMU interfaces",
        "",
        "Generated from the FMUs' modelDescription.xml by `python -m fmu_src.interface_doc build/fmus`;",
        "do not edit by hand. Parameters are `fixed` (set before initialization); outputs of",
        "FTLMPlant and Reference do not depend directly on inputs, the controllers' outputs do.",
        "The native C controllers FixedTimeControllerNative and PSFControllerNative (`ftlm_native/`)",
        "have exactly the variables of FixedTimeController and PSFController (a test compares their",
        "modelDescription.xml); the native plant FTLMPlantNative has FTLMPlant's, then four accelerations",
        "for Model Exchange (docs/interop.md, \"Model Exchange of the native plant\").",
        "The FMI 3.0 builds of all of them (`build/fmus3/`) have the same variables and value references",
        "(Real as Float64, Integer as Int32), plus the independent variable `time` and the array outputs",
        "`tau` = [tau1, tau2] and `tau_applied` (docs/interop.md, \"FMI 3.0\").",
    ]
    for model in MODELS:
        md = read_model_description(str(Path(fmu_dir) / f"{model}.fmu"))
        parts += ["", f"## {model}", "", md.description or "", "",
                  "| name | causality | type | unit | start | description |",
                  "|---|---|---|---|---|---|"]
        rows = sorted(md.modelVariables, key=lambda v: _ORDER.get(v.causality, 3))
        for v in rows:
            start = "" if v.start is None else v.start
            parts.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | {start} | "
                         f"{(v.description or '').replace('|', '/')} |")
    return "\n".join(parts) + "\n"


if __name__ == "__main__":
    sys.stdout.write(interface_tables(Path(sys.argv[1] if len(sys.argv) > 1 else "build/fmus")))
