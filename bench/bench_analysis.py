"""Benchmarks of the analysis (issue 5). Prints ratios, not bare timings.

(a) Writing a 1-hour 40 Hz dive (144 000 samples of one series) to a Rerun file with one
    ``send_columns`` call against one ``rr.log`` per sample. The per-sample way is timed
    on a subset (``--subset``, default 20 000 samples) and extrapolated linearly to the
    hour (said in the output).
(b) ``analyse report`` (analyse + report.rrd + report.html + metrics.json, in process,
    imports and JIT warmed up) on one AFFL and one FL synthetic dive of 64 s, 640 s and
    6400 s (1×, 10×, 100×: up to ~1.8 h of 40 Hz data): the growth ratios of the time per
    sample, which should stay near 1 (no worse than linear; N log N for the FFT).
(c) A campaign: 1, 10, 100 and 1000 simulated 64 s dives written as log folders, then the
    whole report on them, stage by stage (load, analyse, metrics.json, report.rrd,
    report.html): the per-dive cost of N dives against the 1-dive cost (flat = 1), and the
    1000-dive report against the 60 s goal on 2 cores (issue 12).

Run: ``.venv/bin/python bench/bench_analysis.py [--quick] [--campaign-only]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr

from analysis.pipeline import analyse
from analysis.report import write_all
from analysis.synthetic import dive

HOUR_SAMPLES = 3600 * 40


def _recording(path: Path) -> rr.RecordingStream:
    rec = rr.RecordingStream("ada_bench", recording_id=path.stem)
    rec.save(path)
    return rec


def time_send_columns(tmp: Path, n: int) -> float:
    t = np.arange(n) * 0.025
    z = 0.25 + 0.01 * np.sin(t)
    rec = _recording(tmp / "columns.rrd")
    t0 = time.perf_counter()
    rec.send_columns("/dive/z_m", indexes=[rr.TimeColumn("dive_time", duration=t)],
                     columns=rr.Scalars.columns(scalars=z))
    rec.flush()
    dt = time.perf_counter() - t0
    rec.disconnect()
    return dt


def time_log_per_sample(tmp: Path, n: int) -> float:
    t = np.arange(n) * 0.025
    z = 0.25 + 0.01 * np.sin(t)
    rec = _recording(tmp / "rows.rrd")
    t0 = time.perf_counter()
    for ti, zi in zip(t.tolist(), z.tolist(), strict=True):
        rec.set_time("dive_time", duration=ti)
        rec.log("/dive/z_m", rr.Scalars(zi))
    rec.flush()
    dt = time.perf_counter() - t0
    rec.disconnect()
    return dt


def bench_rerun(subset: int) -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        time_send_columns(tmp, 1000)  # warm up
        cols = min(time_send_columns(tmp, HOUR_SAMPLES) for _ in range(3))
        rows_subset = time_log_per_sample(tmp, subset)
        rows = rows_subset * HOUR_SAMPLES / subset
    print(f"(a) 1 h at 40 Hz = {HOUR_SAMPLES} samples: rr.log per sample timed on {subset} "
          f"samples and extrapolated x{HOUR_SAMPLES / subset:.1f}")
    print(f"    send_columns is {rows / cols:.0f}x faster than one rr.log per sample "
          f"(expect >= 50x)")


def time_report(scale: int, tmp: Path, repeats: int) -> float:
    trials = [dive("AFFL", duration_s=64.0 * scale, seed=1, name=f"affl-{scale}"),
              dive("FL", duration_s=64.0 * scale, seed=2, name=f"fl-{scale}")]
    best = float("inf")
    for i in range(repeats):
        t0 = time.perf_counter()
        write_all(analyse(trials), tmp / f"out-{scale}-{i}")
        best = min(best, time.perf_counter() - t0)
    return best


def bench_report(scales: tuple[int, ...], repeats: int) -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        time_report(1, tmp, 1)  # warm up imports, numba, matplotlib fonts
        times = {s: time_report(s, tmp, repeats) for s in scales}
    print(f"(b) analyse report, 2 trials, 64 s x {', '.join(f'{s}' for s in scales)} "
          f"(up to {64 * scales[-1] / 3600:.1f} h of 40 Hz data each):")
    for a, b in zip(scales, scales[1:], strict=False):
        ratio = times[b] / times[a]
        print(f"    {b // a}x data -> {ratio:.2f}x time "
              f"(time per sample x{ratio / (b / a):.2f}; <= 1 means no worse than linear)")
    print(f"    {scales[-1]}x data vs 1x: {times[scales[-1]] / times[scales[0]]:.1f}x time")


STAGES = ("load", "analyse", "metrics.json", "report.rrd", "report.html")


def time_campaign(folder: Path, out: Path) -> dict[str, float]:
    """Wall seconds of each stage of the report over the log folders below ``folder``."""
    from analysis import html_writer, metrics_json, rerun_writer
    from analysis.inputs import load_inputs

    out.mkdir(parents=True, exist_ok=True)
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    trials = load_inputs([folder])
    t1 = time.perf_counter()
    rep = analyse(trials)
    t2 = time.perf_counter()
    metrics_json.write(rep, out / "metrics.json")
    t3 = time.perf_counter()
    rerun_writer.write_recording(rep, out / "report.rrd")
    t4 = time.perf_counter()
    html_writer.write(rep, out / "report.html")
    t5 = time.perf_counter()
    for name, a, b in zip(STAGES, (t0, t1, t2, t3, t4), (t1, t2, t3, t4, t5), strict=True):
        times[name] = b - a
    return times


def bench_campaign(sizes: tuple[int, ...]) -> None:
    import os

    from ada_ground.sim.batch import simulate_plan, write_trials
    from ada_ground.sim.plan import load_plan

    plan = load_plan("hold")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        res = simulate_plan(plan, controller="affl", trials=max(sizes))
        for n in sizes:  # the first n trials of one batch: dives of the same kind
            sub = type(res)(res.personality, res.params, res.plant, res.seed,
                            res.trims_cm3[:n], res.records[:n])
            write_trials(sub, tmp / f"dives-{n}", plan)
        time_campaign(tmp / f"dives-{sizes[0]}", tmp / "warm")  # imports, numba, fonts
        rows = {n: time_campaign(tmp / f"dives-{n}", tmp / f"out-{n}") for n in sizes}
    one = rows[sizes[0]]
    cores = os.cpu_count() or 1
    print(f"(c) a campaign of simulated 64 s dives ({cores} cores, load average "
          f"{os.getloadavg()[0]:.1f}); per-dive cost of N dives ÷ the 1-dive cost:")
    print("    " + " ".join(f"{s:>13}" for s in ("N", *STAGES, "total")))
    for n, t in rows.items():
        per = [t[s] / n / one[s] for s in STAGES]
        total = sum(t.values()) / n / sum(one.values())
        print("    " + " ".join(f"{x:>13}" for x in (
            str(n), *(f"{p:.2f}" for p in per), f"{total:.2f}")))
    big = max(sizes)
    t = rows[big]
    share = ", ".join(f"{s} {100 * t[s] / sum(t.values()):.0f} %" for s in STAGES)
    print(f"    {big} dives: the whole report in {sum(t.values()) / 60.0:.2f}× the 60 s goal "
          f"({share})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subset", type=int, default=20_000)
    ap.add_argument("--quick", action="store_true", help="fewer repeats, smaller subset")
    ap.add_argument("--campaign-only", action="store_true", help="only (c)")
    args = ap.parse_args()
    if not args.campaign_only:
        bench_rerun(5_000 if args.quick else args.subset)
        bench_report((1, 10, 100), 1 if args.quick else 3)
    bench_campaign((1, 10, 100) if args.quick else (1, 10, 100, 1000))


if __name__ == "__main__":
    main()
