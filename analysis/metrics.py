"""Per-trial tracking metrics and their mean ± std per controller and experiment.

Definitions (docs/analysis.md), all on the tracking error z̃ = z − z_d:
- steady-state error: mean and RMS of z̃ over the last ``STEADY_TAIL_S`` = 20 s;
- settling time: the first time after which |z̃ − z̃_ss| stays within the band
  max(``BAND_FRAC``·|z̃(0) − z̃_ss|, ``BAND_MIN_M``) (10 %, at least 1 cm) — the classic
  definition around the value the response settles to, so a controller with a
  steady-state offset still "settles"; NaN if it never does, or only inside the last
  20 s (the band is then defined by the very samples that "settle");
- RMS tracking error and IAE = ∫|z̃| dt over the whole record, and the RMS after the
  descent (t − t₀ ≥ ``DESCENT_S`` = 10 s: the first seconds of a dive from the surface
  are the approach, not tracking);
- overshoot (step-like profiles only): how far z goes past z_d in the direction of the
  initial step [m], and as a fraction of that step.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

STEADY_TAIL_S = 20.0
DESCENT_S = 10.0
BAND_FRAC = 0.10
BAND_MIN_M = 0.01


@dataclass(frozen=True)
class Tracking:
    """Scalar tracking metrics of one trial."""

    settling_time_s: float
    steady_state_error_m: float  # mean z̃ over the last 20 s
    steady_state_rms_m: float  # RMS z̃ over the last 20 s
    rms_error_m: float
    rms_after_descent_m: float  # RMS z̃ for t − t₀ ≥ DESCENT_S
    iae_m_s: float
    overshoot_m: float
    overshoot_frac: float
    duration_s: float


def steady_state(t_s: np.ndarray, e_m: np.ndarray, tail_s: float = STEADY_TAIL_S
                 ) -> tuple[float, float]:
    """(mean, RMS) of z̃ over the last ``tail_s`` seconds."""
    tail = t_s >= t_s[-1] - tail_s
    e = e_m[tail]
    return float(np.mean(e)), float(np.sqrt(np.mean(e**2)))


def settling_time(t_s: np.ndarray, e_m: np.ndarray, tail_s: float = STEADY_TAIL_S,
                  band_frac: float = BAND_FRAC, band_min_m: float = BAND_MIN_M) -> float:
    """First time [s] after which z̃ stays within the band around its steady value."""
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(e_m, dtype=float)
    e_ss, _ = steady_state(t, e, tail_s)
    band = max(band_frac * abs(e[0] - e_ss), band_min_m)
    outside = np.flatnonzero(np.abs(e - e_ss) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    if last >= t.size - 1 or t[last + 1] > t[-1] - tail_s:
        return math.nan
    return float(t[last + 1])


def rms_after(t_s: np.ndarray, e_m: np.ndarray, skip_s: float = DESCENT_S) -> float:
    """RMS of z̃ for t − t₀ ≥ ``skip_s`` (the whole record if it is shorter)."""
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(e_m, dtype=float)
    keep = t - t[0] >= skip_s - 1e-9
    if not keep.any():
        keep[:] = True
    return float(np.sqrt(np.mean(e[keep] ** 2)))


def overshoot(z_m: np.ndarray, z_d_m: np.ndarray) -> tuple[float, float]:
    """(overshoot [m], overshoot / initial step) past z_d, in the initial step's direction."""
    step = float(z_d_m[0] - z_m[0])
    if abs(step) < 1e-6:
        return 0.0, 0.0
    past = np.sign(step) * (np.asarray(z_m) - np.asarray(z_d_m))
    os_m = max(float(np.max(past)), 0.0)
    return os_m, os_m / abs(step)


def tracking(t_s: np.ndarray, z_m: np.ndarray, z_d_m: np.ndarray,
             step_like: bool = True) -> Tracking:
    """All scalar metrics of one record (see module doc)."""
    t = np.asarray(t_s, dtype=float)
    z = np.asarray(z_m, dtype=float)
    zd = np.asarray(z_d_m, dtype=float)
    e = z - zd
    mean_ss, rms_ss = steady_state(t, e)
    os_m, os_frac = overshoot(z, zd) if step_like else (math.nan, math.nan)
    iae = float(np.trapezoid(np.abs(e), t))
    return Tracking(settling_time(t, e), mean_ss, rms_ss, float(np.sqrt(np.mean(e**2))),
                    rms_after(t, e), iae, os_m, os_frac, float(t[-1] - t[0]))


@dataclass(frozen=True)
class MeanStd:
    """Mean ± sample standard deviation of one metric over ``n`` finite values."""

    mean: float
    std: float
    n: int


def mean_std(values: Iterable[float | None]) -> MeanStd:
    """Mean and sample std (ddof = 1; 0 for one value) over the finite values."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if v.size == 0:
        return MeanStd(math.nan, math.nan, 0)
    return MeanStd(float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0, int(v.size))


def group_stats(rows: Sequence[dict], keys: Sequence[str], by: Sequence[str]
                ) -> dict[str, dict[str, MeanStd]]:
    """``{group: {key: MeanStd}}`` with groups named by joining the ``by`` fields with '/'."""
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault("/".join(str(row[b]) for b in by), []).append(row)
    return {g: {k: mean_std(r.get(k) for r in rs) for k in keys}
            for g, rs in sorted(groups.items())}
