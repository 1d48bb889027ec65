"""The generated parts of docs/analysis.md: the report's own pipeline run on simulated dives.

Each block is markdown between ``<!-- BEGIN generated: NAME -->`` and its END marker;
``make validation`` replaces them (:func:`ada_ground.experiments.validate.replace_block`),
tests/test_validation_doc.py checks the cheap ones. Dives: the shipped plans, 4 trials,
the plans' own seeds, analysed exactly as ``analyse report`` analyses log folders.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.signal import savgol_coeffs

from ada_ground.experiments.docfigs import aliasing_figure
from ada_ground.experiments.trials import batch_trials
from ada_ground.sim.batch import simulate, simulate_plan, trial_folder
from ada_ground.sim.plan import load_plan
from ada_ground.sim.waves import orbit_semi_axes, wave_number
from analysis import dhat as dhat_mod
from analysis.energy import COMMON_RATE_HZ, motor_energy
from analysis.pipeline import Report, analyse
from analysis.spectrum import amplitude_spectrum
from analysis.trajectory import DEFAULT_DIFF, noise_gains
from firmware_protocol import eeprom_v1
from firmware_protocol import logfolder as lf
from firmware_protocol.builds import PUBLISHED_BUILD

ALIASING_PNG = "dhat-aliasing.png"
TRIALS = 4
RUNS = (("paper", "hold"), ("paper", "sine"), ("ada-affl-2017", "hold-2017"),
        ("ada-affl-2017", "sine-2017"))


@lru_cache(maxsize=8)
def _report(personality: str, plan_name: str) -> Report:
    plan = load_plan(plan_name)
    trials = []
    for ctl in ("fl", "affl"):
        res = simulate_plan(plan, personality=personality, controller=ctl, trials=TRIALS)
        trials += batch_trials(res, plan.name, f"{ctl}-")
    return analyse(trials)


def differentiator_block() -> str:
    """The Savitzky–Golay filter's gains, computed from its coefficients."""
    dt = 0.025
    n = DEFAULT_DIFF.window_samples(dt)
    h2 = savgol_coeffs(n, DEFAULT_DIFF.polyorder, deriv=2, delta=dt, use="conv")
    k = np.arange(n) - n // 2

    def gain2(f: float) -> float:  # |H(f)| / (2πf)² of the second-derivative filter
        w = 2 * math.pi * f
        return float(abs(np.sum(h2 * np.exp(-1j * w * k * dt)))) / w**2

    g0, g1, _ = noise_gains(n, DEFAULT_DIFF.polyorder, dt)
    h2d = savgol_coeffs(n, DEFAULT_DIFF.polyorder, deriv=2, delta=dt, use="dot")
    g2 = float(np.sqrt(np.sum(h2d**2)))
    return (f"At 40 Hz the window is {n} samples. Gain on z̈: {gain2(0.4):.3f} at 0.4 Hz, "
            f"{gain2(1 / 1.5):.3f} at 0.67 Hz (1.5 s waves). White depth noise of 0.1 mm RMS "
            f"becomes {0.1 * g0:.3f} mm on the smoothed depth, {0.1 * g1:.2f} mm/s on ż and "
            f"{0.1 * g2:.2f} mm/s² on z̈.")


def energy_block() -> str:
    """Ē per (personality, plan, controller) at the common rate and every loop, and one
    published dive read from its EEPROM image and from its 40 Hz log."""
    rows = [f"| dives | controller | Ē at {COMMON_RATE_HZ:g} Hz, motor angle [rad²/s] | "
            "Ē every loop [rad²/s] | same at 2 Hz with the gear angle [rad²/s] | "
            "loops at the rate limit |", "|---|---|---|---|---|---|"]
    for pers, plan in RUNS:
        rep = _report(pers, plan)
        for g, st in rep.by_experiment_controller.items():
            exp, ctrl = g.split("/", 1)
            rows.append(f"| `{pers}`, {exp} | {ctrl} | {st['energy'].mean:.3g} | "
                        f"{st['energy_loop_rad2_s'].mean:.3g} | "
                        f"{st['energy_gear_rad2_s'].mean:.3g} | "
                        f"{st['rate_limit_share'].mean:.2f} |")
    one = simulate(PUBLISHED_BUILD, personality="ada-affl-2017", trials=1, seed=1,
                   plant={"z0_m": load_plan("hold-2017").plant["z0_m"]})
    images, frames = trial_folder(one, 0)
    rec = eeprom_v1.to_frame(eeprom_v1.decode(images[lf.EEPROM_BIN]), period_s=0.5)
    sam = frames[lf.SAMPLES_40HZ]
    e2 = motor_energy(rec["t_s"].to_numpy(), rec["gamma_deg"].to_numpy())
    e40 = motor_energy(sam["t_s"].to_numpy(), sam["gamma_deg"].to_numpy())
    return ("\n".join(rows) + "\n\nOne published-build dive (φ_s = 0, published start, seed 1): "
            f"from its EEPROM image E = {e2.e_motor_rad2_s:.4g} rad²/s, from its 40 Hz log "
            f"E = {e40.e_motor_rad2_s:.4g} rad²/s (both at {COMMON_RATE_HZ:g} Hz; they differ "
            f"by the EEPROM's 10⁻⁴° truncation of γ), and every loop "
            f"{e40.e_loop_motor_rad2_s:.4g} rad²/s.")


def waves_block() -> str:
    """The waves dives through the report's wave computation."""
    plan = load_plan("waves")
    out = []
    for pers in ("paper", "ada-affl-2017"):
        trials = []
        for ctl in ("fl", "affl"):
            res = simulate_plan(plan, personality=pers, controller=ctl, trials=TRIALS)
            trials += batch_trials(res, plan.name, f"{ctl}-")
        ws = [r.waves for r in analyse(trials).results if r.waves is not None]
        out.append(f"`{pers}`: period {np.mean([w.vertical_period_s for w in ws]):.3f} s, "
                   f"vertical {1e3 * min(w.vertical_amplitude_m for w in ws):.0f}–"
                   f"{1e3 * max(w.vertical_amplitude_m for w in ws):.0f} mm, horizontal "
                   f"{1e3 * min(w.horizontal_amplitude_m for w in ws):.0f}–"
                   f"{1e3 * max(w.horizontal_amplitude_m for w in ws):.0f} mm, drift "
                   f"{1e3 * min(w.drift_m_s for w in ws):.0f}–"
                   f"{1e3 * max(w.drift_m_s for w in ws):.0f} mm/s")
    h, t, depth = (plan.plant["wave_height_m"], plan.plant["wave_period_s"],
                   plan.plant.get("water_depth_m", 1.0))
    orb_h, orb_v = orbit_semi_axes(h, t, depth, 0.25)
    k, w, a = wave_number(t, depth), 2 * math.pi / t, h / 2
    stokes = a**2 * w * k * math.cosh(2 * k * (depth - 0.25)) / (2 * math.sinh(k * depth) ** 2)
    return ("The simulator's waves dives (4 trials per controller) give " + "; ".join(out)
            + f" (linear theory at 0.25 m: {1e3 * orb_v:.0f} mm vertical, {1e3 * orb_h:.0f} mm "
            f"horizontal, Stokes drift {1e3 * stokes:.0f} mm/s; the fitted drift includes the "
            "agent's own slow horizontal motion).")


def sims_block() -> str:
    """What the simulator's dives show, through the report."""
    lines = []
    for pers, plan in RUNS:
        rep = _report(pers, plan)
        st = rep.by_experiment_controller
        for g in st:
            exp, ctrl = g.split("/", 1)
            s = st[g]
            dom = s["dhat_dominant_hz"]
            settle = s["settling_time_s"]
            settle_txt = (f"settling {settle.mean:.1f} s" if settle.n else
                          "never settles inside the band")
            lines.append(
                f"* `{pers}` {exp} {ctrl}: {settle_txt}, steady "
                f"z̃ {100 * s['steady_state_error_m'].mean:+.2f} cm, ε̂ or m⁻¹|d| "
                f"{s['bound_m_s3'].mean:.4f} m/s³ (sensor noise alone: "
                f"{s['bound_noise_m_s3'].mean:.4f})"
                + (f", dominant d̂ mode {dom.mean:.2f} Hz" if dom.n else ""))
        share = rep.compensated.get(load_plan(plan).name)
        if share is not None and math.isfinite(share):
            lines.append(f"  — compensated share 1 − ε̂/m⁻¹|d| = {100 * share:.0f} % "
                         "(paper ≈ 80 %)")
    return "\n".join(lines)


def aliasing_png() -> bytes:
    """d̂ of one AFFL hold dive of the published arithmetic (hold-2017): from the 40 Hz
    replay and from its 2 Hz records, the first 10 s (the descent) left out."""
    plan = load_plan("hold-2017")
    res = simulate_plan(plan, controller="affl", trials=1)
    t = batch_trials(res, plan.name)[0]
    rep = dhat_mod.dhat(t.records_2hz, t.samples_40hz, t.params, t.personality)
    log = dhat_mod.dhat(t.records_2hz, None, t.params, t.personality)
    assert rep is not None and log is not None
    s40 = amplitude_spectrum(rep.d_hat_n_s[rep.t_s >= 10.0], rep.fs_hz)
    s2 = amplitude_spectrum(log.d_hat_n_s[log.t_s >= 10.0], log.fs_hz)
    above = [p for p in s40.peaks if p.freq_hz > 1.0]
    known = above[0].freq_hz if above else 1.6
    return aliasing_figure(s40.freq_hz, s40.amplitude, s2.freq_hz, s2.amplitude, known)


def blocks() -> dict[str, str]:
    """Every generated block of docs/analysis.md by name."""
    return {"analysis-differentiator": differentiator_block(), "analysis-energy": energy_block(),
            "analysis-waves": waves_block(), "analysis-sims": sims_block()}
