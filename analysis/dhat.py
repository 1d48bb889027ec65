"""d̂, the controller's estimate of the unmodelled dynamics (eqs. 4, 6), for the spectrum.

**Best source first.** Wherever the log holds the 40 Hz depth, d̂ is the exact replay of
the one control-law implementation (``ada_ground.control.replay.replay``) over it with
the trial's parameters and personality: the firmware's d̂ depends only on the depth
history and the parameters, so the replay reproduces the on-board d̂ bit for bit at
every 25 ms loop. Only when no 40 Hz depth exists is the logged d̂ used (the 2 Hz
EEPROM records' ``d_hat_n_s``); those records are every 20th loop's value, decimated
without an anti-alias filter, so everything between 1 Hz and the loop's 20 Hz Nyquist
folds into 0–1 Hz: the result is marked ``aliased`` and :func:`aliases_hz` names the
band that folds onto each reported peak. Where both exist, the logged values are
cross-checked against the replay at the log instants (:class:`ReplayCheck`).
Units: the paper's d̂ [N/s].
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.errors import AnalysisError
from analysis.trajectory import sample_interval_s, uniform
from firmware_protocol.params import LOOP_RATE_HZ

COLUMN = "d_hat_n_s"
REPLAY = "replay"
LOGGED = "logged"


@dataclass(frozen=True)
class ReplayCheck:
    """Replayed d̂ against the logged d̂ at the logged times."""

    n: int
    rms_logged_n_s: float
    rms_diff_n_s: float
    max_abs_diff_n_s: float


@dataclass(frozen=True, eq=False)
class Dhat:
    """A uniformly sampled d̂ series and where it came from."""

    t_s: np.ndarray
    d_hat_n_s: np.ndarray
    source: str  # "replay" (40 Hz, exact) or "logged" (the log's own samples)
    fs_hz: float
    check: ReplayCheck | None
    replay: pd.DataFrame | None  # the replayed law's outputs (on-board ż, z̈, σ, d̂), if run
    loop_rate_hz: float = LOOP_RATE_HZ

    @property
    def aliased(self) -> bool:
        """True when d̂ is sampled below the loop rate without an anti-alias filter."""
        return self.fs_hz < self.loop_rate_hz - 1e-6


def aliases_hz(f_hz: float, fs_hz: float, f_max_hz: float = LOOP_RATE_HZ / 2
               ) -> tuple[float, ...]:
    """Frequencies in [0, ``f_max_hz``] that a sampling at ``fs_hz`` folds onto ``f_hz``:
    ``|k·fs ± f|`` for k = 0, 1, ... (``f_hz`` itself first)."""
    f = abs(float(f_hz)) % fs_hz
    f = min(f, fs_hz - f)
    out = [f]
    k = 1
    while k * fs_hz - f <= f_max_hz + 1e-9:
        for cand in (k * fs_hz - f, k * fs_hz + f):
            if cand <= f_max_hz + 1e-9 and all(abs(cand - o) > 1e-9 for o in out):
                out.append(cand)
        k += 1
    return tuple(out)


def logged(frame: pd.DataFrame | None) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, d̂) from a frame with a finite ``d_hat_n_s`` column, else None."""
    if frame is None or COLUMN not in frame.columns or "t_s" not in frame.columns:
        return None
    d = frame[COLUMN].to_numpy(dtype=float)
    t = frame["t_s"].to_numpy(dtype=float)
    keep = np.isfinite(d) & np.isfinite(t)
    if keep.sum() < 8:
        return None
    return t[keep], d[keep]


def replayed(samples_40hz: pd.DataFrame | None, params: Mapping[str, float],
             personality: str) -> pd.DataFrame | None:
    """The control law replayed over the 40 Hz depth (columns of ``replay``), or None."""
    if samples_40hz is None or len(samples_40hz) < 8:
        return None
    try:
        from ada_ground.control.replay import replay
    except ImportError:
        return None
    # the replayed observer needs every 25 ms loop: rows a noisy capture lost are
    # linearly interpolated onto the uniform grid
    t, z = uniform(samples_40hz["t_s"].to_numpy(dtype=float),
                   samples_40hz["z_m"].to_numpy(dtype=float), "40 Hz depth")
    try:
        out = replay(t, z, dict(params), personality=personality)
    except Exception as exc:  # the replay's own errors carry their message
        raise AnalysisError(f"replay of d_hat failed: {exc}") from exc
    return out


def compare(t_log: np.ndarray, d_log: np.ndarray, t_rep: np.ndarray, d_rep: np.ndarray
            ) -> ReplayCheck | None:
    """Replay at the logged times (the log instants are loop instants) against the log."""
    keep = (t_log >= t_rep[0] - 1e-9) & (t_log <= t_rep[-1] + 1e-9)
    if keep.sum() < 3:
        return None
    diff = np.interp(t_log[keep], t_rep, d_rep) - d_log[keep]
    return ReplayCheck(int(keep.sum()), float(np.sqrt(np.mean(d_log[keep] ** 2))),
                       float(np.sqrt(np.mean(diff**2))), float(np.max(np.abs(diff))))


def dhat(records_2hz: pd.DataFrame | None, samples_40hz: pd.DataFrame | None,
         params: Mapping[str, float], personality: str) -> Dhat | None:
    """d̂ of one trial from the best source (module doc); None when there is none."""
    log = logged(records_2hz) or logged(samples_40hz)
    frame = replayed(samples_40hz, params, personality)
    rep = None if frame is None else (frame["t_s"].to_numpy(float),
                                      frame[COLUMN].to_numpy(float))
    check = compare(*log, *rep) if log is not None and rep is not None else None
    if rep is not None:
        t, d = uniform(*rep, what="d_hat")
        source = REPLAY
    elif log is not None:
        t, d = uniform(*log, what="d_hat")
        source = LOGGED
    else:
        return None
    return Dhat(t, d, source, 1.0 / sample_interval_s(t), check, frame)
