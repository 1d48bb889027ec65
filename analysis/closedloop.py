"""The depth loop linearised: FL and AFFL with the observer, exactly as the firmware steps it.

One 25 ms loop k, about a held depth (deviations; the trim is balanced):

1. reading z_m = c_z z + n (c_z: the personality's depth scale; n: sensor noise in
   firmware depth units, white, σ² = (σ_p² + 1/12 Pa²)·(∂z/∂p)², the 1 Pa output step
   taken as uniform quantisation noise);
2. the observer cascade in its linear region (|x̂1 − x| < 1 m: the boundary layer is
   never reached by a hold): paper = explicit Euler, sketch = x̂2 from the updated x̂1;
3. e = z_m − z_d, σ = ë + 2λė + λ²e (eq. 7), L = 3λë + 3λ²ė + λ³e (eq. 4);
4. AFFL linearised at σ ≈ 0: the centre set fires alone, so d̂ = D_c + g_D σ and
   D_c ← D_c + dt φ σ (eq. 11: an integral of σ with gain φ; g_D = (D_{c+1} −
   D_{c−1})/(2·set spacing) is the slope the neighbouring sets have learned, 0 at the
   dive start; it can only grow, since D_{c±1} see one sign of σ each);
5. the commanded change of the gear angle Δ [deg]: paper (eq. 4, in correct units)
   Δ = (α_max/V_s)(m L + d̂)/(α ρ_m g); sketch Δ = −(1 − 1/α_max)γ + K'(L + d̂/m),
   K' = m/(a ρ_m g V_s) (the units quirk: a fraction of the stroke used as degrees);
6. the stepper makes N·Δ: N = 1 is the rate limit ignored; 0 < N < 1 is its
   describing function (the per-loop increment is clipped at R = floor-average budget
   × 0.01171875°, a memoryless saturation of Δ, so N is real);
7. the plant over the loop with the membrane at the mean of its start and end volume
   (zero-order hold): (m + C_a ρ V) z̈ = k_c z − ρ g v, k_c = ρ²g²V(κ_hull − κ_water) the
   compressibility's (unstable) stiffness; drag is quadratic, so zero at w = 0.

The loop is then X_{k+1} = Φ(N) X_k + Γ n_k with X = [z, w, γ, x̂1, x̂2, ŷ1, ŷ2, D_c].
Its eigenvalues λ_i give continuous-equivalent poles s = ln(λ_i)/dt. With the rate
limit described: for sensor noise the random-input describing function of a
saturation, N = erf(R/(√2 σ_Δ)), with σ_Δ from the loop's stationary covariance at that
N (fixed point), predicts the share of loops at the limit, P(|Δ| > R) = 1 − N; for a
limit cycle, harmonic balance: the N* at which a pole pair reaches the unit circle,
with the sinusoidal describing function N(A) = (2/π)(asin r + r√(1 − r²)), r = R/A.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov
from scipy.optimize import brentq
from scipy.special import erf

from ada_ground.control.hardware import ALPHA_MAX_DEG, DT_S, G_M_S2, STEP_DEG, V_STROKE_M3

AFFL_2017 = "ada-affl-2017"
N_STATE = 8
Z, W, GAM, X1, X2, Y1, Y2, DC = range(N_STATE)


@dataclass(frozen=True)
class LoopPlant:
    """The plant figures the linear loop needs (ada_ground.sim.plant.PlantConfig's)."""

    mass_kg: float
    added_mass_coef: float
    rho_water: float
    kappa_hull_1_pa: float
    kappa_water_1_pa: float
    noise_pa: float  # RMS sensor noise (Gaussian part) [Pa]
    depth_m: float = 0.25  # the held depth (sets the compressibility term only)


@dataclass(frozen=True)
class Pole:
    """One closed-loop pole as a continuous-equivalent s = ln(z)/dt."""

    z: complex
    freq_hz: float  # |Im s| / 2π
    damping: float  # −Re s / |s|
    rate_1_s: float  # −Re s (decay rate)


@dataclass(frozen=True)
class Loop:
    """The linearised loop at one describing-function gain N."""

    phi: np.ndarray  # Φ (state transition)
    gamma: np.ndarray  # Γ (noise input)
    c_delta: np.ndarray  # Δ = c_Δ X + d_Δ n (the commanded increment, deg)
    d_delta: float
    noise_m: float  # σ of n (firmware depth units)
    rate_limit_deg: float  # R
    n_gain: float
    states: tuple[int, ...]  # which of the 8 states are in the model
    depth_scale: float  # c_z: firmware depth per true depth


def _params(p: Mapping[str, float]) -> dict[str, float]:
    return {k: float(p[k]) for k in ("CTRL_LAMBDA", "CTRL_PHI", "CTRL_ALPHA", "MODEL_MASS",
                                      "MODEL_RHO", "OBS_RHO", "OBS_TAU", "ACT_STEP_RATE",
                                      "CTRL_KIND")}


def depth_scale(personality: str, rho_water: float, model_rho: float) -> float:
    """dz_fw/dz: the sketch's 1 mbar = 1 cm, or ρ_w/ρ_m for the paper personality."""
    return rho_water * G_M_S2 * 1e-4 if personality == AFFL_2017 else rho_water / model_rho


def _step(x: np.ndarray, n: float, q: dict[str, float], plant: LoopPlant, personality: str,
          affl: bool, g_d: float, n_gain: float, ad: np.ndarray, bd: np.ndarray
          ) -> tuple[np.ndarray, float]:
    """One loop of the linear model (module doc): (next state, commanded Δ)."""
    lam, rho, tau, dt = q["CTRL_LAMBDA"], q["OBS_RHO"], q["OBS_TAU"], DT_S
    cz = depth_scale(personality, plant.rho_water, q["MODEL_RHO"])
    zm = cz * x[Z] + n
    x1n = x[X1] - dt * rho * (x[X1] - zm)
    err1 = (x1n if personality == AFFL_2017 else x[X1]) - zm
    x2n = x[X2] + dt / tau * (-x[X2] - rho * err1)
    y1n = x[Y1] - dt * rho * (x[Y1] - x2n)
    err2 = (y1n if personality == AFFL_2017 else x[Y1]) - x2n
    y2n = x[Y2] + dt / tau * (-x[Y2] - rho * err2)
    e, ed, edd = zm, x2n, y2n
    sigma = edd + 2 * lam * ed + lam**2 * e
    big_l = 3 * lam * edd + 3 * lam**2 * ed + lam**3 * e
    dhat = x[DC] + g_d * sigma if affl else 0.0
    m = q["MODEL_MASS"]
    if personality == AFFL_2017:
        k_quirk = m / (q["CTRL_ALPHA"] * q["MODEL_RHO"] * G_M_S2 * V_STROKE_M3)
        delta = -(1.0 - 1.0 / ALPHA_MAX_DEG) * x[GAM] + k_quirk * (big_l + dhat / m)
    else:
        delta = ALPHA_MAX_DEG / V_STROKE_M3 * (m * big_l + dhat) / (
            q["CTRL_ALPHA"] * q["MODEL_RHO"] * G_M_S2)
    gam_n = x[GAM] + n_gain * delta
    v_mean = V_STROKE_M3 * 0.5 * (x[GAM] + gam_n) / ALPHA_MAX_DEG
    zw = ad @ np.array([x[Z], x[W]]) + bd * v_mean
    out = np.array([zw[0], zw[1], gam_n, x1n, x2n, y1n, y2n,
                    x[DC] + dt * q["CTRL_PHI"] * sigma if affl else 0.0])
    return out, float(delta)


def plant_matrices(plant: LoopPlant) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold (A_d, B_d) of ż = w, m_eff ẇ = k_c z − ρ g v over one loop."""
    rho, g = plant.rho_water, G_M_S2
    v_n = plant.mass_kg / rho
    m_eff = plant.mass_kg + plant.added_mass_coef * rho * v_n
    k_c = rho**2 * g**2 * v_n * (plant.kappa_hull_1_pa - plant.kappa_water_1_pa)
    a = np.array([[0.0, 1.0], [k_c / m_eff, 0.0]])
    b = np.array([0.0, -rho * g / m_eff])
    big = np.zeros((3, 3))
    big[:2, :2] = a * DT_S
    big[:2, 2] = b * DT_S
    e = expm(big)
    return e[:2, :2], e[:2, 2]


def loop(params: Mapping[str, float], plant: LoopPlant, personality: str = "paper",
         n_gain: float = 1.0, g_d: float = 0.0) -> Loop:
    """The linear loop (module doc) for a parameter snapshot; AFFL when CTRL_KIND = 1 and
    CTRL_PHI > 0 (the one rule of firmware_protocol.params.controller_of)."""
    q = _params(params)
    affl = q["CTRL_KIND"] == 1.0 and q["CTRL_PHI"] > 0.0
    ad, bd = plant_matrices(plant)
    states = tuple(range(N_STATE if affl else N_STATE - 1))
    cols = []
    deltas = []
    for j in range(N_STATE):
        u = np.zeros(N_STATE)
        u[j] = 1.0
        nx, d = _step(u, 0.0, q, plant, personality, affl, g_d, n_gain, ad, bd)
        cols.append(nx)
        deltas.append(d)
    gam_vec, d_n = _step(np.zeros(N_STATE), 1.0, q, plant, personality, affl, g_d, n_gain,
                         ad, bd)
    phi = np.array(cols).T[np.ix_(states, states)]
    c_delta = np.array(deltas)[list(states)]
    rate = q["ACT_STEP_RATE"] * DT_S * STEP_DEG  # the mean budget per loop, deg
    dzdp = 1e-4 if personality == AFFL_2017 else 1.0 / (q["MODEL_RHO"] * G_M_S2)
    noise = math.sqrt(plant.noise_pa**2 + 1.0 / 12.0) * dzdp
    return Loop(phi, gam_vec[list(states)], c_delta, d_n, noise, rate, n_gain, states,
                depth_scale(personality, plant.rho_water, q["MODEL_RHO"]))


def poles(lp: Loop) -> list[Pole]:
    """Continuous-equivalent poles, least damped oscillatory first, then the rest."""
    out = []
    for zi in np.linalg.eigvals(lp.phi):
        if abs(zi) < 1e-12:  # a dead-beat state (gone after one loop): infinitely fast
            out.append(Pole(complex(zi), 0.0, 1.0, math.inf))
            continue
        s = complex(np.log(complex(zi))) / DT_S
        mag = abs(s)
        out.append(Pole(complex(zi), abs(s.imag) / (2 * math.pi),
                        -s.real / mag if mag > 0 else 0.0, -s.real))
    osc = sorted((p for p in out if p.freq_hz > 1e-6), key=lambda p: p.damping)
    rest = sorted((p for p in out if p.freq_hz <= 1e-6), key=lambda p: p.rate_1_s)
    return osc + rest


def dominant(lp: Loop, fmax_hz: float = 2.0) -> Pole | None:
    """The least damped oscillatory pole below ``fmax_hz`` (None if there is none)."""
    cands = [p for p in poles(lp) if 1e-6 < p.freq_hz <= fmax_hz]
    return min(cands, key=lambda p: p.damping) if cands else None


def stable(lp: Loop) -> bool:
    """All eigenvalues strictly inside the unit circle."""
    return bool(np.max(np.abs(np.linalg.eigvals(lp.phi))) < 1.0)


def delta_rms(lp: Loop) -> float:
    """Stationary RMS of the commanded increment Δ [deg] under the sensor noise."""
    if not stable(lp):
        return math.inf
    gg = np.outer(lp.gamma, lp.gamma) * lp.noise_m**2
    p = solve_discrete_lyapunov(lp.phi, gg)
    var = float(lp.c_delta @ p @ lp.c_delta) + lp.d_delta**2 * lp.noise_m**2
    return math.sqrt(max(var, 0.0))


def response(lp: Loop, freq_hz: np.ndarray, output: str) -> np.ndarray:
    """|H(f)| from the sensor noise n to ``output``: "z_m" (the firmware's depth
    c_z z + n, noise included), "gamma" (gear angle, deg) or "delta" (Δ, deg)."""
    k = len(lp.states)
    c = np.zeros(k)
    d = 0.0
    if output == "z_m":
        c[Z], d = lp.depth_scale, 1.0
    elif output == "gamma":
        c[GAM] = 1.0
    else:
        c, d = lp.c_delta, lp.d_delta
    eye = np.eye(k)
    return np.array([abs(c @ np.linalg.solve(np.exp(2j * math.pi * f * DT_S) * eye - lp.phi,
                                             lp.gamma) + d)
                     for f in np.asarray(freq_hz, dtype=float)])


def noise_psd(lp: Loop, freq_hz: np.ndarray, output: str) -> np.ndarray:
    """One-sided PSD of ``output`` driven by the white sensor noise [unit²/Hz]: the
    linear prediction to overlay on a simulated dive's Welch spectrum."""
    return response(lp, freq_hz, output) ** 2 * lp.noise_m**2 * 2.0 * DT_S


def ridf_gain(params: Mapping[str, float], plant: LoopPlant, personality: str = "paper",
              g_d: float = 0.0) -> tuple[float, float]:
    """Random-input describing function of the rate limit under the sensor noise:
    the fixed point N = erf(R/(√2 σ_Δ(N))); returns (N, predicted share of loops at
    the limit, 1 − N). N = 1 when the noise never reaches the limit."""
    def resid(n: float) -> float:
        lp = loop(params, plant, personality, n, g_d)
        s = delta_rms(lp)
        target = 1.0 if s == 0 else (0.0 if not math.isfinite(s) else
                                     float(erf(lp.rate_limit_deg / (math.sqrt(2) * s))))
        return n - target

    if resid(1.0) <= 0:
        return 1.0, 0.0
    grid = np.linspace(1.0, 0.01, 34)  # from "no limit" down to the first crossing
    for hi, lo in zip(grid, grid[1:], strict=False):
        if resid(lo) <= 0:
            n = brentq(resid, lo, hi, xtol=1e-6)
            return n, 1.0 - n
    return math.nan, math.nan  # no fixed point: the noise alone saturates the loop


def sine_df(r: float) -> float:
    """Describing function of a unit saturation for a sine of amplitude 1/r (r = R/A)."""
    if r >= 1.0:
        return 1.0
    return (2.0 / math.pi) * (math.asin(r) + r * math.sqrt(1.0 - r * r))


def limit_cycle(params: Mapping[str, float], plant: LoopPlant, personality: str = "paper",
                g_d: float = 0.0) -> tuple[float, float] | None:
    """Harmonic balance: (N*, frequency [Hz]) where a pole pair crosses the unit circle
    as the gain falls from 1, else None (no limit cycle from the rate limit)."""
    def radius(n: float) -> float:  # the largest oscillatory eigenvalue (the slow real
        ev = np.linalg.eigvals(loop(params, plant, personality, n, g_d).phi)  # drift of
        osc = ev[np.abs(ev.imag) > 1e-9]  # the compressible hull is not a limit cycle)
        return float(np.max(np.abs(osc))) if osc.size else 0.0

    gains = np.linspace(1.0, 0.02, 50)
    rad = [radius(n) for n in gains]
    for i in range(len(gains) - 1):
        if (rad[i] - 1.0) * (rad[i + 1] - 1.0) < 0:
            n_star = brentq(lambda n: radius(n) - 1.0, gains[i + 1], gains[i])
            p = dominant(loop(params, plant, personality, n_star, g_d), 20.0)
            return n_star, (p.freq_hz if p else math.nan)
    return None
