"""The fitted simulator beside each measured dive (``analyse report --sim plant.toml``).

For every measured trial, one simulated dive with the trial's own parameters,
personality, profile and start, on the plant of the plant file (its [plant] over the
simulator's defaults, its [gains] over the trial's parameters), named
``{trial}-sim`` in the group ``{controller} sim``, so the report shows measured and
fitted-simulated dives side by side and :mod:`analysis.residual` compares them.
"""

from __future__ import annotations

from collections.abc import Sequence

from ada_ground.experiments.trials import batch_trials
from ada_ground.sim.batch import simulate
from ada_ground.sim.plantfile import PlantFile
from analysis.inputs import Trial

SIM_SUFFIX = "-sim"
GROUP_SUFFIX = " sim"


def simulate_like(trial: Trial, pf: PlantFile, seed: int = 0) -> Trial:
    """The fitted simulator's dive for ``trial`` (module doc)."""
    params = {**trial.params, **pf.gains}
    res = simulate(params, personality=trial.personality, plant=pf.plant, trials=1, seed=seed)
    sim = batch_trials(res, trial.experiment)[0]
    from dataclasses import replace

    return replace(sim, name=trial.name + SIM_SUFFIX, controller=trial.controller + GROUP_SUFFIX,
                   source=f"{pf.source} (fitted simulator of {trial.name})")


def fitted_trials(trials: Sequence[Trial], pf: PlantFile) -> list[Trial]:
    """:func:`simulate_like` for every trial (seed = its position)."""
    return [simulate_like(t, pf, i) for i, t in enumerate(trials)]
