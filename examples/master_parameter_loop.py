"""Our master's Python API in a loop over one parameter: the payload mass, four values.

The results go into a numpy structured array (pandas is not a dependency of ftlm; with pandas
installed, ``pandas.DataFrame(table)`` makes a DataFrame of it).

    python examples/master_parameter_loop.py
"""
import numpy as np

from ftlm_cosim.master import Simulation

from _build import build_dir

ssp = build_dir() / "FTLM_native.ssp"
payloads = [0.0, 0.05, 0.1, 0.2]   # plant.m_payload [kg]
table = np.zeros(len(payloads), dtype=[("m_payload", float), ("theta1_end_deg", float),
                                       ("alpha1_max_deg", float), ("tau1_peak", float)])
# one Simulation loads the FMUs once; each run resets them (the same floats as a fresh load)
with Simulation(ssp, signals=["plant.theta1", "plant.alpha1", "controller.tau1"]) as sim:
    for i, m in enumerate(payloads):
        r = sim.run(stop_time=5.0, parameter_set="robust-simulation", overrides={"plant.m_payload": m})
        col = {name: r.data[:, j] for j, name in enumerate(r.columns)}
        table[i] = (m, np.degrees(col["plant.theta1"][-1]), np.degrees(np.abs(col["plant.alpha1"]).max()),
                    np.abs(col["controller.tau1"]).max())
for row in table:
    print("  ".join(f"{name} {row[name]:9.4f}" for name in table.dtype.names))
