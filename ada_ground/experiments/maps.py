"""Maps, not points: the paper's three observations over φ × sensor noise × step rate.

For each personality (paper on ``hold``/``sine`` from the surface; ada-affl-2017 on
``hold-2017``/``sine-2017``, the published start), each step rate and each sensor-noise
level (× the datasheet RMS of the personality's OSR, white), one FL batch and one AFFL
batch per φ; per cell (the report's definitions, :mod:`ada_ground.experiments.metrics`):

* the dominant d̂ mode: frequency of the largest amplitude in 0.05–2 Hz of the trials'
  averaged Welch spectrum of the 40 Hz d̂, and whether it is significant there; beside
  it the same from d̂ sampled every 20th loop (2 Hz, as an EEPROM logs it: aliased);
* the AFFL/FL energy ratio at the common 2 Hz (and every loop);
* the share of loops at the rate limit (AFFL and FL);
* the steady-state error (mean z̃ over the last 20 s) and the RMS error after the descent.

Where the paper's observations hold (``observations``): the 0.4 Hz mode = a significant
dominant mode in [0.3, 0.5] Hz; energy parity = ratio in [0.9, 1.1] (paper 0.98, 1.01);
AFFL better = RMS error after the descent at most 0.8× FL's.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ada_ground.experiments.metrics import batch_metrics, group_dhat_welch
from ada_ground.sim.batch import simulate_plan
from ada_ground.sim.plan import Plan, load_plan
from ada_ground.sim.sensor_fast import noise_pa
from analysis.pipeline import DOMINANT_BAND_HZ
from firmware_protocol.builds import factory_params

MODE_BAND_HZ = (0.3, 0.5)
PARITY = (0.9, 1.1)
BETTER = 0.8


@dataclass(frozen=True)
class MapGrid:
    """What a map spans; the defaults are docs/validation.md's."""

    phis: tuple[float, ...] = (0.01, 0.03, 0.1, 0.3, 1.0)  # CTRL_PHI [kg/s²]
    noise_scales: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 6.0)  # × datasheet RMS
    step_rates: tuple[float, ...] = (2500.0, 21300.0)  # the sketch's, the paper's 0.46 s
    trials: int = 8
    seed: int = 11


PLANS = {"paper": ("hold", "sine"), "ada-affl-2017": ("hold-2017", "sine-2017")}


def _plan(plan: Plan, params: dict[str, float], plant: dict[str, float]) -> Plan:
    fields = {f: getattr(plan, f) for f in plan.__dataclass_fields__}
    return Plan(**{**fields, "params": {**plan.params, **params},
                   "plant": {**plan.plant, **plant}})


def _mean(ms: Sequence[object], name: str) -> float:
    v = np.array([getattr(m, name) for m in ms], dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else float("nan")


def cell_rows(personality: str, plan_name: str, rate: float, scale: float,
              grid: MapGrid) -> list[dict[str, object]]:
    """The rows of one (personality, plan, step rate, noise) column: FL and every φ."""
    plan = load_plan(plan_name)
    osr = int(factory_params(personality, plan.params)["SENS_OSR"])
    plant = {"noise_pa": noise_pa(osr) * scale}
    base = {"ACT_STEP_RATE": rate}
    fl = simulate_plan(_plan(plan, base, plant), personality=personality, controller="fl",
                       trials=grid.trials, seed=grid.seed)
    fm = batch_metrics(fl.records, step_rate=rate)
    rows = []
    for phi in grid.phis:
        res = simulate_plan(_plan(plan, {**base, "CTRL_PHI": phi}, plant),
                            personality=personality, controller="affl", trials=grid.trials,
                            seed=grid.seed)
        am = batch_metrics(res.records, step_rate=rate)
        w = group_dhat_welch(res.records)
        dom = w.dominant_hz(*DOMINANT_BAND_HZ) if w is not None else float("nan")
        w2 = group_dhat_welch(res.records, decimation=20)
        dom2 = w2.dominant_hz(*DOMINANT_BAND_HZ) if w2 is not None else float("nan")
        sig = bool(w is not None and any(abs(f - dom) <= w.df_hz * 1.01
                                         for f in w.peak_freqs_hz))
        rows.append({
            "personality": personality, "plan": plan_name, "step_rate": rate,
            "noise_scale": scale, "noise_pa": plant["noise_pa"], "phi": phi,
            "dhat_mode_hz": dom, "dhat_mode_significant": sig, "dhat_mode_2hz_hz": dom2,
            "energy_ratio": _mean(am, "energy_rad2_s") / _mean(fm, "energy_rad2_s"),
            "energy_loop_ratio": _mean(am, "energy_loop_rad2_s")
            / _mean(fm, "energy_loop_rad2_s"),
            "rate_limit_affl": _mean(am, "rate_limit_share"),
            "rate_limit_fl": _mean(fm, "rate_limit_share"),
            "sse_affl_m": _mean(am, "ss_mean_m"), "sse_fl_m": _mean(fm, "ss_mean_m"),
            "rms_affl_m": _mean(am, "rms_track_m"), "rms_fl_m": _mean(fm, "rms_track_m"),
        })
    return rows


def run_maps(grid: MapGrid = MapGrid(), personalities: Sequence[str] = tuple(PLANS)
             ) -> pd.DataFrame:
    """Every cell of the maps (module doc), one row per (…, φ)."""
    rows: list[dict[str, object]] = []
    for pers in personalities:
        for plan_name, rate, scale in itertools.product(PLANS[pers], grid.step_rates,
                                                        grid.noise_scales):
            rows.extend(cell_rows(pers, plan_name, rate, scale, grid))
    return observations(pd.DataFrame(rows))


def observations(frame: pd.DataFrame) -> pd.DataFrame:
    """Adds the three observations of the paper per row and whether all hold."""
    f = frame.copy()
    f["mode_04"] = f["dhat_mode_significant"] & f["dhat_mode_hz"].between(*MODE_BAND_HZ)
    f["parity"] = f["energy_ratio"].between(*PARITY)
    f["affl_better"] = f["rms_affl_m"] <= BETTER * f["rms_fl_m"]
    f["all_three"] = f["mode_04"] & f["parity"] & f["affl_better"]
    f["rms_ratio"] = f["rms_affl_m"] / f["rms_fl_m"]
    f["sse_affl_mm"] = 1e3 * f["sse_affl_m"]
    f["sse_fl_mm"] = 1e3 * f["sse_fl_m"]
    return f
