"""Grid search over parameter-table gains on one or more plans (``ada-ground sim sweep``).

Cost of a grid point: the mean over plans and trials of the RMS tracking error after
the descent (:mod:`ada_ground.experiments.metrics`); a point whose dive leaves the band of the
profile (error RMS > 5 cm) is marked unstable. Rows come back sorted, best first.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from ada_ground.experiments.metrics import batch_metrics
from ada_ground.sim.batch import simulate_plan
from ada_ground.sim.plan import Plan
from firmware_protocol import builds
from firmware_protocol.errors import ParamError
from firmware_protocol.params import BY_NAME, check_value, unknown_reason

UNSTABLE_RMS_M = 0.05


def parse_grid(items: Sequence[str]) -> dict[str, list[float]]:
    """``["CTRL_PHI=0.01,0.1", ...]`` -> {name: [values]}, each value checked by the table."""
    from ada_ground.errors import UsageError

    grid: dict[str, list[float]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep or not values.strip():
            raise UsageError(f"--grid {item!r}: expected NAME=v1,v2,...")
        if name not in BY_NAME:
            raise UsageError(f"--grid {item!r}: {name!r}: {unknown_reason(name)}")
        try:
            grid[name] = [check_value(BY_NAME[name], float(v)) for v in values.split(",")]
        except ValueError:
            raise UsageError(f"--grid {item!r}: values must be numbers") from None
        except ParamError as exc:
            raise UsageError(f"--grid {item!r}: {exc.reason}") from None
    return grid


def run_sweep(plans: Sequence[Plan], grid: Mapping[str, Sequence[float]], *,
              personality: str = builds.PAPER, trials: int = 4, seed: int = 1) -> pd.DataFrame:
    """One row per grid point: the values, per-plan RMS error and energy, the cost."""
    names = list(grid)
    rows = []
    for values in itertools.product(*(grid[n] for n in names)):
        over = dict(zip(names, values, strict=True))
        row: dict[str, object] = dict(over)
        costs = []
        stable = True
        for plan in plans:
            p = Plan(**{**_fields(plan), "params": {**plan.params, **over}})
            res = simulate_plan(p, personality=personality, trials=trials, seed=seed)
            ms = batch_metrics(res.records)
            rms = float(np.mean([m.rms_track_m for m in ms]))
            row[f"{plan.name}_rms_m"] = rms
            row[f"{plan.name}_energy"] = float(np.mean([m.energy_rad2_s for m in ms]))
            costs.append(rms)
            stable &= rms <= UNSTABLE_RMS_M
        row["cost_m"] = float(np.mean(costs))
        row["stable"] = stable
        rows.append(row)
    return pd.DataFrame(rows).sort_values("cost_m", kind="stable").reset_index(drop=True)


def _fields(plan: Plan) -> dict[str, object]:
    return {f: getattr(plan, f) for f in plan.__dataclass_fields__}
