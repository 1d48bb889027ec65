"""What the report's figures show, computed once for every renderer (Rerun and matplotlib).

Both the recording (``rerun_panels``) and the HTML figures (``figures``) take their
choices from here, so the two never disagree: which trials a panel groups, their
colours, when a group is drawn as a band (median and 5–95 %) instead of one line per
trial, the steady-state window, the boxes of eqs. (19)–(20), the lines marked on a
spectrum and where its numbers come from. Pure functions over a :class:`Report`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps

from analysis.phase import STEADY_TAIL_S
from analysis.pipeline import Report, TrialResult

SMALL_MULTIPLES_MAX = 12  # up to this many trials per group: one line each; more: a band
BAND_PERCENTILES = (5.0, 50.0, 95.0)
MAX_POINTS = 4000  # per drawn curve: more than a panel has pixels
SPECTRUM_FMAX_HZ = 2.0
# The paper's bounds read off Figs. 7–8 (§IV-B): |ε| ≤ 0.01 (AFFL), |d| ≤ 0.05 (FL).
PAPER_BOUND = {"AFFL": 0.01, "FL": 0.05}
# The paper's Ē of eq. (22), §IV-C, keyed (experiment, controller).
PAPER_ENERGY = {("hold", "AFFL"): 26.06, ("hold", "FL"): 26.54,
                ("sine", "AFFL"): 26.32, ("sine", "FL"): 26.09}
EXPERIMENT_ORDER = {"hold": 0, "sine": 1, "waves": 2}
CONTROLLER_ORDER = {"AFFL": 0, "FL": 1}
CMAPS = {"AFFL": "Blues", "FL": "Oranges"}
OTHER_CMAPS = ("Greens", "Purples", "Greys", "YlOrBr")
SETPOINT_RGB = (0.82, 0.82, 0.82)


def experiments(report: Report) -> list[str]:
    """Experiments in the paper's order: hold, sine, waves, then the rest by name."""
    names = {r.trial.experiment for r in report.results}
    return sorted(names, key=lambda n: (EXPERIMENT_ORDER.get(n, 9), n))


def controllers(results: Sequence[TrialResult]) -> list[str]:
    """Controllers of ``results``: AFFL, FL, then labels by name."""
    names = {r.trial.controller for r in results}
    return sorted(names, key=lambda c: (CONTROLLER_ORDER.get(c, 9), c))


def groups(report: Report, experiment: str) -> dict[str, list[TrialResult]]:
    """Trials of one experiment by controller (AFFL, FL, labels), trials in input order."""
    rs = [r for r in report.results if r.trial.experiment == experiment]
    return {c: [r for r in rs if r.trial.controller == c] for c in controllers(rs)}


def group_keys(report: Report) -> list[str]:
    """The report's 'experiment/controller' groups in the figures' order (experiments in
    the paper's order, then AFFL, FL, labels): every table lists its rows in it."""
    return [f"{exp}/{ctrl}" for exp in experiments(report) for ctrl in groups(report, exp)]


def _cmap(controller: str, all_controllers: Sequence[str] = ()) -> str:
    if controller in CMAPS:
        return CMAPS[controller]
    others = [c for c in sorted(set(all_controllers) | {controller}) if c not in CMAPS]
    return OTHER_CMAPS[others.index(controller) % len(OTHER_CMAPS)]


def base_rgb(controller: str, all_controllers: Sequence[str] = ()) -> tuple[float, float, float]:
    """The controller's colour (AFFL blue, FL orange, labels green, purple, ...)."""
    r, g, b, _ = colormaps[_cmap(controller, all_controllers)](0.62)
    return (r, g, b)


def trial_rgbs(controller: str, n: int, all_controllers: Sequence[str] = ()
               ) -> list[tuple[float, float, float]]:
    """``n`` distinguishable shades of the controller's colour, light to dark (they
    stay visible on the viewer's dark background and on white paper)."""
    cmap = colormaps[_cmap(controller, all_controllers)]
    xs = [0.62] if n == 1 else np.linspace(0.45, 0.92, n)
    return [tuple(cmap(float(x))[:3]) for x in xs]


def rgba8(rgb: Sequence[float], alpha: float = 1.0) -> tuple[int, int, int, int]:
    """0..1 floats -> 0..255 ints (Rerun's colours)."""
    return (*(int(round(255 * c)) for c in rgb[:3]), int(round(255 * alpha)))


def as_band(n_trials: int) -> bool:
    """True when a group is shown as a band instead of one line per trial."""
    return n_trials > SMALL_MULTIPLES_MAX


def thin(*arrays: np.ndarray, max_points: int = MAX_POINTS) -> list[np.ndarray]:
    """Every k-th sample so a curve has at most ``max_points`` points."""
    step = max(1, arrays[0].size // max_points)
    return [np.asarray(a)[::step] for a in arrays]


@dataclass(frozen=True, eq=False)
class Band:
    """Percentiles of one quantity over trials on a common time grid."""

    t_s: np.ndarray
    low: np.ndarray  # 5 %
    median: np.ndarray
    high: np.ndarray  # 95 %
    n: int


def band(ts: Sequence[np.ndarray], ys: Sequence[np.ndarray], points: int = 1000) -> Band:
    """5 %, median and 95 % of ``ys`` (each over its own ``ts``) on a uniform grid up to
    the longest record; past a trial's end it does not count."""
    t_end = max(float(t[-1]) for t in ts)
    t0 = min(float(t[0]) for t in ts)
    grid = np.linspace(t0, t_end, points)
    stack = np.full((len(ts), grid.size), np.nan)
    for i, (t, y) in enumerate(zip(ts, ys, strict=True)):
        inside = (grid >= t[0]) & (grid <= t[-1])
        stack[i, inside] = np.interp(grid[inside], t, y)
    lo, med, hi = column_percentiles(stack, BAND_PERCENTILES)
    return Band(grid, lo, med, hi, len(ts))


def column_percentiles(stack: np.ndarray, qs: Sequence[float]) -> list[np.ndarray]:
    """Percentiles (linear interpolation) of each column over its finite values, NaN
    where a column has none — ``np.nanpercentile(stack, qs, axis=0)`` without its
    per-column Python loop."""
    s = np.sort(stack, axis=0)  # NaN sorts last
    n = np.sum(np.isfinite(stack), axis=0)
    cols = np.arange(stack.shape[1])
    out = []
    for q in qs:
        pos = np.maximum(n - 1, 0) * (q / 100.0)
        lo = np.floor(pos).astype(int)
        hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
        frac = pos - lo
        v = s[lo, cols] * (1 - frac) + s[hi, cols] * frac
        out.append(np.where(n > 0, v, np.nan))
    return out


def steady_window(results: Sequence[TrialResult]) -> tuple[float, float]:
    """The last STEADY_TAIL_S of the longest record: where the steady-state metrics
    (mean and RMS z̃) are taken."""
    t_end = max(float(r.error.t_s[-1]) for r in results)
    return max(0.0, t_end - STEADY_TAIL_S), t_end


def lam(r: TrialResult) -> float:
    """The trial's λ (CTRL_LAMBDA)."""
    return float(r.trial.params.get("CTRL_LAMBDA", 1.0))


def bound_box(bound_m_s3: float, lam_: float) -> tuple[float, float]:
    """Half-sizes (|z̃| [m], |ż̃| [m/s]) of the set of eqs. (19)–(20): ε/λ³, 2ε/λ²."""
    return bound_m_s3 / lam_**3, 2.0 * bound_m_s3 / lam_**2


def steady_part(r: TrialResult) -> tuple[np.ndarray, np.ndarray]:
    """(z̃, ż̃) after the portrait's settling (where its eq. 19–20 bound is read)."""
    p = r.portrait
    keep = p.t_s >= r.bounds.t_from_s
    if not np.any(keep):
        keep = p.t_s >= p.t_s[-1] / 2
    return p.e_m[keep], p.edot_m_s[keep]


def dhat_is_zero(r: TrialResult) -> bool:
    """True when the trial has no d̂ or d̂ ≡ 0 (plain FL, the published φ = 0 build)."""
    return r.dhat is None or not np.any(np.asarray(r.dhat.d_hat_n_s) != 0)


def dhat_source(r: TrialResult) -> str:
    """Where d̂ comes from, in words ("logged on board, 2 Hz")."""
    if r.dhat is None:
        return "none"
    how = "logged on board" if r.dhat.source == "logged" else "replayed from the depth log"
    return f"{how}, {r.dhat.fs_hz:g} Hz"


def trials_word(n: int) -> str:
    """'trial' for one, 'trials' otherwise."""
    return "trial" if n == 1 else "trials"


def n_trials(n: int, shown: int | None = None) -> str:
    """'1 trial', '3 trials', or '12 of 100 trials' when only ``shown`` of them are drawn:
    the count as a title says it."""
    if shown is not None and shown < n:
        return f"{shown} of {n} {trials_word(n)}"
    return f"{n} {trials_word(n)}"


def zero_dhat_text(ctrl: str, rs: Sequence[TrialResult], name: str = "d̂") -> str:
    """Why a controller has no spectrum, in one sentence."""
    why = ("plain feedback linearisation: eq. (6) without the adaptive term"
           if ctrl == "FL" else "the adaptive term is off in these trials (φ = 0 or no d̂ "
           "in the log)")
    where = "in its one trial" if len(rs) == 1 else f"in all {n_trials(len(rs))}"
    return f"**{ctrl}: {name} ≡ 0 {where}** — {why}, so there is no spectrum."


@dataclass(frozen=True, eq=False)
class Curve:
    """A spectrum as drawn: frequency [Hz], amplitude [N/s], optional confidence band."""

    freq_hz: np.ndarray
    amplitude: np.ndarray
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None


def spectrum_curve(r: TrialResult, fmax_hz: float = SPECTRUM_FMAX_HZ) -> Curve | None:
    """The trial's d̂ spectrum up to ``fmax_hz`` (DC left out); a spectrum kind with a
    confidence interval exposes ``lower``/``upper`` arrays and they are drawn as a band."""
    s = r.spectrum
    if s is None or dhat_is_zero(r):
        return None
    keep = (s.freq_hz > 0) & (s.freq_hz <= min(fmax_hz, s.fs_hz / 2))
    lo, hi = getattr(s, "lower", None), getattr(s, "upper", None)
    return Curve(s.freq_hz[keep], s.amplitude[keep],
                 None if lo is None else np.asarray(lo)[keep],
                 None if hi is None else np.asarray(hi)[keep])


@dataclass(frozen=True)
class Marker:
    """A frequency marked on a spectrum."""

    freq_hz: float
    label: str
    kind: str  # "profile" or "waves"


PEAK_LABELS = 4  # the strongest peaks of a trial are labelled, at most this many
PEAK_LABEL_GAP = 0.045  # labelled peaks this fraction of the axis apart: labels do not overlap


def labelled_peaks(peaks: Sequence, f_max_hz: float, n: int = PEAK_LABELS,
                   gap: float = PEAK_LABEL_GAP) -> list:
    """The strongest ``peaks`` (strongest first) up to ``f_max_hz``, at most ``n``, none
    closer than ``gap`` x ``f_max_hz`` to a stronger one already labelled."""
    out: list = []
    for p in peaks:
        if p.bin_freq_hz <= f_max_hz and all(
                abs(p.bin_freq_hz - q.bin_freq_hz) >= gap * f_max_hz for q in out):
            out.append(p)
        if len(out) == n:
            break
    return out


def spectrum_markers(results: Sequence[TrialResult]) -> list[Marker]:
    """The profile line 1/PROF_PERIOD (sine dives) and the wave line (waves dives)."""
    out: dict[str, Marker] = {}
    for r in results:
        period = r.trial.params.get("PROF_PERIOD") if int(r.trial.params.get(
            "PROF_KIND", 0)) == 1 else None
        if period:
            out.setdefault("profile", Marker(1.0 / period, f"profile 1/{period:g} s", "profile"))
        if r.waves is not None and math.isfinite(r.waves.vertical_period_s) \
                and r.waves.vertical_period_s > 0:
            w = r.waves.vertical_period_s
            out.setdefault("waves", Marker(1.0 / w, f"waves 1/{w:.3g} s", "waves"))
    return list(out.values())


def log_range(values: np.ndarray, max_decades: float = 4.0) -> tuple[float, float]:
    """Whole decades holding every positive value, at most ``max_decades`` below the top."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return 1e-3, 1.0
    top = 10.0 ** math.ceil(math.log10(float(v.max())) - 1e-9)
    low = 10.0 ** math.floor(math.log10(float(v.min())) + 1e-9)
    low = max(low, top / 10.0**max_decades)
    return (low, top) if low < top else (top / 10.0, top)


def energy_ratio(report: Report, experiment: str) -> float:
    """Mean Ē(AFFL) / mean Ē(FL) of one experiment (NaN without both)."""
    st = report.by_experiment_controller
    a, f = st.get(f"{experiment}/AFFL"), st.get(f"{experiment}/FL")
    if a is None or f is None or not (a["energy"].n and f["energy"].n) \
            or f["energy"].mean == 0:
        return math.nan
    return a["energy"].mean / f["energy"].mean


def paper_ratio(experiment: str) -> float:
    """The paper's Ē_AFFL / Ē_FL for a hold or sine experiment (plan names like
    ``hold-2017`` count as hold), NaN otherwise."""
    a, f = (PAPER_ENERGY.get((paper_experiment(experiment), c)) for c in ("AFFL", "FL"))
    return a / f if a and f else math.nan


def paper_experiment(experiment: str) -> str:
    """The paper's experiment a plan name stands for (``hold-2017`` -> ``hold``)."""
    return experiment.split("-", 1)[0]


def paper_personality_note(report: Report) -> str | None:
    """One line when both controllers ran the ``paper`` personality: there FL and AFFL
    are expected to look alike (docs/validation.md)."""
    exps = [exp for exp in experiments(report)
            if {"AFFL", "FL"} <= (g := groups(report, exp)).keys()
            and all(r.trial.personality == "paper" for c in ("AFFL", "FL") for r in g[c])]
    if exps:
        return (f"{', '.join(exps)}: with the `paper` personality (eq. 4 as printed) FL "
                "and AFFL are expected to look alike: the law acts on the membrane rate and so "
                "integrates the error, leaving FL no steady offset for the adaptive "
                "term to remove (docs/validation.md).")
    return None


ORBIT_S = 10.0  # the orbit figure shows the last 10 s of a waves dive


def orbit(r: TrialResult, last_s: float = ORBIT_S) -> tuple[np.ndarray, np.ndarray] | None:
    """(x − linear drift [m], true depth [m]) over the last ``last_s`` from the
    simulator's truth (paper Figs. 10–11); None without truth."""
    tr = r.trial.truth
    if tr is None or r.waves is None or "x_m" not in tr.columns:
        return None
    t = tr["t_s"].to_numpy(float)
    keep = t >= t[-1] - last_s
    x = tr["x_m"].to_numpy(float)[keep]
    z = tr["z_true_m" if "z_true_m" in tr.columns else "z_m"].to_numpy(float)[keep]
    return x - np.polyval(np.polyfit(t[keep], x, 1), t[keep]), z


def short_names(names: Sequence[str]) -> list[str]:
    """Trial names without their common prefix ("sine-affl-trial-000" -> "000")."""
    if len(names) < 2:
        return list(names)
    pre = 0
    first = names[0]
    while pre < len(first) and all(len(n) > pre and n[pre] == first[pre] for n in names):
        pre += 1
    while pre > 0 and first[pre - 1] not in "-_/.":
        pre -= 1
    return [n[pre:] or n for n in names]
