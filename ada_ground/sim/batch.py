"""N dives at once: the same kernels as the SimAgent, in parallel over trials.

Deterministic for a seed: trial i gets rng state ``seed_state(seed, i)`` and its trim
offset from ``numpy.random.default_rng([seed, i])``, so a trial's result does not
depend on N or on the thread schedule. Results become log folders through
:func:`ada_ground.logfolder.write_log_folder`, plus ``truth.parquet``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ada_ground.control import gains
from ada_ground.control.personality import personality_code
from ada_ground.logfolder import write_log_folder
from ada_ground.sim import logs as device_logs
from ada_ground.sim.agent import plant_config
from ada_ground.sim.dive import run_batch
from ada_ground.sim.noise import seed_state
from ada_ground.sim.plan import CONTROLLERS, Plan
from ada_ground.sim.sensor_fast import noise_pa
from firmware_protocol import builds
from firmware_protocol import logfolder as lf
from firmware_protocol.builds import factory_params
from firmware_protocol.params import controller_of, log_decimation


@dataclass(frozen=True, slots=True)
class BatchResult:
    """records: (N, n_loops, REC_SIZE) float64 (columns ``ada_ground.sim.firmware.R_*``)."""

    personality: str
    params: Mapping[str, float]
    plant: Mapping[str, float]
    seed: int
    trims_cm3: np.ndarray
    records: np.ndarray

    @property
    def n_trials(self) -> int:
        return int(self.records.shape[0])

    @property
    def controller(self) -> str:
        """``fl`` or ``affl``: what the parameters run (firmware_protocol.params)."""
        return controller_of(self.params).label


def simulate(params: Mapping[str, float] | None = None, *, personality: str = builds.PAPER,
             plant: Mapping[str, float] | None = None, trials: int = 1, seed: int = 0,
             trim_sd_cm3: float = 0.0) -> BatchResult:
    """Run ``trials`` dives from the homed, held start; see the module docstring."""
    pers = personality_code(personality)
    full = factory_params(personality, params)
    cfg = plant_config(plant)
    p64 = gains.pack(full)
    sigma_pa = noise_pa(int(full["SENS_OSR"]))
    trims = np.array([cfg.trim_cm3 + (trim_sd_cm3 * np.random.default_rng([seed, i]).normal()
                                      if trim_sd_cm3 > 0 else 0.0) for i in range(trials)])
    pv = np.stack([replace(cfg, trim_cm3=float(t)).to_vector(sigma_pa) for t in trims])
    rng = np.array([[seed_state(seed, i)] for i in range(trials)], dtype=np.uint64)
    n_loops = min(int(round(full["DIVE_DURATION"] / 0.025)),
                  device_logs.capacity_loops(pers, log_decimation(full)))
    rec = run_batch(pers, p64, p64.astype(np.float32), pv, rng, n_loops)
    return BatchResult(personality, full, dict(plant or {}), int(seed), trims, rec)


def simulate_plan(plan: Plan, *, personality: str | None = None, controller: str | None = None,
                  trials: int | None = None, seed: int | None = None) -> BatchResult:
    """:func:`simulate` with a plan's settings; the keyword arguments override it."""
    params = dict(plan.params)
    if controller is not None:
        params["CTRL_KIND"] = float(CONTROLLERS[controller])
    return simulate(params, personality=personality or plan.personality, plant=plan.plant,
                    trials=plan.trials if trials is None else trials,
                    seed=plan.seed if seed is None else seed, trim_sd_cm3=plan.trim_sd_cm3)


def trial_folder(result: BatchResult, i: int) -> tuple[dict[str, bytes], dict[str, pd.DataFrame]]:
    """(images, frames) of trial ``i``, exactly what the device and a download would hold."""
    pers = personality_code(result.personality)
    rec = result.records[i]
    dec = log_decimation(result.params)
    eeprom = device_logs.eeprom_image(pers, rec, result.params, dec)
    ram = device_logs.ram_image(rec, result.params)
    images = {lf.EEPROM_BIN: eeprom, lf.RAM_BIN: ram}
    frames = {lf.RECORDS_2HZ: device_logs.records_frame(pers, eeprom, rec, dec),
              lf.SAMPLES_40HZ: device_logs.samples_frame(ram),
              lf.TRUTH: device_logs.truth_frame(rec, result.params)}
    return images, frames


def write_trials(result: BatchResult, out_dir: str | Path, plan: Plan | None = None, *,
                 overwrite: bool = False, progress: Callable[[int], None] | None = None
                 ) -> list[Path]:
    """Write ``OUT/trial-000`` ... one log folder per trial; returns the folders."""
    out = Path(out_dir)
    plan_meta: dict[str, Any] | None = None
    if plan is not None:
        plan_meta = {"name": plan.name, "file": plan.source, "doc": dict(plan.raw),
                     "trim_sd_cm3": plan.trim_sd_cm3}
    paths = []
    for i in range(result.n_trials):
        images, frames = trial_folder(result, i)
        meta = lf.build_meta(
            source="sim", personality=result.personality, controller=result.controller,
            params=result.params, plan=plan_meta, seed=result.seed,
            firmware=f"ada-ground-sim {ada_ground_version()} ({result.personality})",
            trial=i, plant={**dict(result.plant), "trim_cm3": float(result.trims_cm3[i])})
        paths.append(write_log_folder(out / f"trial-{i:03d}", images, frames, meta,
                                      overwrite=overwrite))
        if progress is not None:
            progress(i)
    return paths


def ada_ground_version() -> str:
    """The installed package's version, for meta.json's ``firmware`` string."""
    try:
        return metadata.version("ada-ground")
    except metadata.PackageNotFoundError:  # run from a source tree without installing
        return "0.0.0+source"
