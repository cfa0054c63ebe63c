"""Two plants in one SSP: arm 1 (fixed-time controller, Python plant) and arm 2 (PSF
controller, native C plant) side by side, in one process, must not interact."""
from __future__ import annotations

import numpy as np

from ftlm_cosim.master import Simulation, simulate
from ftlm.systems import FTLM, SystemSpec
from ssp.writer import build_ssp
from test_interop_support import product  # noqa: F401


def _two_arms_spec():
    comps = (("reference", "Reference.fmu"), ("controller", "FixedTimeController.fmu"), ("plant", "FTLMPlant.fmu"),
             ("reference2", "Reference.fmu"), ("controller2", "PSFController.fmu"),
             ("plant2", "FTLMPlantNative.fmu"))
    rename = {"reference": "reference2", "controller": "controller2", "plant": "plant2"}
    conns = FTLM.connections + tuple((rename[a], b, rename[c], d) for a, b, c, d in FTLM.connections)
    return SystemSpec(name="TwoArms", description="two independent arms", components=comps, connections=conns,
                      parameter_sets=())


def test_two_arms_run_independently_and_equal_the_single_arm_runs(product, tmp_path):
    ssp = build_ssp(_two_arms_spec(), product["dir"] / "fmus", tmp_path / "TwoArms.ssp", parameter_sets={})
    with Simulation(ssp) as sim:
        both = sim.run(stop_time=0.4, overrides={"controller2.K1_1": 70.0})
        again = sim.run(stop_time=0.4, overrides={"controller2.K1_1": 70.0})   # reusable, deterministic
    assert np.array_equal(both.data, again.data)
    # the two-arm SSP binds no set: the FMUs' start values, which FTLM.ssp binds by default
    single1 = simulate(product["FTLM"], stop_time=0.4, progress=False)
    single2 = simulate(product["FTLM_PSF"], stop_time=0.4, progress=False, overrides={"controller.K1_1": 70.0})
    cols = {c: i for i, c in enumerate(both.columns)}
    checked = 0
    for single, suffix in ((single1, ""), (single2, "2")):
        for j, name in enumerate(single.columns[1:], start=1):
            comp, _, var = name.partition(".")
            other = f"{comp}{suffix}.{var}"
            if other in cols:
                assert np.array_equal(both.data[:, cols[other]], single.data[:, j]), other
                checked += 1
    assert checked >= 50
    # the two arms really differ (different controllers)
    assert not np.array_equal(both.data[:, cols["plant.theta1"]], both.data[:, cols["plant2.theta1"]])
