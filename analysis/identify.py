"""What a dive reveals about its plant: ``analyse identify``, each figure with an
uncertainty (one standard deviation).

**Trim, drag, added mass** — equation error of the plant's vertical law (Morison form,
docs/simulator.md) about the logged motion, linear in the unknowns:

    m ẅ + ρ g v − ρ g V_n (κ_h − κ_w) p = −C_a (ρ V_n ẅ) − trim·(ρ g) − C_d (½ ρ A |w| w)

with the true depth z (the firmware depth divided by its scale), v = V_s γ/α_max the
membrane volume from the logged gear angle and p the gauge pressure. The whole equation
is filtered by one Gaussian g (σ = ``FIT_SIGMA_S``): ẅ is g″ * z, the other terms g * (…),
so the linear terms keep their relation exactly (the drag term from the report's
differentiator's w, then filtered); the filter removes the sensor noise, which in a
closed loop is correlated with the membrane's motion and would bias the fit. Samples
within a sphere radius of the surface (partly out of the water) and the filter's edges
are left out. Ordinary least squares over all dives; the covariance is σ²(XᵀX)⁻¹
inflated by the residual's integrated autocorrelation time (the residual is smooth, its
samples are not independent), plus a systematic part: the changes of the estimates when
the drag's velocity comes from the Gaussian's g′ instead of the differentiator, and when
the Gaussian is 1.6× wider (the closed loop correlates the membrane with the sensor
noise left in ẅ; a wider filter leaves less). C_d is only seen where the agent moves (the
descent); its uncertainty says so.

**Effective step rate** — from the 40 Hz gear angle: the loops that made the largest step
count (within one step) are at the rate limit; their mean count / 25 ms is the rate (the
budget alternates ⌊r·dt⌋, ⌈r·dt⌉), its standard error from their spread. Without such
loops, or from 2 Hz records only, only a lower bound exists (reported as NaN ± NaN with the
bound in ``step_rate_lower_steps_s``).

**Sensor noise level and spectrum** — the residual of the depth to its smoothed version
holds the sensor noise above ~1 Hz (the plant cannot move there), times the smoother's
|1 − H(f)|², which is divided out. Its Welch PSD over ``NOISE_BAND_HZ`` is fitted with
first-order (AR(1)) noise plus a white part: S(f) = c/(1 + a² − 2a cos 2πf·dt) + w, kept
only where it beats a white spectrum (F-test at 1 %); the level is the marginal RMS
σ = √(c/(2dt(1 − a²))) (white: √(w/2dt) less the 1 Pa output step's 1/12 Pa² and the
motor's part), the colour the correlation time −dt/ln a (0 = white). Noise tied to the
motor: the residual's square regressed on the previous loop's share of the step budget,
n² = σ² + m²·s², gives m (``motor_noise_pa``; the loop's own reaction to the noise
biases it up by about its uncertainty).

**Pressure zero** — a log holds depth below the point where p0 was taken. Its absolute
depth enters the dynamics only through the hull's compressibility (≈ 0.02 cm³/m), far
below the trim's uncertainty, so it is not identified: it comes from the start rule
(``paper``: p0 at ``arm``, at the surface; a pressure start: at least the depth of
DIVE_START_P, reported there with the 5 cm a hand holds it below as its uncertainty).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import curve_fit

from ada_ground.control.hardware import ALPHA_MAX_DEG, DT_S, G_M_S2, STEP_DEG, V_STROKE_M3
from analysis.errors import SignalError
from analysis.fastsig import savgol
from analysis.inputs import Trial
from analysis.trajectory import DEFAULT_DIFF, noise_gains, sample_interval_s, uniform
from analysis.welch import welch_spectrum

NOISE_BAND_HZ = (1.5, 19.0)
HELD_MARGIN_M = 0.05  # a pressure start: held up to 5 cm below the threshold depth
AFFL_2017 = "ada-affl-2017"


@dataclass(frozen=True)
class Estimate:
    """A value with its standard deviation (NaN: not identifiable from these dives)."""

    value: float
    sd: float
    note: str = ""


@dataclass(frozen=True)
class Priors:
    """The plant figures identify does not fit (the simulator's defaults, passed in)."""

    rho_water: float
    frontal_area_m2: float
    radius_m: float
    kappa_hull_1_pa: float
    kappa_water_1_pa: float
    p_atm_pa: float


@dataclass(frozen=True, eq=False)
class Identified:
    """Everything ``analyse identify`` estimates, and what it was estimated from."""

    trim_cm3: Estimate
    drag_coef: Estimate
    added_mass_coef: Estimate
    step_rate_steps_s: Estimate
    noise_pa: Estimate
    noise_corr_s: Estimate
    motor_noise_pa: Estimate
    z0_m: Estimate
    step_rate_lower_steps_s: float
    residual_rms_n: float  # RMS of the equation-error residual [N]
    noise_psd_freq_hz: np.ndarray
    noise_psd_pa2_hz: np.ndarray
    dives: int
    samples: int
    personality: str
    notes: tuple[str, ...] = field(default=())

    def estimates(self) -> dict[str, Estimate]:
        """The estimates by their plant-file names."""
        return {"trim_cm3": self.trim_cm3, "drag_coef": self.drag_coef,
                "added_mass_coef": self.added_mass_coef, "noise_pa": self.noise_pa,
                "noise_corr_s": self.noise_corr_s, "motor_noise_pa": self.motor_noise_pa,
                "z0_m": self.z0_m, "ACT_STEP_RATE": self.step_rate_steps_s}


def depth_per_pa(trial: Trial) -> float:
    """dz_fw/dp of the trial's firmware: 1 mbar = 1 cm (sketch) or 1/(ρ_m g) (paper)."""
    return 1e-4 if trial.personality == AFFL_2017 else 1.0 / (
        float(trial.params["MODEL_RHO"]) * G_M_S2)


FIT_SIGMA_S = 0.5  # the regression's Gaussian smoothing (module doc)
WIDE = 1.6  # the wider filter of the systematic check


def _smooth(x: np.ndarray, n: int, deriv: int = 0) -> np.ndarray:
    """The report's Savitzky–Golay filter (value or derivative) over ``n`` samples."""
    return savgol(x, n, DEFAULT_DIFF.polyorder, deriv, DT_S)


def gauss(x: np.ndarray, deriv: int = 0, sigma_s: float = FIT_SIGMA_S) -> np.ndarray:
    """x filtered by a Gaussian g of width ``sigma_s`` (deriv 0), or by g′ / g″: the first
    and second derivative of the filtered signal, so (g * x)″ = g″ * x exactly and every
    term of a linear equation keeps its relation after filtering. Edges (4σ) are invalid."""
    half = int(round(4 * sigma_s / DT_S))
    t = np.arange(-half, half + 1) * DT_S
    g = np.exp(-0.5 * (t / sigma_s) ** 2)
    g /= g.sum()
    if deriv == 1:  # exact on a ramp: Σk = 0, −Σkτ = 1
        k = -t * g
        k /= -np.sum(k * t)
    elif deriv == 2:  # exact on a parabola: Σk = 0 (a constant depth gives no
        k = (t**2 - np.sum(t**2 * g)) * g  # acceleration), Σkτ²/2 = 1
        k /= np.sum(k * t**2) / 2.0
    else:
        k = g
    return np.convolve(np.asarray(x, float), k, mode="same")


def _fit_window(dt: float) -> int:
    """Samples left out at each edge of a record (the widest Gaussian's 4σ)."""
    return int(round(4 * WIDE * FIT_SIGMA_S / dt)) + 1


def _series(trial: Trial) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, firmware depth, gear angle) on the 40 Hz grid (or the records' own)."""
    t, z = trial.depth()
    tg, g = trial.gamma()
    t, z = uniform(t, z, "depth")
    tg, g = uniform(tg, g, "gamma")
    return t, z, np.interp(t, tg, g)


def z0_of(trial: Trial, pri: Priors) -> Estimate:
    """The pressure zero's depth below the surface from the start rule (module doc)."""
    if int(trial.params.get("DIVE_START", 0)) == 1:
        z_min = (100.0 * float(trial.params["DIVE_START_P"]) - pri.p_atm_pa) / (
            pri.rho_water * G_M_S2)
        return Estimate(z_min + HELD_MARGIN_M / 2, HELD_MARGIN_M / math.sqrt(12),
                        "pressure start: between the DIVE_START_P depth and 5 cm below it")
    return Estimate(0.0, 0.0, "p0 taken at arm, at the surface")


def _rows(trial: Trial, pri: Priors, alt_velocity: bool = False,
          sigma_s: float = FIT_SIGMA_S) -> tuple[np.ndarray, np.ndarray] | None:
    t, z_fw, g = _series(trial)
    dt = sample_interval_s(t)
    if abs(dt - DT_S) > 1e-3 * DT_S:
        return None  # the regression needs the 40 Hz record
    n = _fit_window(dt)
    if t.size < 3 * n:
        return None
    rho, m = pri.rho_water, float(trial.params["MODEL_MASS"])
    scale = depth_per_pa(trial) * rho * G_M_S2  # firmware depth per true depth
    z = z_fw / scale + z0_of(trial, pri).value
    acc = gauss(z, 2, sigma_s)
    w_now = gauss(z, 1, sigma_s) if alt_velocity else _smooth(z, DEFAULT_DIFF.window_samples(dt), 1)
    v = V_STROKE_M3 * g / ALPHA_MAX_DEG
    # the volume during loop k is the mean of γ before and after its steps; z_k is read at
    # the loop's start, between loops k−1 and k
    v_loop = 0.5 * (v + np.concatenate([[v[0]], v[:-1]]))
    v_at = 0.5 * (v_loop + np.concatenate([[v_loop[0]], v_loop[:-1]]))
    v_s = gauss(v_at, 0, sigma_s)
    p = rho * G_M_S2 * np.maximum(gauss(z, 0, sigma_s), 0.0)
    v_n = m / rho
    drag = gauss(0.5 * rho * pri.frontal_area_m2 * np.abs(w_now) * w_now, 0, sigma_s)
    y = m * acc + rho * G_M_S2 * v_s - rho * G_M_S2 * v_n * (
        pri.kappa_hull_1_pa - pri.kappa_water_1_pa) * p
    x = np.column_stack([-rho * v_n * acc, -rho * G_M_S2 * np.ones_like(acc), -drag])
    keep = np.zeros(t.size, bool)
    keep[n: t.size - n] = True
    keep &= gauss(z, 0, sigma_s) > pri.radius_m  # fully submerged
    return x[keep], y[keep]


def _tau_int(r: np.ndarray) -> float:
    """Integrated autocorrelation time (in samples) of a residual, summed to ρ < 0.05."""
    r = r - r.mean()
    var = float(np.dot(r, r))
    if var <= 0:
        return 1.0
    tau = 1.0
    for k in range(1, min(r.size // 4, 2000)):
        rho = float(np.dot(r[:-k], r[k:])) / var
        if rho < 0.05:
            break
        tau += 2.0 * rho
    return tau


def regression(trials: Sequence[Trial], pri: Priors, alt_velocity: bool = False,
               sigma_s: float = FIT_SIGMA_S, systematic: bool = True
               ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """(θ = [C_a, trim m³, C_d], covariance, residual RMS [N], samples) over all dives;
    the covariance includes the systematic part (module doc) when ``systematic``."""
    parts = [r for r in (_rows(t, pri, alt_velocity, sigma_s) for t in trials)
             if r is not None]
    if not parts:
        raise SignalError("identify", "no dive with a 40 Hz depth record of at least "
                          f"{3 * DEFAULT_DIFF.window_s:g} s")
    x = np.vstack([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    scale = np.sqrt(np.mean(x**2, axis=0))
    scale[scale == 0] = 1.0
    theta_s, *_ = np.linalg.lstsq(x / scale, y, rcond=None)
    theta = theta_s / scale
    res = y - x @ theta
    dof = max(y.size - x.shape[1], 1)
    s2 = float(res @ res) / dof
    xtx = (x / scale).T @ (x / scale)
    cov = np.linalg.pinv(xtx) * s2 * _tau_int(res) / np.outer(scale, scale)
    if systematic:
        sys_v = theta - regression(trials, pri, True, sigma_s, False)[0]
        sys_w = theta - regression(trials, pri, False, WIDE * sigma_s, False)[0]
        cov = cov + np.diag(sys_v**2 + sys_w**2)
    return theta, cov, float(np.sqrt(np.mean(res**2))), int(y.size)


def step_rate(trials: Sequence[Trial]) -> tuple[Estimate, float]:
    """(rate at the limit, lower bound) from the logged gear angle (module doc)."""
    limited: list[np.ndarray] = []
    lower = 0.0
    for t in trials:
        tg, g = t.gamma()
        tg, g = uniform(tg, g, "gamma")
        dt = sample_interval_s(tg)
        steps = np.abs(np.rint(np.diff(g) / STEP_DEG))
        lower = max(lower, float(steps.max()) / dt if steps.size else 0.0)
        if abs(dt - DT_S) < 1e-3 * DT_S and steps.size:
            top = steps.max()
            hit = steps[steps >= top - 1]
            if top > 0 and hit.size >= 5:
                limited.append(hit)
    if not limited:
        return Estimate(math.nan, math.nan, "no loop at the rate limit in these dives"), lower
    allhit = np.concatenate(limited)
    rate = float(allhit.mean()) / DT_S
    sd = max(float(allhit.std(ddof=1)) / math.sqrt(allhit.size), 0.5 / allhit.size) / DT_S
    return Estimate(rate, sd, f"{allhit.size} loops at the limit"), lower


def residual_gain2(f: np.ndarray) -> np.ndarray:
    """|1 − H(f)|² of the depth residual z − ẑ (H the Savitzky–Golay smoother at 40 Hz):
    the residual's PSD is the noise's times this (it ripples by ±50 % around 2 Hz)."""
    from scipy.signal import savgol_coeffs

    n = DEFAULT_DIFF.window_samples(DT_S)
    h = savgol_coeffs(n, DEFAULT_DIFF.polyorder, use="conv")
    k = np.arange(n) - n // 2
    hf = np.exp(-2j * np.pi * np.outer(np.asarray(f, float), k) * DT_S) @ h
    return np.maximum(np.abs(1.0 - hf) ** 2, 1e-12)


def _ar_model(f: np.ndarray, c: float, a: float, w: float) -> np.ndarray:
    return c / (1.0 + a * a - 2.0 * a * np.cos(2.0 * np.pi * f * DT_S)) + w


def _fit_colour(f: np.ndarray, psd: np.ndarray, dof: float, q: float
                ) -> tuple[float, float, float, float]:
    """(c, a, sd a, white w) of S = c/(1 + a² − 2a cos 2πf dt) + w on log S, kept only when
    it beats a white spectrum by more than chance (F-test at 1 %); else a = 0, c = 0."""
    white = float(np.mean(psd))
    sig = math.sqrt(2.0 / dof)  # log of a χ²_ν/ν bin has this spread
    ss_white = float(np.sum((np.log(psd) - math.log(white)) ** 2)) / sig**2
    try:
        (c, a, w), pcov = curve_fit(lambda ff, cc, aa, ww: np.log(_ar_model(ff, cc, aa, ww)),
                                    f, np.log(psd), p0=(0.3 * white, 0.5, 0.7 * white),
                                    bounds=([1e-12, 0.0, q], [np.inf, 0.999, np.inf]),
                                    sigma=np.full(f.size, sig))
    except (RuntimeError, ValueError):
        return 0.0, 0.0, math.nan, white
    ss_ar = float(np.sum((np.log(psd) - np.log(_ar_model(f, c, a, w))) ** 2)) / sig**2
    from scipy.stats import chi2

    if ss_white - ss_ar < chi2.ppf(0.99, 2):
        return 0.0, 0.0, math.nan, white
    return float(c), float(a), float(math.sqrt(max(pcov[1, 1], 0.0))), float(w)


def noise(trials: Sequence[Trial]) -> tuple[Estimate, Estimate, Estimate, np.ndarray,
                                            np.ndarray]:
    """(level σ [Pa], correlation time [s], motor-tied RMS [Pa], PSD f, PSD Pa²/Hz)."""
    res_pa, step_share, psds = [], [], []
    for t in trials:
        tt, z, g = _series(t)
        if abs(sample_interval_s(tt) - DT_S) > 1e-3 * DT_S:
            continue
        n = DEFAULT_DIFF.window_samples(DT_S)
        r = (z - _smooth(z, n)) / depth_per_pa(t)
        core = slice(n, r.size - n)
        res_pa.append(r[core])
        budget = float(t.params.get("ACT_STEP_RATE", 2500.0)) * DT_S
        s = np.abs(np.diff(g, prepend=g[0])) / STEP_DEG / budget
        step_share.append(np.minimum(np.concatenate([[0.0], s[:-1]]), 1.0)[core])
        psds.append(welch_spectrum(r[core], 1.0 / DT_S, "noise", "Pa", segment_s=6.4,
                                   skip_s=0.0))
    if not psds:
        nan = Estimate(math.nan, math.nan, "needs a 40 Hz depth record")
        return nan, nan, nan, np.zeros(0), np.zeros(0)
    f = psds[0].freq_hz
    psd = np.mean([p.psd for p in psds], axis=0) / residual_gain2(f)
    dof = float(sum(p.dof for p in psds))
    band = (f >= NOISE_BAND_HZ[0]) & (f <= NOISE_BAND_HZ[1])
    q = 2.0 * DT_S / 12.0  # the 1 Pa output step as uniform white noise
    c, a, sd_a, w = _fit_colour(f[band], psd[band], dof, q)
    # noise tied to the motor: residual² against the previous loop's share of the budget
    r2 = np.concatenate(res_pa) ** 2
    s2 = np.concatenate(step_share) ** 2
    _, _, res_gain = noise_gains(DEFAULT_DIFF.window_samples(DT_S), DEFAULT_DIFF.polyorder, DT_S)
    motor = Estimate(0.0, math.nan, "the motor's step share does not vary")
    slope = 0.0
    if np.std(s2) > 1e-6:
        xm = np.column_stack([np.ones_like(s2), s2])
        coef, *_ = np.linalg.lstsq(xm, r2, rcond=None)
        resid = r2 - xm @ coef
        cov = np.linalg.pinv(xm.T @ xm) * float(resid @ resid) / max(r2.size - 2, 1)
        slope, sd_slope = coef[1] / res_gain**2, math.sqrt(cov[1, 1]) / res_gain**2
        m = math.sqrt(max(slope, 0.0))
        sd_m = sd_slope / (2 * m) if m > 0 else math.sqrt(max(sd_slope, 0.0))
        motor = Estimate(m, sd_m, "residual² regressed on the step share")
    white_var = w / (2 * DT_S) - 1.0 / 12.0 - max(slope, 0.0) * float(np.mean(s2))
    if a > 0:  # coloured: the AR part is the sensor's, the white rest the motor's
        sigma = math.sqrt(c / (2 * DT_S * (1 - a * a)))
        sd_sigma = sigma * math.sqrt(2.0 / dof + (a * sd_a / max(1 - a * a, 1e-9)) ** 2)
        tau = -DT_S / math.log(a)
        corr = Estimate(tau, tau * sd_a / (a * abs(math.log(a))),
                        "AR(1) fit above 1.5 Hz (beats white at 1 %)")
    else:
        sigma = math.sqrt(max(white_var, 0.0))
        sd_sigma = sigma * math.sqrt(2.0 / dof) + 1e-3
        corr = Estimate(0.0, 0.0, "white: an AR(1) fit does not beat it at 1 %")
    return Estimate(sigma, sd_sigma, "Welch PSD above 1.5 Hz"), corr, motor, f, psd


def identify(trials: Sequence[Trial], priors: Priors) -> Identified:
    """Every estimate of the module doc from one or more dives of one agent."""
    if not trials:
        raise SignalError("identify", "no dive given")
    theta, cov, res_rms, n = regression(trials, priors)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    rate, lower = step_rate(trials)
    lvl, corr, motor, f, psd = noise(trials)
    z0s = [z0_of(t, priors) for t in trials]
    z0 = Estimate(float(np.mean([z.value for z in z0s])),
                  float(np.max([z.sd for z in z0s])), z0s[0].note)
    notes = []
    if sd[2] > abs(theta[2]):
        notes.append("drag: the dives move too slowly for C_d (uncertainty > value)")
    return Identified(Estimate(float(theta[1] * 1e6), float(sd[1] * 1e6)),
                      Estimate(float(theta[2]), float(sd[2])),
                      Estimate(float(theta[0]), float(sd[0])), rate, lvl, corr, motor, z0,
                      lower, res_rms, f, psd, len(trials), n, trials[0].personality,
                      tuple(notes))


def priors_from(mapping: Mapping[str, float]) -> Priors:
    """Priors from a mapping of plant-config names (the CLI passes the simulator's)."""
    return Priors(*(float(mapping[k]) for k in ("rho_water", "frontal_area_m2", "radius_m",
                                                 "kappa_hull_1_pa", "kappa_water_1_pa",
                                                 "p_atm_pa")))
