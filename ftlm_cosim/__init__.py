"""The co-simulation master: steps an SSP's FMUs, loaded through fmpy (the stepping
algorithm, its compiled loop stepping.c, FMU log routing, result files).

Imports ``ssp`` and ``ftlm_io`` only; never batch, analysis or application code.
"""
