"""fmpy's simulate_ssp on one of our SSPs with a named parameter set.

fmpy ignores the SSD's bindings, so the set goes in as ``parameter_set``: fmpy's own read_ssv of
the set's .ssv in the package (the names are ``component.variable``, what simulate_ssp expects).

    python examples/fmpy_ssp_with_a_named_set.py [SET]
"""
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv

from _build import build_dir

set_name = sys.argv[1] if len(sys.argv) > 1 else "paper-experiment"
ssp = build_dir() / "FTLM_PSF_native.ssp"
with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(ssp) as zf:
    ssv = Path(tmp) / f"{set_name}.ssv"
    ssv.write_bytes(zf.read(f"resources/{set_name}.ssv"))
    parameters = read_ssv(str(ssv))
# always pass stop_time and step_size: fmpy ignores the SSD's DefaultExperiment too
result = simulate_ssp(str(ssp), stop_time=2.0, step_size=1e-3, parameter_set=parameters)
print(f"{set_name}: {len(parameters.parameters)} values; rows {len(result)}; "
      f"theta1(2 s) = {np.degrees(result['plant.theta1'][-1]):.4f} deg, "
      f"max |tau1| = {np.abs(result['controller.tau1']).max():.3f} N.m")
