"""docs/validation.md as text: the experiments' tables and what they show (the closed-loop
and map sections are :mod:`ada_ground.experiments.validation_science`). Every number is
formatted from a computed result; the prose around it states the mechanism."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd

from ada_ground.control.hardware import (
    ALPHA_MAX_DEG,
    DT_S,
    G_M_S2,
    MAX_COUNT,
    STEP_DEG,
    V_STROKE_M3,
)
from ada_ground.experiments import validation_science as sci
from ada_ground.experiments.cells import EXPERIMENTS, PAPER_GRID, SKETCH_GRID, Cell
from ada_ground.experiments.loopstudy import CaseResult
from ada_ground.sim.plan import load_plan
from ada_ground.sim.plant import PlantConfig
from ada_ground.sim.waves import isobar_amplitude, orbit_semi_axes
from analysis.energy import COMMON_RATE_HZ
from firmware_protocol.builds import FACTORY_2017, PUBLISHED_BUILD, factory_params
from firmware_protocol.params import BY_NAME

FIGURES = {"start": "fig5-starts.png", "poles": "loop-poles.png",
           "overlay": "loop-spectra.png", "mode": "map-dhat-mode.png",
           "energy": "map-energy.png", "ratelimit": "map-rate-limit.png",
           "error": "map-error.png", "observations": "map-observations.png"}
MAP_FIGURES = {
    "mode": ([("dhat_mode_hz", "d̂ mode, 40 Hz [Hz]"),
              ("dhat_mode_2hz_hz", "d̂ mode, 2 Hz samples [Hz]")],
             "Dominant d̂ mode (Welch, 0.05–2 Hz), AFFL", "{:.2f}", "linear"),
    "energy": ([("energy_ratio", "Ē_AFFL/Ē_FL at 2 Hz"),
                ("energy_loop_ratio", "Ē_AFFL/Ē_FL every loop")],
               "Motor energy ratio AFFL/FL (eq. 22)", "{:.2f}", "log"),
    "ratelimit": ([("rate_limit_affl", "AFFL"), ("rate_limit_fl", "FL")],
                  "Share of 25 ms loops at the stepper's rate limit", "{:.2f}", "linear"),
    "error": ([("rms_ratio", "RMS_AFFL/RMS_FL"), ("sse_affl_mm", "AFFL mean z̃, last 20 s [mm]")],
              "Tracking: RMS error after the descent (ratio) and steady-state error",
              "{:.2f}", "linear"),
}


def _pm(cell: Cell, name: str, scale: float, digits: int) -> str:
    m, s = cell.mean(name) * scale, cell.sd(name) * scale
    if math.isnan(m):
        return "n/a"
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def _sci(x: float) -> str:
    if not math.isfinite(x):
        return "n/a"
    e = int(math.floor(math.log10(abs(x)))) if x else 0
    return f"{x / 10**e:.2f}·10^{e}" if x else "0"


def experiment_table(cells: Sequence[Cell], waves: bool = False) -> str:
    """The markdown table of one experiment's cells."""
    head = ("| personality | plan (start) | controller | settling [s] | ss error mean [mm] | "
            "ss error RMS [mm] | RMS error t≥10 s [mm] | RMS true-depth error [mm] | "
            f"E at {COMMON_RATE_HZ:g} Hz [rad²/s] | E every loop [rad²/s] | "
            "loops at the rate limit | d̂ mode [Hz] |")
    cols = 12
    if waves:
        head += " vertical orbit [mm] | horizontal orbit [mm] |"
        cols += 2
    rows = [head, "|" + "---|" * cols]
    for c in cells:
        settle = _pm(c, "settling_s", 1, 1)
        if c.unsettled():
            settle += f" ({c.unsettled()} of {len(c.metrics)} never settle)"
        start = "published" if load_plan(c.plan).params.get("DIVE_START") == 1 else "surface"
        mode = c.mean("dhat_dominant_hz")
        row = (f"| {c.personality} | {c.plan} ({start}) | {c.controller.upper()} | {settle} | "
               f"{_pm(c, 'ss_mean_m', 1e3, 1)} | {_pm(c, 'ss_rms_m', 1e3, 1)} | "
               f"{_pm(c, 'rms_track_m', 1e3, 1)} | {_pm(c, 'rms_track_true_m', 1e3, 1)} | "
               f"{_sci(c.mean('energy_rad2_s'))} | {_sci(c.mean('energy_loop_rad2_s'))} | "
               f"{c.mean('rate_limit_share'):.2f} | "
               f"{'–' if math.isnan(mode) else f'{mode:.2f}'} |")
        if waves:
            row += (f" {_pm(c, 'orbit_vertical_m', 1e3, 1)} | "
                    f"{_pm(c, 'orbit_horizontal_m', 1e3, 1)} |")
        rows.append(row)
    return "\n".join(rows)


def get(cells: Sequence[Cell], exp: str, plan: str, ctl: str, pers: str | None = None) -> Cell:
    """The cell of (experiment, plan, controller[, personality])."""
    return next(c for c in cells if (c.experiment, c.plan, c.controller) == (exp, plan, ctl)
                and (pers is None or c.personality == pers))


def _sweep_md(frame: pd.DataFrame, chosen: dict[str, float], top: int = 8) -> str:
    cols = [c for c in frame.columns if c != "stable"]
    lines = ["| rank | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for i, row in frame.iterrows():
        if i >= top and not all(row[k] == v for k, v in chosen.items()):
            continue
        vals = [f"{row[c] * 1e3:.2f} mm" if c.endswith("_m") else f"{row[c]:.4g}"
                for c in cols]
        mark = " **(default)**" if all(row[k] == v for k, v in chosen.items()) else ""
        lines.append(f"| {int(i) + 1}{mark} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def _grid_cmd(grid: dict[str, list[float]]) -> str:
    return " ".join(f"--grid {k}=" + ",".join(f"{v:g}" for v in vs) for k, vs in grid.items())


HEADER = """# Validation of the simulated ADA against the paper

Generated by `make validation` (`ada-ground sim validate`, ada_ground/experiments/); every
number and figure below comes from the code, none is typed by hand, and
tests/test_validation_doc.py fails when this file no longer matches what the code
produces for the seeds stated. {trials} trials per cell, {seed_txt}. Plans: `plans/*.toml`
(`hold`, `sine`, `waves` start at the surface; `hold-2017`, `sine-2017` start as the
published sketch does: held at {held:g} m until P ≥ {p_start:g} mbar, homing, 1 s, depth
zero there, so z_d is below the start point). Plant defaults and their sources:
docs/simulator.md. Gains: the parameter table's defaults for `paper` (the sweep at the
end), for `ada-affl-2017` the published sketch's constants (a = 0.03, Φ = 0.5) with
φ = {phi17:g} kg/s² (φ_s = φ/m = {phis17:.2f} 1/s²; the published build compiles φ_s = 0,
i.e. plain FL; FL rows use CTRL_KIND = 0).

How each figure is computed (ada_ground/experiments/metrics.py with the report's own
definitions, docs/analysis.md): e = z − z_d with z the firmware's own depth from
pressure (what a log holds); *settling*: first time after which e stays within
max(10 % of its initial value, 1 cm) around its own steady value (NaN if only inside the
last 20 s); *ss error*: mean and RMS of e over the last 20 s; *RMS error*: over t ≥ 10 s;
*true-depth error*: the same against the true depth; *energy*: eq. 22, ∫γ̇² dt with γ the
motor angle in rad (256 × the gear angle), at the common {rate:g} Hz of every log (the
EEPROM instants) and, under its own name, at every 25 ms loop; *loops at the rate limit*:
share of loops in which the stepper made its whole budget; *d̂ mode*: the largest
amplitude in 0.05–2 Hz of the Welch spectrum of the 40 Hz d̂ (16 s Hann segments, the
first 10 s skipped); *orbit*: amplitude of the true vertical and horizontal motion at
its dominant wave frequency. Values are mean ± standard deviation over the trials. The
paper's Ē are 26.06 (AFFL) / 26.54 (FL) holding and 26.32 / 26.09 tracking, in an unstated
unit of γ and rate: compare ratios (0.98, 1.01).
"""


def render(cells: Sequence[Cell], cases: Sequence[CaseResult], maps: pd.DataFrame,
           paper_sweep: pd.DataFrame, sketch_sweep: pd.DataFrame, trials: int,
           seed: int | None) -> str:
    """The whole of docs/validation.md."""
    pub = load_plan("hold-2017")
    waves = load_plan("waves")
    h, t = waves.plant["wave_height_m"], waves.plant["wave_period_s"]
    depth = waves.plant.get("water_depth_m", 1.0)
    orb_h, orb_v = orbit_semi_axes(h, t, depth, 0.25)
    iso = isobar_amplitude(h, t, depth, 0.25)
    parts = [HEADER.format(
        trials=trials, seed_txt="each plan's own seed" if seed is None else f"seed {seed}",
        held=pub.plant["z0_m"], p_start=pub.params["DIVE_START_P"],
        phi17=FACTORY_2017["CTRL_PHI"],
        phis17=FACTORY_2017["CTRL_PHI"] / BY_NAME["MODEL_MASS"].default,
        rate=COMMON_RATE_HZ)]
    by = {e: [c for c in cells if c.experiment == e] for e in EXPERIMENTS}
    parts.append("## 1. Depth holding at 0.25 m (paper §IV-A, Fig. 5)\n\n"
                 + experiment_table(by["hold"]) + "\n")
    parts.append("## 2. Sine tracking, 0.2 m amplitude, 30 s period (paper §IV-B, Fig. 6)\n\n"
                 + experiment_table(by["sine"]) + "\n")
    parts.append(f"## 3. Isobar at 0.25 m under waves H = {h} m, T = {t} s, {depth} m deep "
                 f"(paper §IV-D, Fig. 11)\n\nThe wave train arrives at t = "
                 f"{waves.plant.get('wave_start_s', 0.0):g} s (ramp over three periods), after "
                 f"the agent holds its depth. Linear theory at 0.25 m: particle orbit "
                 f"semi-axes {orb_v * 1e3:.1f} mm vertical, {orb_h * 1e3:.1f} mm horizontal; "
                 f"the isobar through 0.25 m moves {iso * 1e3:.1f} mm at a fixed x.\n\n"
                 + experiment_table(by["waves"], waves=True) + "\n")
    parts.append(sci.start_section(cells, FIGURES["start"]))
    parts.append(sci.loop_section(cases, FIGURES))
    parts.append(sci.maps_section(maps, FIGURES))
    parts.append(sci.hypotheses_section(cells, cases, maps))
    parts.append(reproduces(cells, orb_v, orb_h, iso))
    parts.append(findings())
    parts.append(sweeps(paper_sweep, sketch_sweep, trials))
    return "\n".join(parts)


def reproduces(cells: Sequence[Cell], orb_v: float, orb_h: float, iso: float) -> str:
    """What reproduces, what does not, and why (from the tables above)."""
    g = lambda e, p, c, pers=None: get(cells, e, p, c, pers)  # noqa: E731
    hp_fl, hp_af = g("hold", "hold", "fl", "paper"), g("hold", "hold", "affl", "paper")
    hs_fl, hs_af = g("hold", "hold", "fl", "ada-affl-2017"), g("hold", "hold", "affl",
                                                                "ada-affl-2017")
    hq_fl, hq_af = g("hold", "hold-2017", "fl"), g("hold", "hold-2017", "affl")
    sp_fl, sp_af = g("sine", "sine", "fl", "paper"), g("sine", "sine", "affl", "paper")
    sq_fl, sq_af = g("sine", "sine-2017", "fl"), g("sine", "sine-2017", "affl")
    w_cells = [c for c in cells if c.experiment == "waves"]
    v_orbits = [c.mean("orbit_vertical_m") for c in w_cells]
    h_orbits = [c.mean("orbit_horizontal_m") for c in w_cells]
    mm = lambda c, n: c.mean(n) * 1e3  # noqa: E731
    pub = factory_params("ada-affl-2017", PUBLISHED_BUILD)
    trim = PlantConfig().trim_cm3
    trim_gamma = -trim * 1e-6 / V_STROKE_M3 * ALPHA_MAX_DEG
    k_quirk = pub["MODEL_MASS"] / (pub["CTRL_ALPHA"] * pub["MODEL_RHO"] * G_M_S2 * V_STROKE_M3)
    e_quirk = trim_gamma * (1 - 1 / ALPHA_MAX_DEG) / (k_quirk * pub["CTRL_LAMBDA"] ** 3) * 1e3
    rate = pub["ACT_STEP_RATE"]
    stroke_s = MAX_COUNT / rate
    wave_hz = 1.0 / load_plan("waves").plant["wave_period_s"]
    er = lambda a, b, n="energy_rad2_s": a.mean(n) / b.mean(n)  # noqa: E731
    return f"""## What reproduces, what does not, and why

* **Settling ≈ 10 s (paper: both controllers ≈ 10 s).** paper personality from the
  surface: FL {hp_fl.mean('settling_s'):.1f} s, AFFL {hp_af.mean('settling_s'):.1f} s; the
  published arithmetic from the surface: FL {hs_fl.mean('settling_s'):.1f} s, AFFL
  {hs_af.mean('settling_s'):.1f} s, from the published start FL {hq_fl.mean('settling_s'):.1f} s,
  AFFL {hq_af.mean('settling_s'):.1f} s. From the surface every descent is rate-limited
  ({rate:g} steps/s: a full stroke takes {stroke_s:.1f} s) and starts half out of the water,
  so settling is
  the decay of the overshoot; from the published start the agent is fully submerged and
  homed when the loop starts, and only 0.25 m has to be covered.
* **Holding: AFFL's steady-state error much smaller than FL's.** Reproduced by the
  published arithmetic from both starts: FL holds {mm(hs_fl, 'ss_mean_m'):.1f} mm (surface) /
  {mm(hq_fl, 'ss_mean_m'):.1f} mm (published start) off the setpoint, AFFL
  {mm(hs_af, 'ss_mean_m'):.1f} / {mm(hq_af, 'ss_mean_m'):.1f} mm. The FL offset is the sketch's
  commanded-angle units quirk: α = V_W/(A·h_max) is a fraction of the stroke but is used as
  degrees, so the command is γ/57.5 plus the law's term scaled by 1/57.5, and holding the
  trim angle (γ ≈ {trim_gamma:.1f}° for the default {trim:+g} cm³ trim) needs a standing error
  e = γ·(1 − 1/57.5)/(K λ³), K = m/(aρg A h_max) = {k_quirk:.0f} °/(m/s³): {e_quirk:.1f} mm by
  hand. The adaptive term learns that offset (d̂ at σ ≈ 0). **Not reproduced by the paper
  personality** (eq. 4 as printed): FL's steady-state error is already ≈ 0
  ({mm(hp_fl, 'ss_mean_m'):.2f} mm), because eq. 3 is the time derivative of eq. 1: a constant
  force vanishes from d and the law, acting on the membrane rate, integrates the error.
  What AFFL improves there is the transient (RMS error after 10 s {mm(hp_fl, 'rms_track_m'):.1f}
  mm FL vs {mm(hp_af, 'rms_track_m'):.1f} mm AFFL). The paper's Fig. 5 offset is a property of
  the firmware, not of the control law.
* **Sine: AFFL tracks better than FL.** Published arithmetic (published start): RMS error
  {mm(sq_fl, 'rms_track_m'):.1f} mm (FL) vs {mm(sq_af, 'rms_track_m'):.1f} mm (AFFL): better, but
  not by Fig. 6's margin. paper personality: {mm(sp_fl, 'rms_track_m'):.1f} vs
  {mm(sp_af, 'rms_track_m'):.1f} mm — no difference: the remaining error is the observer's lag
  on a signal whose derivatives the law needs, a function of time along the sine, not of σ,
  which a single-input σ-fuzzy system cannot represent.
* **Energy.** AFFL/FL ratio at the common {COMMON_RATE_HZ:g} Hz, holding: paper
  {er(hp_af, hp_fl):.2f}, published arithmetic {er(hs_af, hs_fl):.2f} (surface) /
  {er(hq_af, hq_fl):.2f} (published start); sine: paper {er(sp_af, sp_fl):.2f}, published
  {er(sq_af, sq_fl):.2f}. Every loop (40 Hz): holding {er(hp_af, hp_fl, 'energy_loop_rad2_s'):.2f}
  / {er(hq_af, hq_fl, 'energy_loop_rad2_s'):.2f}, sine {er(sp_af, sp_fl, 'energy_loop_rad2_s'):.2f}
  / {er(sq_af, sq_fl, 'energy_loop_rad2_s'):.2f} (paper: 0.98, 1.01). Where the every-loop ratio
  is near 1 while the 2 Hz ratio is not, both controllers' stepping is dominated by the rate
  limit (the loops-at-limit column); section 6 maps where parity holds.
* **Waves: the isobar-locked agent moves on the linear-theory orbit.** Reproduced: vertical
  orbit {min(v_orbits) * 1e3:.1f}–{max(v_orbits) * 1e3:.1f} mm against {orb_v * 1e3:.1f} mm
  (particle) for every personality and controller, horizontal {min(h_orbits) * 1e3:.1f}–
  {max(h_orbits) * 1e3:.1f} mm against {orb_h * 1e3:.1f} mm: within a
  fraction of a cm³ of neutral the agent moves as a fluid parcel, and at {wave_hz:.2f} Hz
  neither the λ = {pub['CTRL_LAMBDA']:g} law nor the {rate * STEP_DEG:.0f}°/s stepper responds,
  so holding the isobar means holding the mean pressure while the orbit is the water's
  (the true-depth error column is mostly that orbit). In finite depth an orbit is not an
  isobar (±{(iso - orb_v) * 1e3:.1f} mm); the measured depth's small deep bias comes from the
  rate limit acting against that residual oscillation asymmetrically.
"""


def findings() -> str:
    """What the published arithmetic does that the paper's equations do not."""
    pub = factory_params("ada-affl-2017", PUBLISHED_BUILD)
    rho_dt = pub["OBS_RHO"] * DT_S
    phi_w = pub["CTRL_FUZZ_W"]
    rho_w = PlantConfig().rho_water
    scale = rho_w * G_M_S2 * 1e-4
    return f"""## Findings about the published firmware's arithmetic (ada-affl-2017)

* The observer updates x̂2 with the already updated x̂1 (firmware-facts.md). In steady
  tracking that makes x̂2 = (1 − ρ·dt)·ż = {1 - rho_dt:.2f}·ż at ρ = {pub['OBS_RHO']:g},
  dt = {1e3 * DT_S:g} ms; the cascade gives z̈ at {(1 - rho_dt) ** 2:.2f}×. The paper
  personality uses the explicit-Euler observer (both updates from the same state), which
  converges to ż exactly.
* The memberships are not normalised: outside ±2Φ = ±{2 * phi_w:g} m/s² nothing fires, so
  d̂ = 0 and nothing adapts during a fast descent; near σ = 0 the central set is only
  ±Φ/40 = ±{phi_w / 40:g} m/s² wide, narrower than the σ noise at OSR
  {pub['SENS_OSR']:g}, so d̂ switches between learned values every few loops (section 5).
* The depth scale 10·(P − p0)/1000 (1 mbar = 1 cm) reads {100 * (1 - scale):.1f} % shallow
  in {rho_w:g} kg/m³ water: the true-depth columns include it.
* `phi_s` of the sketch is CTRL_PHI / m (its D is the paper's −D/m): a published φ_s = 1
  is CTRL_PHI = {pub['MODEL_MASS']:g} kg/s². Plan files and `--params` accept the sketch's
  constants by their own names in a `[sketch]` table (firmware_protocol/sketch.py
  converts).
"""


def sweeps(paper_sweep: pd.DataFrame, sketch_sweep: pd.DataFrame, trials: int) -> str:
    """The gain sweeps behind the defaults."""
    d = {k: BY_NAME[k].default for k in PAPER_GRID}
    return f"""## Gain sweeps (`ada-ground sim sweep`)

Cost: mean RMS error for t ≥ 10 s over `hold` and `sine`, {trials} trials each, seed 1;
best first.

```
ada-ground sim sweep --plan hold --plan sine {_grid_cmd(PAPER_GRID)}
```

### paper personality (λ fixed at the firmware's 0.8)

{_sweep_md(paper_sweep, d)}

The defaults in firmware_protocol/params.py are the best AFFL point: α = {d['CTRL_ALPHA']:g}
(the stepper reaches a small target within one 25 ms loop, so eq. 2's lag constant is
≈ 1/dt), φ = {d['CTRL_PHI']:g} kg/s², δ = {d['CTRL_DELTA']:g}, Φ = {d['CTRL_FUZZ_W']:g}. Larger φ
makes the loop oscillate unless δ bounds D: section 5 shows why (the adaptive integral
pushes the 0.3 Hz pair over the stability limit).

### ada-affl-2017 personality (the sketch's arithmetic, a = 0.03)

```
ada-ground sim sweep --personality ada-affl-2017 --plan hold --plan sine {_grid_cmd(SKETCH_GRID)}
```

{_sweep_md(sketch_sweep, {'CTRL_PHI': FACTORY_2017['CTRL_PHI'], 'CTRL_FUZZ_W': 0.5})}
"""
