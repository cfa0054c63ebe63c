"""fmpy's simulate_fmu on the plant FMU alone, driven by an input table (a torque pulse on joint 1).

    python examples/fmpy_plant_with_input_table.py
"""
import numpy as np
from fmpy import simulate_fmu

from _build import build_dir

fmu = build_dir() / "fmus" / "FTLMPlantNative.fmu"   # or FTLMPlant.fmu: the same floats, in Python
# fmpy's input format: a structured array with a time column and one column per input [N.m];
# the plant's deadzone (b_r1 = 1 N.m) passes 2.0 - 1.0 = 1.0 N.m of the pulse
inputs = np.array([(0.0, 2.0, 0.0), (0.5, 2.0, 0.0), (0.5, 0.0, 0.0), (2.0, 0.0, 0.0)],
                  dtype=[("time", float), ("tau1", float), ("tau2", float)])
result = simulate_fmu(fmu, start_time=0.0, stop_time=2.0, step_size=1e-3, output_interval=1e-3, input=inputs,
                      start_values={"b_r1": 1.0}, output=["theta1", "alpha1", "tau1_applied"])
peak = int(np.argmax(result["tau1_applied"]))
print(f"rows {len(result)}; tau1_applied {result['tau1_applied'][peak]:.3f} N.m at t = {result['time'][peak]:.3f} s; "
      f"theta1(2 s) = {np.degrees(result['theta1'][-1]):.3f} deg, alpha1(2 s) = {np.degrees(result['alpha1'][-1]):.4f} deg")
