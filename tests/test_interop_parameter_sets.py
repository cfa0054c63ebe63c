"""Every shipped parameter set, selected by name in libcosim and in our master.

Our packages hold one SSP 1.0 variant per set (<set>.ssd, binding only that set; docs/ssp.md).
libcosim selects a set by loading that variant's SSD (``run_libcosim(..., parameter_set=NAME)``);
``ftlm run --parameters NAME`` applies resources/NAME.ssv over the default. These tests observe
the parameter values inside the FMUs under libcosim, compare libcosim's trajectories with the
values set by hand, and check that our master gives the same floats both ways.
"""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

from ftlm import systems
from ftlm.interop import run_libcosim
from ftlm.parameter_sets import PARAMETER_SETS
from ftlm_cosim.master import simulate
from ssp.package import SSPPackage
from ssp.schema import validate
from ssp.variants import variant_names, with_default_variant
from test_interop_support import ANGLES, product  # noqa: F401

pytest.importorskip("libcosimpy")

SYSTEMS = ("FTLM", "FTLM_PSF")
SETS = {name: systems.SYSTEMS[name].parameter_sets for name in SYSTEMS}   # the default binding is generated


def _set_values(ssp, set_name):
    """{"component.variable": value} of a shipped set, typed as our reader reads the .ssv."""
    with SSPPackage(ssp) as pkg:
        return {f"{c}.{v}": p.value for (c, v), p in pkg.parameter_set_values(set_name).items()}


def test_the_products_ship_every_set_as_a_variant(product):
    for system in SYSTEMS:
        # the generated default (the FMUs' start values) first, then every shipped set
        assert variant_names(product[system]) == [systems.DEFAULT_SET, *SETS[system]]
        assert set(PARAMETER_SETS) == set(SETS[system])
        with zipfile.ZipFile(product[system]) as zf:
            for name in ["SystemStructure.ssd", *(f"{s}.ssd" for s in SETS[system])]:
                ssd = validate(zf.read(name), "ssd", name).getroot()   # every SSD against the SSP 1.0 XSD
                assert ssd.get("name") == (system if name == "SystemStructure.ssd" else name[:-4])


@pytest.mark.parametrize("system", SYSTEMS)
def test_libcosim_applies_every_value_of_the_selected_set(product, system):
    ssp = product[system]
    default = _set_values(ssp, "paper-simulation")
    differs = {}
    for set_name in SETS[system]:
        values = _set_values(ssp, set_name)
        _, observed = run_libcosim(ssp, 1e-3, None, signals=sorted(values), parameter_set=set_name)
        # parameters are observed after the first step; Integer and Boolean ones too
        wrong = {n: (observed[n][0], v) for n, v in values.items() if observed[n][0] != v}
        assert not wrong, f"{set_name}: libcosim value != set value: {wrong}"
        differs[set_name] = any(values[n] != default.get(n) for n in values)
    # every set but paper-simulation (the FMUs' defaults) changes something (in FTLM_PSF the tuned
    # sets switch PSF to the same composite output: variant, beta, gamma are PSFController parameters too)
    assert [s for s, d in differs.items() if not d] == ["paper-simulation"]
    rig = _set_values(ssp, "tuned-virtual-rig")
    assert rig["plant.saturation_enabled"] is True and rig["plant.tau_max2"] == 1.044
    assert rig["controller.variant"] == 1 and _set_values(ssp, "tuned-simulation")["controller.variant"] == 1
    assert _set_values(ssp, "shaped")["reference.mode1_shaper_1"] == 2


def test_a_selected_set_equals_its_values_set_by_hand(product):
    # libcosim on the variant SSD == libcosim on the default SSD with the set's values as initial values
    ssp = product["FTLM"]
    values = _set_values(ssp, "tuned-simulation")
    _, variant = run_libcosim(ssp, 0.3, None, signals=list(ANGLES), parameter_set="tuned-simulation")
    _, by_hand = run_libcosim(ssp, 0.3, None, signals=list(ANGLES), initial_values=values)
    _, default = run_libcosim(ssp, 0.3, None, signals=list(ANGLES))
    for s in ANGLES:
        assert np.array_equal(variant[s], by_hand[s]), s
    assert max(np.abs(variant[s] - default[s]).max() for s in ANGLES) > 1e-4   # variant 1 is another law


@pytest.mark.parametrize("system", SYSTEMS)
def test_our_master_gives_each_variant_the_floats_of_parameters_name(product, tmp_path, system):
    ssp = product[system]
    for set_name in SETS[system]:
        as_default = with_default_variant(ssp, set_name, tmp_path / f"{set_name}.ssp")
        a = simulate(as_default, stop_time=0.2, progress=False)
        b = simulate(ssp, stop_time=0.2, parameter_set=set_name, progress=False)
        assert a.columns == b.columns and np.array_equal(a.data, b.data), set_name
