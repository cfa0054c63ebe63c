"""The studies: each module one question asked of our components, answered by running them.

- ``compare``: the paper's simulation and experiment cases, controller against controller,
  scored on the paper's claims (``ftlm compare``).
- ``robustness``: every controller configuration under both couplings and many step sizes
  (``ftlm study robustness``).
- ``interop_matrix``: every SSP we build with every shipped set in every importer we can install
  (``ftlm study interop``; ``cofmupy_driver`` runs CoFmuPy's cells in CoFmuPy's own Python).
- ``robust_tuning``: the searches that found the robust parameter sets, and their scores.
- ``settling``: the fixed-time settling-time claim as a sweep (``ftlm sweep --preset settling``).
- ``rig_study``: the virtual rig's ablations and windows (``python -m ftlm.studies.rig_study``).
- ``shaping_sensitivity``: the shaped reference with the shaper's modes off the plant's
  (``ftlm sweep --preset shaping-sensitivity``).
- ``generalisation``: every shipped set and its PSF on references out of the tuning family,
  both couplings at 1 and 2 ms (``python -m ftlm.studies.generalisation run``).
- ``doc_sections``: the generated sections of README and docs/, from the recorded runs of
  ``compare`` and ``generalisation`` (``python -m ftlm.studies.doc_sections [--run]``).

Below the application: a study may import the parameter sets, the build and the packages
under ``ftlm`` (batch, master, SSP, analysis, physics, control), never the command line
(``ftlm.cli``); the command line imports the studies.
"""
