"""The closed loop, analytically, against the simulator: poles, describing functions, spectra.

:mod:`analysis.closedloop` linearises the firmware's loop; here it is evaluated with the
simulator's plant figures (:class:`ada_ground.sim.plant.PlantConfig`) for each
personality and controller at the shipped gains, swept over λ, ρ, τ and φ, and set
beside simulated dives of the same gains: the dominant Welch modes of z̃ and γ, the
share of loops at the rate limit after the descent (t ≥ 10 s) against the random-input
describing function's prediction, and the noise-driven spectra against the linear
prediction.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ada_ground.control.hardware import DT_S
from ada_ground.sim import firmware as fw
from ada_ground.sim.batch import simulate_plan
from ada_ground.sim.plan import Plan, load_plan
from ada_ground.sim.plant import PlantConfig
from ada_ground.sim.sensor_fast import noise_pa
from analysis import closedloop as cl
from analysis.energy import rate_limited_share
from analysis.welch import WelchSpectrum, average, welch_spectrum
from firmware_protocol.builds import factory_params

CASES = (("paper", "fl", "hold"), ("paper", "affl", "hold"),
         ("ada-affl-2017", "fl", "hold-2017"), ("ada-affl-2017", "affl", "hold-2017"))
SWEEPS: dict[str, tuple[float, ...]] = {
    "CTRL_LAMBDA": (0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.6, 2.0),
    "OBS_RHO": (3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 40.0),
    "OBS_TAU": (0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8),
    "CTRL_PHI": (0.003, 0.01, 0.03, 0.1, 0.2, 0.3, 0.5, 1.0),
}
AFTER_DESCENT_S = 10.0
TRIALS = 8


def loop_plant(plant: Mapping[str, float], params: Mapping[str, float]) -> cl.LoopPlant:
    """The linear loop's plant figures from a plan's plant overrides."""
    c = PlantConfig(**{k: v for k, v in plant.items() if k in PlantConfig.__dataclass_fields__})
    sigma = (noise_pa(int(params["SENS_OSR"])) if c.noise_pa is None else c.noise_pa)
    depth = c.z0_m + float(params.get("PROF_DEPTH", 0.25))
    return cl.LoopPlant(c.mass_kg, c.added_mass_coef, c.rho_water, c.kappa_hull_1_pa,
                        c.kappa_water_1_pa, sigma * c.noise_scale, depth)


def case_params(personality: str, controller: str, plan: Plan,
                over: Mapping[str, float] | None = None) -> dict[str, float]:
    """The full parameter snapshot a simulated dive of this case runs."""
    params = dict(plan.params)
    params["CTRL_KIND"] = 1.0 if controller == "affl" else 0.0
    params.update(over or {})
    return factory_params(personality, params)


@dataclass(frozen=True)
class CaseResult:
    """One (personality, controller) case: analytic and simulated."""

    personality: str
    controller: str
    plan: str
    poles: tuple[cl.Pole, ...]
    ridf_gain: float
    share_predicted: float
    share_simulated: float
    limit_cycle: tuple[float, float] | None
    depth: WelchSpectrum
    gamma: WelchSpectrum
    params: dict[str, float]
    plant: cl.LoopPlant

    @property
    def dominant(self) -> cl.Pole | None:
        osc = [p for p in self.poles if 1e-6 < p.freq_hz <= 2.0]
        return min(osc, key=lambda p: p.damping) if osc else None


def study_case(personality: str, controller: str, plan_name: str,
               trials: int = TRIALS) -> CaseResult:
    """Analytic loop and simulated dives of one case (module doc)."""
    plan = load_plan(plan_name)
    params = case_params(personality, controller, plan)
    lp_plant = loop_plant(plan.plant, params)
    n_gain, share = cl.ridf_gain(params, lp_plant, personality)
    lp = cl.loop(params, lp_plant, personality, n_gain if math.isfinite(n_gain) else 1.0)
    res = simulate_plan(plan, personality=personality, controller=controller, trials=trials)
    k0 = int(AFTER_DESCENT_S / DT_S)
    t = np.arange(res.records.shape[1]) * DT_S
    shares = [rate_limited_share(t[k0:], r[k0:, fw.R_GAMMA], params["ACT_STEP_RATE"])
              for r in res.records]
    depth = average([welch_spectrum(r[:, fw.R_ZM] - r[:, fw.R_ZD], 1 / DT_S, "depth_error",
                                    "m", skip_s=AFTER_DESCENT_S * 2) for r in res.records])
    gamma = average([welch_spectrum(r[:, fw.R_GAMMA], 1 / DT_S, "gamma", "deg",
                                    skip_s=AFTER_DESCENT_S * 2) for r in res.records])
    return CaseResult(personality, controller, plan_name, tuple(cl.poles(lp)), n_gain, share,
                      float(np.mean(shares)), cl.limit_cycle(params, lp_plant, personality),
                      depth, gamma, params, lp_plant)


def run_cases(trials: int = TRIALS) -> list[CaseResult]:
    """Every case of :data:`CASES`."""
    return [study_case(p, c, plan, trials) for p, c, plan in CASES]


@dataclass(frozen=True)
class SweepPoint:
    """One oscillatory pole pair (below 2 Hz) of the linear loop, rate limit ignored,
    at one parameter value."""

    name: str
    value: float
    freq_hz: float
    damping: float
    stable: bool  # the whole loop at this value


def sweep(case: CaseResult, name: str, values: Sequence[float]) -> list[SweepPoint]:
    """Every oscillatory pole pair below 2 Hz as ``name`` varies (others at the case's)."""
    out = []
    for v in values:
        lp = cl.loop({**case.params, name: v}, case.plant, case.personality)
        ok = cl.stable(lp)
        for p in cl.poles(lp):
            if 1e-6 < p.freq_hz <= 2.0 and p.z.imag > 0:
                out.append(SweepPoint(name, float(v), p.freq_hz, p.damping, ok))
    return out


def linear_psd(case: CaseResult, freq_hz: np.ndarray, output: str) -> np.ndarray:
    """The linear loop's noise-driven PSD (at the RIDF gain) of "z_m" or "gamma"."""
    n = case.ridf_gain if math.isfinite(case.ridf_gain) else 1.0
    return cl.noise_psd(cl.loop(case.params, case.plant, case.personality, n), freq_hz, output)
