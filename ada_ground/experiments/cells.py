"""The paper's experiments on the simulator, cell by cell (experiment × personality and plan ×
controller), measured with the report's metrics; docs/validation.md's tables come from
here (:mod:`ada_ground.experiments.validation_text`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ada_ground.experiments.metrics import DiveMetrics, batch_metrics
from ada_ground.sim.batch import BatchResult, simulate_plan
from ada_ground.sim.plan import load_plan

EXPERIMENTS: dict[str, tuple[tuple[str, str], ...]] = {
    "hold": (("paper", "hold"), ("ada-affl-2017", "hold"), ("ada-affl-2017", "hold-2017")),
    "sine": (("paper", "sine"), ("ada-affl-2017", "sine"), ("ada-affl-2017", "sine-2017")),
    "waves": (("paper", "waves"), ("ada-affl-2017", "waves")),
}
CONTROLLERS = ("fl", "affl")
PAPER_GRID = {"CTRL_ALPHA": [20.0, 30.0, 40.0], "CTRL_PHI": [0.0, 0.03, 0.1, 0.3],
              "CTRL_DELTA": [0.02, 0.1], "CTRL_FUZZ_W": [0.05, 0.2, 0.5]}
SKETCH_GRID = {"CTRL_PHI": [0.0, 0.03, 0.1, 0.3, 1.0], "CTRL_FUZZ_W": [0.1, 0.5]}


@dataclass(frozen=True, slots=True)
class Cell:
    """One (experiment, personality, plan, controller): the per-trial metrics."""

    experiment: str
    personality: str
    plan: str
    controller: str
    metrics: tuple[DiveMetrics, ...]

    def values(self, name: str) -> np.ndarray:
        v = np.array([getattr(m, name) for m in self.metrics], dtype=float)
        return v[~np.isnan(v)]

    def mean(self, name: str) -> float:
        v = self.values(name)
        return float(v.mean()) if v.size else math.nan

    def sd(self, name: str) -> float:
        v = self.values(name)
        return float(v.std()) if v.size else math.nan

    def unsettled(self) -> int:
        return sum(math.isnan(m.settling_s) for m in self.metrics)


def run_cell(experiment: str, personality: str, plan_name: str, controller: str,
             trials: int = 4, seed: int | None = None) -> tuple[Cell, BatchResult]:
    """One cell's dives (the plan's own seed unless ``seed``) and their metrics."""
    plan = load_plan(plan_name)
    res = simulate_plan(plan, personality=personality, controller=controller, trials=trials,
                        seed=seed)
    ms = batch_metrics(res.records, bool(plan.plant.get("wave_height_m")),
                       float(res.params["ACT_STEP_RATE"]))
    return Cell(experiment, personality, plan_name, controller, tuple(ms)), res


def run_cells(experiments: Sequence[str] = tuple(EXPERIMENTS), trials: int = 4,
              seed: int | None = None) -> list[Cell]:
    """Every experiment × (personality, plan) × controller."""
    return [run_cell(exp, pers, plan, ctl, trials, seed)[0] for exp in experiments
            for pers, plan in EXPERIMENTS[exp] for ctl in CONTROLLERS]


def start_traces(trials: int = 4) -> tuple[dict, dict]:
    """Fig. 5 from the surface and from the published start (ada-affl-2017 arithmetic)."""
    traces: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    setpoints: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    from ada_ground.sim import firmware as fw

    for plan_name, start in (("hold", "from the surface"), ("hold-2017", "published start")):
        for ctl in CONTROLLERS:
            _, res = run_cell("hold", "ada-affl-2017", plan_name, ctl, trials)
            key = f"{ctl.upper()}, {start}"
            t = np.arange(res.records.shape[1]) * 0.025
            traces[key] = [(t, r[:, fw.R_ZM]) for r in res.records]
            setpoints[key] = (t, res.records[0][:, fw.R_ZD])
    return traces, setpoints
