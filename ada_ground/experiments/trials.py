"""Simulated dives as the analysis sees them: a batch's trials as :class:`analysis.inputs.Trial`.

The frames are exactly what ``sim run`` writes into a log folder (records from the
EEPROM image, samples from the RAM log, the truth), built in memory, so experiments
measure simulated dives with the report's own pipeline without a round trip to disk.
"""

from __future__ import annotations

from ada_ground.sim.batch import BatchResult, trial_folder
from analysis.inputs import Trial, controller_of
from firmware_protocol import logfolder as lf


def batch_trials(result: BatchResult, experiment: str, prefix: str = "") -> list[Trial]:
    """One :class:`Trial` per dive of ``result``, named ``{prefix}trial-000``, ..."""
    out = []
    for i in range(result.n_trials):
        _, frames = trial_folder(result, i)
        out.append(Trial(f"{prefix}trial-{i:03d}", controller_of(result.params), experiment,
                         "sim", "logfolder", result.personality, dict(result.params),
                         frames[lf.RECORDS_2HZ], frames[lf.SAMPLES_40HZ], frames[lf.TRUTH]))
    return out
