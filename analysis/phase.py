"""Phase portraits of the tracking error (z̃ vs ż̃, paper Figs. 7–8) and the bounds read off them.

With |σ| ≤ ε/λ (after eq. 13), eqs. (19)–(20) bound the steady error:
|z̃| ≤ ε/λ³ and |ż̃| ≤ 2ε/λ². Read backwards, the extent of a portrait after settling
gives the smallest ε consistent with it: ε̂ = max(λ³·max|z̃|, λ²·max|ż̃|/2) [m/s³].
For plain FL (d̂ = 0) the same bound holds with ε replaced by m⁻¹|d| (text after eq. 21),
so the FL portrait estimates m⁻¹|d| and the AFFL portrait ε; the share of the modelling
error the adaptive part compensates is 1 − ε̂/(m⁻¹|d|)^ (the paper: |d| ≤ 0.05,
|ε| ≤ 0.01, ≈ 80 %). Eq. (8) also gives the residual directly: σ̇ + λσ = m⁻¹(d − d̂).

**Bias.** A maximum of a noisy signal is biased upward: sensor noise alone gives a
non-zero ε̂. So the bound is read off the Savitzky–Golay-smoothed z̃ (the same filter
that gives ż̃), and beside it ``bound_noise_m_s3`` says what the same reading gives for
the sensor noise alone: the median maximum of |Gaussian| over the independent windows
of the span (N = span/window, x = Φ⁻¹((1 + ½^{1/N})/2)) times the smoothed noise RMS
(the white depth-noise level is estimated from z − ẑ). A bound not well above it
measures the sensor, not the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from analysis.fastsig import savgol
from analysis.trajectory import DEFAULT_DIFF, Differentiator, TrackingError, noise_gains

STEADY_TAIL_S = 20.0


@dataclass(frozen=True, eq=False)
class PhasePortrait:
    """The curve (z̃(t), ż̃(t)) and where it ends up."""

    t_s: np.ndarray
    e_m: np.ndarray
    edot_m_s: np.ndarray
    fixed_point_m: float  # mean z̃ over the last STEADY_TAIL_S (the point it settles to)
    fixed_point_m_s: float  # mean ż̃ over the same tail
    tail_radius_m: float  # RMS distance of the tail from the origin in z̃ (m)


def portrait(t_s: np.ndarray, e_m: np.ndarray, edot_m_s: np.ndarray,
             tail_s: float = STEADY_TAIL_S) -> PhasePortrait:
    """Phase portrait of a tracking error; the tail summarises the steady state."""
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(e_m, dtype=float)
    ed = np.asarray(edot_m_s, dtype=float)
    tail = t >= t[-1] - tail_s
    return PhasePortrait(t, e, ed, float(np.mean(e[tail])), float(np.mean(ed[tail])),
                         float(np.sqrt(np.mean(e[tail] ** 2))))


def from_tracking(te: TrackingError, tail_s: float = STEADY_TAIL_S) -> PhasePortrait:
    """Phase portrait of a :class:`TrackingError`."""
    return portrait(te.t_s, te.e_m, te.edot_m_s, tail_s)


@dataclass(frozen=True)
class Eq8Bounds:
    """Bounds read off a portrait after ``t_from_s`` (eqs. 8, 19, 20), per unit mass [m/s³]."""

    t_from_s: float
    max_abs_e_m: float
    max_abs_edot_m_s: float
    bound_m_s3: float  # ε̂ (AFFL) or m⁻¹|d| (FL): max(λ³ max|z̃|, λ² max|ż̃| / 2)
    residual_rms_m_s3: float  # RMS of σ̇ + λσ = m⁻¹(d − d̂) (eq. 8)
    residual_max_m_s3: float
    bound_noise_m_s3: float = math.nan  # what sensor noise alone gives (module doc)


def median_max_factor(n_independent: float) -> float:
    """Median of max |x| over N independent standard normals: Φ⁻¹((1 + ½^{1/N})/2)."""
    n = max(float(n_independent), 1.0)
    return float(norm.ppf((1.0 + 0.5 ** (1.0 / n)) / 2.0))


def eq8_bounds(te: TrackingError, t_from_s: float,
               diff: Differentiator = DEFAULT_DIFF) -> Eq8Bounds:
    """Bounds of eqs. (19)–(20) and the eq. (8) residual over ``t >= t_from_s``."""
    lam = te.lambda_1_s
    keep = te.t_s >= t_from_s
    if keep.sum() < 3:
        keep = te.t_s >= te.t_s[-1] - STEADY_TAIL_S
    smooth = te.e_smooth_m if te.e_smooth_m is not None else te.e_m
    e = np.abs(smooth[keep])
    ed = np.abs(te.edot_m_s[keep])
    n = diff.window_samples(te.dt_s)
    noise = math.nan
    if math.isfinite(te.noise_m):
        g0, g1, _ = noise_gains(n, diff.polyorder, te.dt_s)
        span = float(te.t_s[keep][-1] - te.t_s[keep][0]) if keep.sum() > 1 else 0.0
        k = median_max_factor(span / diff.window_s)
        noise = max(lam**3 * k * g0 * te.noise_m, lam**2 * k * g1 * te.noise_m / 2.0)
    if te.sigma_m_s2.size >= n:
        sdot = savgol(te.sigma_m_s2, n, diff.polyorder, 1, te.dt_s)
    else:
        sdot = np.gradient(te.sigma_m_s2, te.dt_s)
    r = (sdot + lam * te.sigma_m_s2)[keep]
    bound = max(lam**3 * float(e.max()), lam**2 * float(ed.max()) / 2.0)
    return Eq8Bounds(float(t_from_s), float(e.max()), float(ed.max()), bound,
                     float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), noise)


def compensated_share(eps_affl_m_s3: float, d_fl_m_s3: float) -> float:
    """1 − ε̂/(m⁻¹|d|)^: the share of the modelling error the adaptive part removes."""
    if not (np.isfinite(eps_affl_m_s3) and np.isfinite(d_fl_m_s3)) or d_fl_m_s3 <= 0:
        return float("nan")
    return float(1.0 - eps_affl_m_s3 / d_fl_m_s3)
