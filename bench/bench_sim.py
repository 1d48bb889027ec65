"""Simulated seconds per wall second: one 64 s dive, the SimAgent loop, a 1000-dive batch.

Not a timed test: prints ratios to real time with the core count (issue 3 targets:
one dive >= 1000x, 1000 dives >= 50 000x aggregate on 2 cores). Run:
``.venv/bin/python bench/bench_sim.py [--trials 1000] [--write 100]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numba

from ada_ground.sim.agent import SimAgent
from ada_ground.sim.batch import simulate, write_trials
from firmware_protocol import DiveState

DIVE_S = 64.0


def _best(fn, repeat: int = 3) -> float:  # noqa: ANN001
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--write", type=int, default=100, help="dives to write as log folders")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"cores: {cores} (numba threads {numba.get_num_threads()}), load average {load:.2f}")
    for pers in ("paper", "ada-affl-2017"):
        simulate(personality=pers, trials=2)  # compile / load the cache
        one = _best(lambda p=pers: simulate(personality=p, trials=1))
        print(f"[{pers}] one 64 s dive (batch kernel, N = 1): {DIVE_S / one:,.0f}x real time")

        def agent_dive(p: str = pers) -> None:
            a = SimAgent(personality=p)
            a.arm()
            a.start_dive()
            while a.step().state != DiveState.SURFACING:
                pass

        t = _best(agent_dive, repeat=2)
        print(f"[{pers}] one dive through SimAgent.step (40 Hz API, incl. homing): "
              f"{(DIVE_S + 3.0) / t:,.0f}x real time")
        big = _best(lambda p=pers: simulate(personality=p, trials=args.trials), repeat=2)
        c0 = time.process_time()
        simulate(personality=pers, trials=args.trials)
        cpu = time.process_time() - c0
        print(f"[{pers}] {args.trials} dives in one batch: "
              f"{args.trials * DIVE_S / big:,.0f}x real time aggregate ({big:.2f} s wall); "
              f"{cpu:.2f} CPU s, i.e. {args.trials * DIVE_S / (cpu / cores):,.0f}x on "
              f"{cores} otherwise idle cores")
    plain = _best(lambda: simulate(trials=args.trials), repeat=2)
    noisy = _best(lambda: simulate(trials=args.trials, plant={
        "noise_corr_s": 0.2, "motor_noise_pa": 5.0}), repeat=2)
    print(f"[paper] {args.trials} dives with coloured and motor-tied sensor noise: "
          f"{noisy / plain:.2f}x the time of the datasheet's white noise")
    res = simulate(trials=args.write)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_trials(res, tmp)
        w = time.perf_counter() - t0
    print(f"[paper] writing {args.write} log folders (images, parquet, meta, fsync): "
          f"{args.write * DIVE_S / w:,.0f}x real time ({w / args.write * 1e3:.0f} ms/dive)")


if __name__ == "__main__":
    main()
