"""The SITL firmware against the Python agent: same plant, noise seed and plan.

ada-affl-2017 computes in float on both sides, operation for operation: the EEPROM v1
and RAM images are equal byte for byte. paper computes in float64 in Python and float in
the firmware, so the two agree exactly only until float rounding first flips a motor step
(about half of the 64 s dives); the tolerances after that are derived in docs/firmware.md
("Agreement with the Python agent") and computed here by :func:`paper_tolerance`.
"""

from __future__ import annotations

import numpy as np
import pytest
from _sitl import dive, pair

from ada_ground.control.hardware import G_M_S2, STEP_DEG, V_STROKE_M3
from ada_ground.sim.agent import plant_config
from analysis.inputs import Trial, controller_of, experiment_of
from analysis.pipeline import analyse
from analysis.tables import summary_table
from firmware_protocol import eeprom_v1, eeprom_v2, ramlog
from firmware_protocol.builds import PUBLISHED_BUILD
from firmware_protocol.params import complete

HOLD = {"DIVE_DURATION": 64.0}
SINE = {"DIVE_DURATION": 64.0, "PROF_KIND": 1, "PROF_AMPL": 0.2, "PROF_PERIOD": 30.0}
WAVES = ({"DIVE_DURATION": 64.0, "PROF_KIND": 3},
         {"wave_height_m": 0.2, "wave_period_s": 1.5, "wave_start_s": 15.0})
V_STEP_M3 = V_STROKE_M3 * STEP_DEG / 57.5  # one motor step of membrane volume, 1 mm^3


def both(params, personality, seed, plant=None):
    a, b = pair(params, personality, seed, plant)
    return a, b, dive(a), dive(b)


@pytest.mark.parametrize("ctrl", [0, 1], ids=["FL", "AFFL"])
@pytest.mark.parametrize("plan", ["hold", "waves"])
def test_ada_affl_2017_images_are_byte_identical(ctrl, plan):
    params, plant = (dict(HOLD), None) if plan == "hold" else (dict(WAVES[0]), WAVES[1])
    params["CTRL_KIND"] = ctrl
    sim, sitl, trace_a, trace_b = both(params, "ada-affl-2017", seed=4, plant=plant)
    assert trace_a == trace_b  # the same dive state and true depth in every loop
    la, lb = sim.logs(), sitl.logs()
    assert la[1] == lb[1] and la[2] == lb[2]
    assert eeprom_v1.decode(la[1]).n_records == 128
    assert ramlog.decode(lb[2]).n_records == 2560


def test_the_published_build_is_byte_identical():
    sim, sitl, trace_a, trace_b = both(dict(PUBLISHED_BUILD), "ada-affl-2017", seed=7)
    assert trace_a == trace_b
    assert sim.logs() == sitl.logs()


# --- paper ----------------------------------------------------------------------------------
def paper_tolerance(params, plant=None) -> dict[str, float]:
    """The bounds of docs/firmware.md, from the parameters and the plant.

    q: one output step of the sensor (1 Pa) as depth. The two agents read their own true
    depths with the same noise, and each holds its *measured* depth, so their readings
    differ by at most the quantisation of a true-depth difference that stays within two
    steps: |dz_m| <= 3 q. Moving the agent by 3 q within the closed loop's time 1/lambda
    takes dF = m_eff (3 q) lambda^2, i.e. dF / (rho g V_step) motor steps, twice that at the
    peak of the triple-pole response: |dgamma|. The command adds the law's response to the
    reading difference, 0.65 step per Pa: |dalpha|. d_hat integrates dt phi sigma, whose
    difference is at most lambda^2 (3 q) steady plus the observer's first-loop impulse."""
    p = complete(params)
    cfg = plant_config(plant)
    rho, g, lam = p["MODEL_RHO"], G_M_S2, p["CTRL_LAMBDA"]
    q = 1.0 / (rho * g)
    m_eff = cfg.mass_kg * (1.0 + cfg.added_mass_coef)
    steps = 2.0 * m_eff * 3.0 * q * lam**2 / (cfg.rho_water * g * V_STEP_M3)
    gamma = steps * STEP_DEG
    n = round(p["DIVE_DURATION"] / 0.025)
    gain = p["OBS_RHO"] * 0.025 / p["OBS_TAU"]
    dsigma = 3.0 * q * (gain**2 + 2 * lam * gain + lam**2)
    return {"z_m": 3.0 * q, "gamma_deg": gamma, "alpha_cmd_deg": gamma + 3 * 0.65 * STEP_DEG,
            "d_hat_n_s": max(0.025 * p["CTRL_PHI"] * dsigma * n, 1e-5)}


def first_divergence(ram_a: bytes, ram_b: bytes) -> int:
    """The first 40 Hz loop whose RAM sample differs (its count, if none)."""
    a, b = (ramlog.decode(x).samples for x in (ram_a, ram_b))
    diff = np.flatnonzero(np.any(a != b, axis=1))
    return int(diff[0]) if diff.size else len(a)


@pytest.mark.parametrize("ctrl", [0, 1], ids=["FL", "AFFL"])
@pytest.mark.parametrize("plan,seed", [("hold", 2), ("hold", 3), ("sine", 1), ("sine", 3)])
def test_paper_agrees_exactly_until_a_step_flips_and_within_the_tolerance_after(ctrl, plan,
                                                                                 seed):
    params = dict(HOLD if plan == "hold" else SINE, CTRL_KIND=ctrl)
    sim, sitl, _, _ = both(params, "paper", seed)
    la, lb = sim.logs(), sitl.logs()
    ea, eb = eeprom_v2.decode(la[1]), eeprom_v2.decode(lb[1])
    assert ea.n_records == eb.n_records == 128 and la[1][:60] == lb[1][:60]  # the header
    k = first_divergence(la[2], lb[2])
    # before the first flip: the same samples, every record field within one LSB
    rec = k // 20
    assert np.abs(ea.counts[:rec].astype(int) - eb.counts[:rec].astype(int)).max(initial=0) <= 1
    # after it: the derived bounds
    tol = paper_tolerance(params)
    ra, rb = (ramlog.decode(x).samples.astype(float) for x in (la[2], lb[2]))
    assert np.abs(ra[:, 0] - rb[:, 0]).max() <= tol["z_m"]
    assert np.abs(ra[:, 1] - rb[:, 1]).max() <= tol["gamma_deg"]
    va, vb = ea.values(), eb.values()
    cols = {f: i for i, f in enumerate(eeprom_v2.LAYOUTS[1])}
    for name in ("z_m", "alpha_cmd_deg", "gamma_deg", "d_hat_n_s"):
        lsb = eeprom_v2.lsb_value(eeprom_v2.to_scale(eeprom_v2.DEFAULT_SCALES[name]))
        worst = np.abs(va[:, cols[name]] - vb[:, cols[name]]).max()
        assert worst <= tol[name] + lsb, (name, worst, tol[name])


def test_most_paper_dives_are_exact_for_a_while():
    """The drift detector: float rounding flips the first step only after many loops, so
    a change of the law in either agent shows up as a difference in the first loops."""
    firsts = []
    for seed in (2, 3):
        sim, sitl, _, _ = both(dict(HOLD), "paper", seed)
        firsts.append(first_divergence(sim.logs()[2], sitl.logs()[2]))
    assert min(firsts) >= 200  # 5 s of identical 40 Hz samples at least


# --- what the analysis makes of them --------------------------------------------------------
def _trial(name: str, personality: str, params, logs) -> Trial:
    p = complete(params)
    if personality == "paper":
        rec = eeprom_v2.to_frame(eeprom_v2.decode(logs[1]))
    else:
        rec = eeprom_v1.to_frame(eeprom_v1.decode(logs[1]))
    sam = ramlog.to_frame(ramlog.decode(logs[2]))
    return Trial(name, controller_of(p), experiment_of(p), name, "logfolder", personality, p,
                 rec, sam)


def _rows(personality: str, seeds=(2, 3)):
    out: dict[str, list[dict]] = {"python": [], "sitl": []}
    for ctrl in (0, 1):
        for seed in seeds:
            params = dict(HOLD, CTRL_KIND=ctrl)
            sim, sitl, _, _ = both(params, personality, seed)
            for label, agent in (("python", sim), ("sitl", sitl)):
                out[label].append(_trial(f"{ctrl}-{seed}", personality, agent.params,
                                         agent.logs()))
    return {k: analyse(v) for k, v in out.items()}


def test_the_analysis_prints_the_same_metrics_for_ada_affl_2017():
    reports = _rows("ada-affl-2017", seeds=(2,))
    assert summary_table(reports["python"]).rows == summary_table(reports["sitl"]).rows


def _slope_m_s(trial: Trial, t0_s: float) -> float:
    """|d z / d t| around ``t0_s`` (over +-0.5 s of the 40 Hz samples)."""
    t, z = trial.depth()
    lo, hi = np.searchsorted(t, [t0_s - 0.5, t0_s + 0.5])
    return abs(z[min(hi, len(z) - 1)] - z[lo]) / max(t[min(hi, len(t) - 1)] - t[lo], 1e-9)


def test_the_analysis_of_paper_dives_agrees_within_the_tolerance():
    """RMS error, overshoot and the bound print the same; the steady-state error (0.02 mm,
    a fifth of the sensor's step) agrees within the depth tolerance; the settling time (a
    band crossing) within the time the depth takes to cross 2 tol_z at its slope there,
    plus one sample; the energy within 1 % (docs/firmware.md)."""
    reports = _rows("paper")
    tol_z = paper_tolerance(HOLD)["z_m"]
    for ra, rb in zip(reports["python"].results, reports["sitl"].results, strict=True):
        a, b = ra.row(), rb.row()
        for key in ("rms_error_m", "overshoot_m", "bound_m_s3"):
            assert f"{a[key]:.3g}" == f"{b[key]:.3g}", key
        slope = _slope_m_s(ra.trial, a["settling_time_s"])
        assert abs(a["settling_time_s"] - b["settling_time_s"]) <= 2 * tol_z / slope + 0.025
        for key in ("steady_state_error_m", "steady_state_rms_m"):
            assert abs(a[key] - b[key]) <= tol_z, key
        assert abs(a["energy"] - b["energy"]) <= 0.01 * a["energy"]
