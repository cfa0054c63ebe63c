"""Every Real start value a built FMU states is exactly the FMU's own default.

A host that applies the modelDescription's start values must get the same
instance as one that applies none: for every FMU ``ftlm build`` writes (FMI 2.0
and 3.0, pythonfmu and native), each Real (FMI 3.0: Float64) start value,
parsed as a double, has the bits of the value the FMU itself reports for that
variable right after instantiation (read in initialization mode, before any
value is set, through fmpy). pythonfmu 0.7.0 writes ``%.16g``, which left
``Reference.amplitude_2`` = radians(10) one ulp off until fmu_src/build.py
wrote ``repr`` of the default instead.
"""
from __future__ import annotations

import pytest
from fmpy import extract, read_model_description

from ftlm.build import product_key
from ftlm_native.build import NATIVE_MODELS
from fmu_src.build import MODELS

FMUS = [product_key(m, v) for v in (2, 3) for m in (*MODELS, *NATIVE_MODELS)]


def start_mismatches(path, tmp_path) -> tuple[int, list[str]]:
    """(how many Real start values the FMU at ``path`` states, the ones that are not its default)."""
    md = read_model_description(str(path))
    fmi3 = md.fmiVersion.startswith("3.")
    stated = [v for v in md.modelVariables if v.type in ("Real", "Float64") and v.start is not None]
    unzipped = extract(str(path), unzipdir=str(tmp_path / "unzipped"))
    if fmi3:
        from fmpy.fmi3 import FMU3Slave as Slave
    else:
        from fmpy.fmi2 import FMU2Slave as Slave
    slave = Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="defaults")
    slave.instantiate()
    try:
        if fmi3:
            slave.enterInitializationMode(startTime=0.0)
        else:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
        wrong = []
        for v in stated:
            texts = str(v.start).split()   # an FMI 3.0 array's start: one value per element
            if fmi3:
                got = slave.getFloat64([v.valueReference], nValues=len(texts))
            else:
                got = slave.getReal([v.valueReference])
            # the bits: -0.0 is not 0.0
            if [float(t).hex() for t in texts] != [float(x).hex() for x in got]:
                wrong.append(f"{v.name}: start {v.start} != default {' '.join(map(repr, got))}")
        return len(stated), wrong
    finally:
        slave.terminate()
        slave.freeInstance()


@pytest.mark.parametrize("name", FMUS)
def test_every_real_start_value_is_exactly_the_fmus_default(built_products, name, tmp_path):
    count, wrong = start_mismatches(built_products[name], tmp_path)
    assert count > 0, f"{name} states no Real start value: nothing was checked"
    assert wrong == [], f"{name}: {wrong}"
