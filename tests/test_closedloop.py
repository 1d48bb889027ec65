"""The linearised loop against analytic truth and against the simulator."""

import math
from dataclasses import asdict

import numpy as np
import pytest

from ada_ground.sim.plant import PlantConfig
from analysis import closedloop as cl
from firmware_protocol.builds import PUBLISHED_BUILD, factory_params

C = PlantConfig()


def _plant(noise_pa: float = 1.2, **over: float) -> cl.LoopPlant:
    d = {**asdict(C), **over}
    return cl.LoopPlant(d["mass_kg"], d["added_mass_coef"], d["rho_water"],
                        d["kappa_hull_1_pa"], d["kappa_water_1_pa"], noise_pa)


def test_with_a_fast_observer_the_loop_has_eq5s_poles_with_the_added_mass():
    """Eq. 5 with the added mass the model lacks: s³ + κ(3λs² + 3λ²s + λ³) = 0,
    κ = m/(m + C_a ρ V) = 1/(1 + C_a) (ρ_m = ρ_w here). A fast observer (ρ dt ≈ 1,
    dt/τ ≈ 1, the fastest explicit Euler allows) leaves the slow poles within 0.06 1/s."""
    lam, ca = 0.8, 0.5
    p = factory_params("paper", {"CTRL_KIND": 0, "OBS_RHO": 39.0, "OBS_TAU": 0.026,
                                 "MODEL_RHO": C.rho_water})
    lp = cl.loop(p, _plant(added_mass_coef=ca, kappa_hull_1_pa=4.6e-10), "paper")
    s = np.log(np.linalg.eigvals(lp.phi).astype(complex)) / 0.025
    slow = sorted((x for x in s if abs(x) < 5), key=lambda x: (x.imag, x.real))
    k = 1 / (1 + ca)
    ideal = sorted(np.roots([1, 3 * lam * k, 3 * lam**2 * k, lam**3 * k]),
                   key=lambda x: (x.imag, x.real))
    assert len(slow) == 3
    assert all(abs(a - b) < 0.06 for a, b in zip(slow, ideal, strict=True))


def test_the_observer_lag_makes_a_lightly_damped_pair_near_03_hz_in_plain_fl():
    lp = cl.loop(factory_params("paper", {"CTRL_KIND": 0}), _plant(), "paper")
    d = cl.dominant(lp)
    assert 0.25 < d.freq_hz < 0.35 and d.damping < 0.3 and cl.stable(lp)


def test_ridf_predicts_the_published_builds_share_of_loops_at_the_rate_limit():
    from ada_ground.sim.batch import simulate
    from analysis.energy import rate_limited_share

    params = factory_params("ada-affl-2017", PUBLISHED_BUILD)
    n, share = cl.ridf_gain(params, _plant(6.5), "ada-affl-2017")
    res = simulate(PUBLISHED_BUILD, personality="ada-affl-2017", trials=4, seed=3,
                   plant={"z0_m": 0.4})
    t = np.arange(res.records.shape[1]) * 0.025
    sim = np.mean([rate_limited_share(t[400:], r[400:, 15], 2500.0) for r in res.records])
    assert 0.3 < share < 0.6 and share == pytest.approx(sim, abs=0.05)
    assert n == pytest.approx(1 - share)


def test_noise_driven_spectrum_matches_the_simulated_dive_at_the_pole():
    from ada_ground.sim.batch import simulate
    from analysis.welch import average, welch_spectrum

    params = factory_params("paper", {"CTRL_KIND": 0})
    lp = cl.loop(params, _plant(), "paper")
    res = simulate({"CTRL_KIND": 0}, personality="paper", trials=6, seed=5)
    w = average([welch_spectrum(r[:, 15], 40.0, skip_s=20.0) for r in res.records])
    band = (w.freq_hz > 0.25) & (w.freq_hz < 2.0)
    pred = cl.noise_psd(lp, w.freq_hz[band], "gamma")
    ratio = w.psd[band] / pred
    assert np.median(ratio) == pytest.approx(1.0, abs=0.25)


def test_sine_describing_function_of_a_saturation():
    assert cl.sine_df(1.0) == 1.0 and cl.sine_df(2.0) == 1.0
    r = 0.5  # amplitude twice the limit
    assert cl.sine_df(r) == pytest.approx(2 / math.pi * (math.asin(r) + r * math.sqrt(1 - r * r)))
    assert cl.sine_df(0.01) == pytest.approx(4 / math.pi * 0.01, rel=1e-3)  # 4R/(πA)
