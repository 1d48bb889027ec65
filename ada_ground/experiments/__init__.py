"""Experiments on the simulated ADA: gain sweeps and the validation report.

They run the simulator (:mod:`ada_ground.sim`) and measure its dives with the same
metrics as the report (:mod:`analysis.metrics`, :mod:`analysis.energy`,
:mod:`analysis.waves`), so a figure in docs/validation.md means what the same name means
in ``analyse report``.
"""
