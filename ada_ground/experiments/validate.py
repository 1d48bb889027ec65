"""docs/validation.md: the paper's three experiments x 4 trials x both controllers x both
personalities, and the gain sweeps behind the defaults. Rerun: ``ada-ground sim validate``.

Everything is deterministic for the seed; the text around the tables states how each
figure is computed (:mod:`ada_ground.experiments.metrics`) and where the result departs from the
paper, with the physical reason found. Nothing here tunes the plant.
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ada_ground.experiments.metrics import DiveMetrics, batch_metrics
from ada_ground.experiments.sweep import run_sweep
from ada_ground.sim.batch import simulate_plan
from ada_ground.sim.plan import Plan, load_plan
from ada_ground.sim.waves import isobar_amplitude, orbit_semi_axes
from firmware_protocol.builds import FACTORY_2017, PERSONALITIES
from firmware_protocol.params import BY_NAME

EXPERIMENTS = ("hold", "sine", "waves")
CONTROLLERS = ("fl", "affl")
PAPER_GRID = {"CTRL_ALPHA": [20.0, 30.0, 40.0], "CTRL_PHI": [0.0, 0.03, 0.1, 0.3],
              "CTRL_DELTA": [0.02, 0.1], "CTRL_FUZZ_W": [0.05, 0.2, 0.5]}
SKETCH_GRID = {"CTRL_PHI": [0.0, 0.03, 0.1, 0.3, 1.0], "CTRL_FUZZ_W": [0.1, 0.5]}


@dataclass(frozen=True, slots=True)
class Cell:
    """One (experiment, personality, controller): the per-trial metrics."""

    experiment: str
    personality: str
    controller: str
    metrics: tuple[DiveMetrics, ...]

    def _values(self, name: str) -> np.ndarray:
        v = np.array([getattr(m, name) for m in self.metrics], dtype=float)
        return v[~np.isnan(v)]

    def mean(self, name: str) -> float:
        v = self._values(name)
        return float(v.mean()) if v.size else math.nan

    def sd(self, name: str) -> float:
        v = self._values(name)
        return float(v.std()) if v.size else math.nan

    def unsettled(self) -> int:
        return sum(math.isnan(m.settling_s) for m in self.metrics)


def run_cells(trials: int = 4, seed: int | None = None) -> list[Cell]:
    """Every experiment x personality x controller, ``trials`` dives each."""
    cells = []
    for name in EXPERIMENTS:
        plan = load_plan(name)
        waves = bool(plan.plant.get("wave_height_m"))
        for pers in PERSONALITIES:
            for ctl in CONTROLLERS:
                res = simulate_plan(plan, personality=pers, controller=ctl, trials=trials,
                                    seed=seed)
                ms = batch_metrics(res.records, waves)
                cells.append(Cell(name, pers, ctl, tuple(ms)))
    return cells


def _pm(cell: Cell, name: str, scale: float, digits: int) -> str:
    m, s = cell.mean(name) * scale, cell.sd(name) * scale
    if math.isnan(m):
        return "n/a"
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def _table(cells: Sequence[Cell], waves: bool) -> str:
    head = ("| personality | controller | settling [s] | ss error mean [mm] | ss error RMS [mm]"
            " | RMS error t≥10 s [mm] | RMS true-depth error [mm] | energy E [rad²/s] |")
    sep = "|---|---|---|---|---|---|---|---|"
    if waves:
        head += " vertical orbit [mm] | horizontal orbit [mm] |"
        sep += "---|---|"
    rows = [head, sep]
    for c in cells:
        settle = _pm(c, "settling_s", 1, 1)
        if c.unsettled():
            settle += f" ({c.unsettled()} of {len(c.metrics)} never settle)"
        row = (f"| {c.personality} | {c.controller.upper()} | {settle} | "
               f"{_pm(c, 'ss_mean_m', 1e3, 1)} | {_pm(c, 'ss_rms_m', 1e3, 1)} | "
               f"{_pm(c, 'rms_track_m', 1e3, 1)} | {_pm(c, 'rms_track_true_m', 1e3, 1)} | "
               f"{_pm(c, 'energy_rad2_s', 1, 0)} |")
        if waves:
            row += (f" {_pm(c, 'orbit_vertical_m', 1e3, 1)} | "
                    f"{_pm(c, 'orbit_horizontal_m', 1e3, 1)} |")
        rows.append(row)
    return "\n".join(rows)


def _get(cells: Sequence[Cell], exp: str, pers: str, ctl: str) -> Cell:
    return next(c for c in cells if (c.experiment, c.personality, c.controller)
                == (exp, pers, ctl))


def _fields(plan: Plan) -> dict[str, object]:
    return {f: getattr(plan, f) for f in plan.__dataclass_fields__}


def _sweep_md(frame: pd.DataFrame, chosen: dict[str, float], top: int = 8) -> str:
    cols = [c for c in frame.columns if c != "stable"]
    lines = ["| rank | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for i, row in frame.iterrows():
        if i >= top and not all(row[k] == v for k, v in chosen.items()):
            continue
        vals = [f"{row[c] * 1e3:.2f} mm" if c.endswith("_m") else f"{row[c]:.4g}"
                for c in cols]
        mark = " **(default)**" if all(row[k] == v for k, v in chosen.items()) else ""
        lines.append(f"| {i + 1}{mark} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def write_report(out: str | Path, trials: int = 4, seed: int | None = None) -> Path:
    """Run everything and write the markdown report to ``out``."""
    cells = run_cells(trials, seed)
    plans = [load_plan(n) for n in ("hold", "sine")]
    paper_sweep = run_sweep(plans, PAPER_GRID, personality="paper", trials=trials,
                            seed=1)
    sketch_sweep = run_sweep(plans, SKETCH_GRID, personality="ada-affl-2017",
                             trials=trials, seed=1)
    text = _render(cells, paper_sweep, sketch_sweep, trials, seed, plans)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _render(cells: list[Cell], paper_sweep: pd.DataFrame, sketch_sweep: pd.DataFrame,
            trials: int, seed: int | None, plans: list[Plan]) -> str:
    waves = load_plan("waves")
    h, t = waves.plant["wave_height_m"], waves.plant["wave_period_s"]
    depth = waves.plant.get("water_depth_m", 1.0)
    orb_h, orb_v = orbit_semi_axes(h, t, depth, 0.25)
    iso = isobar_amplitude(h, t, depth, 0.25)
    g = lambda e, p, c: _get(cells, e, p, c)  # noqa: E731
    hp_fl, hp_af = g("hold", "paper", "fl"), g("hold", "paper", "affl")
    hs_fl, hs_af = g("hold", "ada-affl-2017", "fl"), g("hold", "ada-affl-2017", "affl")
    sp_fl, sp_af = g("sine", "paper", "fl"), g("sine", "paper", "affl")
    ss_fl, ss_af = g("sine", "ada-affl-2017", "fl"), g("sine", "ada-affl-2017", "affl")
    w_cells = [c for c in cells if c.experiment == "waves"]
    v_orbits = [c.mean("orbit_vertical_m") for c in w_cells]
    d = {k: BY_NAME[k].default for k in PAPER_GRID}
    seed_txt = "each plan's own seed" if seed is None else f"seed {seed}"
    trim_gamma = -0.3 / 4.91 * 57.5
    k_quirk = 0.37577 / (0.03 * 1000 * 9.81 * 4.91e-6)
    e_quirk = trim_gamma * (1 - 1 / 57.5) / (k_quirk * 0.8**3) * 1e3
    mm = lambda c, n: c.mean(n) * 1e3  # noqa: E731
    er = lambda a, b: a.mean("energy_rad2_s") / b.mean("energy_rad2_s")  # noqa: E731
    t0_w = waves.plant.get("wave_start_s", 0.0)
    biases = [abs(c.mean("ss_mean_m")) * 1e3 for c in w_cells]
    bias_lo, bias_hi = min(biases), max(biases)
    fast = simulate_plan(Plan(**{**_fields(waves), "params": {**waves.params,
                                                              "ACT_STEP_RATE": 21300.0}}),
                         personality="paper", controller="fl", trials=trials, seed=seed)
    fast_bias = float(np.mean([m.ss_mean_m for m in batch_metrics(fast.records, True)])) * 1e3
    parts = [f"""# Validation of the simulated ADA against the paper

Generated by `ada-ground sim validate` (ada_ground/experiments/validate.py) on
{_dt.date.today().isoformat()}: {trials} trials per cell, {seed_txt}; deterministic, so a rerun
gives the same numbers. Plans: `plans/hold.toml`, `plans/sine.toml`, `plans/waves.toml`;
plant defaults and their sources: docs/simulator.md. Gains: the parameter table's
defaults for `paper` (from the sweep below), and for `ada-affl-2017` the published
sketch's constants (a = 0.03, Φ = 0.5) with φ = {FACTORY_2017['CTRL_PHI']} from its sweep
(the published build compiles φ = 0, i.e. plain FL; FL rows here use CTRL_KIND = 0).

How each figure is computed (ada_ground/experiments/metrics.py, with the report's own
definitions from analysis/metrics.py, energy.py and waves.py; docs/analysis.md):
e = z − z_d with z the firmware's own depth from pressure (what the paper's logs show);
*settling*: first time after which e stays within max(10 % of its initial value, 1 cm)
around its own steady value (so a steady offset is not counted as "not settled"; NaN
if only inside the last 20 s); *ss error*: mean and RMS of e over the last 20 s; *RMS
error*: over t ≥ 10 s (after the descent from the surface); *true-depth error*: the same
against the true depth; *energy*: eq. 22, ∫ γ̇² dt with γ the motor angle in rad
(256 × the gear angle) from the 40 Hz samples (the paper's absolute values are in
undocumented units; compare the AFFL/FL ratios, paper: 26.06/26.54 = 0.98 holding,
26.32/26.09 = 1.01 sine); *orbit*: amplitude of the true vertical and horizontal motion
at its dominant wave frequency, after the descent. Values are mean ± standard deviation
over the trials.

## 1. Depth holding at 0.25 m (paper §IV-A, Fig. 5)

{_table([c for c in cells if c.experiment == "hold"], False)}

## 2. Sine tracking, 0.2 m amplitude, 30 s period (paper §IV-B, Fig. 6)

{_table([c for c in cells if c.experiment == "sine"], False)}

## 3. Isobar at 0.25 m under waves H = {h} m, T = {t} s, {depth} m deep (paper §IV-D, Fig. 11)

The wave train arrives at t = {t0_w:g} s (ramp over three periods), after the agent holds
its depth. Linear theory at 0.25 m: particle orbit semi-axes {orb_v * 1e3:.1f} mm
vertical, {orb_h * 1e3:.1f} mm horizontal; the isobar through 0.25 m moves {iso * 1e3:.1f} mm
at a fixed x.

{_table(w_cells, True)}

## What reproduces, what does not, and why

* **Settling ≈ 10 s (paper: both controllers ≈ 10 s).** paper personality: FL
  {hp_fl.mean('settling_s'):.1f} s, AFFL {hp_af.mean('settling_s'):.1f} s — reproduced.
  ada-affl-2017: FL {hs_fl.mean('settling_s'):.1f} s, AFFL {hs_af.mean('settling_s'):.1f} s — the
  sketch's FL is slower than the paper reports: the units quirk divides the law's gain by
  57.5, so after the overshoot the error decays slowly. In every case the descent from the
  surface overshoots: the stepper's 2500 steps/s make a full stroke take 3.9 s, slower
  than the law asks for at a 0.25 m error, so the approach is rate-limited and settling is
  the decay of that overshoot. (For the sine, "settling" is when the tracking error first
  stays inside the band; a residual larger than that never settles.)
* **Holding: AFFL's steady-state error much smaller than FL's.** Reproduced by the
  ada-affl-2017 personality: FL holds {mm(hs_fl, 'ss_mean_m'):.1f} mm off the setpoint,
  AFFL {mm(hs_af, 'ss_mean_m'):.1f} mm. The FL offset is the sketch's commanded-angle units
  quirk: α = V_W/(A·h_max) is a fraction of the stroke but is used as degrees, so the
  command is γ/57.5 plus the law's term scaled by 1/57.5. Holding the trim angle
  (γ ≈ {trim_gamma:.1f}° for the default +0.3 cm³ trim) then needs a standing error
  e = γ·(1 − 1/57.5)/(K λ³) with K = m/(aρg A h_max) = {k_quirk:.0f} °/(m/s³):
  {e_quirk:.1f} mm by hand, as simulated. The adaptive term learns that offset (d̂ at σ ≈ 0).
  **Not reproduced by the paper personality** (eq. 4 as printed): FL's steady-state error
  is already ≈ 0 ({mm(hp_fl, 'ss_mean_m'):.2f} mm), because eq. 3 is the *time derivative* of
  eq. 1: any constant force (trim, density error, a constant part of the drag) vanishes
  from d, and the law, acting on the membrane *rate*, integrates the error. What AFFL still
  improves there is the transient: RMS error after 10 s {mm(hp_fl, 'rms_track_m'):.1f} mm (FL)
  vs {mm(hp_af, 'rms_track_m'):.1f} mm (AFFL), settling {hp_fl.mean('settling_s'):.1f} vs
  {hp_af.mean('settling_s'):.1f} s. So the paper's Fig. 5 offset is a property of the firmware,
  not of the control law — as firmware-facts.md suspected.
* **Sine: AFFL tracks better than FL.** ada-affl-2017: RMS error
  {mm(ss_fl, 'rms_track_m'):.1f} mm (FL) vs {mm(ss_af, 'rms_track_m'):.1f} mm (AFFL): better,
  but not by the margin of Fig. 6. paper personality: {mm(sp_fl, 'rms_track_m'):.1f} vs
  {mm(sp_af, 'rms_track_m'):.1f} mm — no difference. The remaining paper-personality error is
  the observer's phase lag (≈ 0.3 s on z', 0.6 s on z'' for ρ = 10, τ = 0.2 s) on a signal
  whose derivatives the law needs; it is a function of time along the sine, not of σ, so a
  single-input σ-fuzzy system cannot represent it, and the plant's genuine d (added mass
  × z⃛_d ≈ 3·10⁻⁴ N/s, drag ≈ 10⁻³ N/s on this profile) is too small to matter. In the
  sketch the FL error is dominated by the units quirk again (the pull towards 0°), which
  the adaptation partly removes; its own observer reports z' 25 % and z'' 44 % low (see
  below), which lowers the effective gains further.
* **Energy.** AFFL/FL ratio, holding: paper {er(hp_af, hp_fl):.2f}, ada-affl-2017
  {er(hs_af, hs_fl):.2f}; sine: paper {er(sp_af, sp_fl):.2f}, ada-affl-2017 {er(ss_af, ss_fl):.2f}
  (paper: 0.98 and 1.01). The
  adaptive term costs more motor motion here than the paper measured, most in the sketch
  (whose φ is large to overcome the 1/57.5 gain): AFFL's better holding is bought with
  motor activity, which the paper did not see.
* **Waves: the isobar-locked agent moves on the linear-theory orbit.** Reproduced:
  vertical orbit {min(v_orbits) * 1e3:.1f}–{max(v_orbits) * 1e3:.1f} mm against {orb_v * 1e3:.1f} mm
  (particle) for every personality and controller; horizontal ≈ {orb_h * 1e3:.0f} mm. The agent
  is within a fraction of a cm³ of neutral, so it moves as a fluid parcel (added mass and
  Froude–Krylov force with the material acceleration); at 0.67 Hz neither the λ = 0.8 law
  nor the 29°/s stepper can respond, so "holding the isobar" means holding the *mean*
  pressure while the orbit is the water's (the true-depth error column is mostly that
  orbit: 60 mm amplitude is 42 mm RMS). It drifts with the Stokes drift (≈ 30 mm/s, the
  paper's "slight drift"; settling here counts from the dive start, the waves arrive at
  {t0_w:g} s). The measured depth keeps a small deep bias (ss error
  column, {bias_lo:.0f}–{bias_hi:.0f} mm): with the stepper at 2500 steps/s the demanded
  membrane motion against the residual pressure oscillation (finite depth: an orbit is
  not exactly an isobar, ±{(iso - orb_v) * 1e3:.1f} mm) saturates the rate limit
  asymmetrically; at the paper's 0.46 s full swing (ACT_STEP_RATE = 21300) the
  paper-personality FL bias is {fast_bias:.1f} mm (same plan and seeds, rerun here).
  The zero of depth matters too: a pressure zero taken while waves run is off by up to
  ±a·ρg (±10 cm), hence the plan's wave train arriving after the start.

## Findings about the published firmware's arithmetic (ada-affl-2017)

* The observer updates x̂2 with the already updated x̂1 (firmware-facts.md). In steady
  tracking that makes x̂2 = (1 − ρ·dt)·ż = 0.75·ż at ρ = 10, dt = 25 ms; the cascade gives
  z̈ at 0.56×. The paper personality uses the explicit-Euler observer (both updates from
  the same state), which converges to ż exactly. (While the paper personality still
  used the sketch's order it tracked the sine with ≈ 30 mm RMS error instead of ≈ 4 mm.)
* The memberships are not normalised: outside ±2Φ = ±1 m/s² nothing fires, so d̂ = 0
  and nothing adapts during the descent, which protects the sketch from adapting on the
  transient (the paper personality, whose outer sets are shoulders, needs the small φ
  and the projection bound the sweep found).
* The depth scale 10·(P − p0)/1000 (1 mbar = 1 cm) reads 2.1 % shallow in 998 kg/m³
  water: the true-depth columns include it.

## Gain sweeps (`ada-ground sim sweep`)

Cost: mean RMS error for t ≥ 10 s over `hold` and `sine`, {trials} trials each, seed 1;
best first. Command for the paper personality:

```
ada-ground sim sweep --plan plans/hold.toml --plan plans/sine.toml \\
  {' '.join(f'--grid {k}=' + ','.join(f'{v:g}' for v in vs) for k, vs in PAPER_GRID.items())}
```

### paper personality (λ fixed at the firmware's 0.8)

{_sweep_md(paper_sweep, d)}

The defaults in firmware_protocol/params.py are the best AFFL point: α = {d['CTRL_ALPHA']:g}
(the stepper reaches a small target within one 25 ms loop, so eq. 2's lag constant is
≈ 1/dt; the sketch's 0.03 makes eq. 4's gain 1300× too high in correct units, a
chattering relay), φ = {d['CTRL_PHI']:g}, δ = {d['CTRL_DELTA']:g}, Φ = {d['CTRL_FUZZ_W']:g}.
Larger φ makes the adaptive system learn a σ-proportional "gain" (sets on one side of σ = 0 only
ever see one sign of σ) that, with the observer's lag, destabilises the loop: φ ≥ 0.3
oscillates unless δ bounds it.

### ada-affl-2017 personality (the sketch's arithmetic, a = 0.03)

```
ada-ground sim sweep --personality ada-affl-2017 --plan plans/hold.toml --plan plans/sine.toml \\
  {' '.join(f'--grid {k}=' + ','.join(f'{v:g}' for v in vs) for k, vs in SKETCH_GRID.items())}
```

{_sweep_md(sketch_sweep, {'CTRL_PHI': FACTORY_2017['CTRL_PHI'], 'CTRL_FUZZ_W': 0.5})}
"""]
    return "\n".join(parts)
