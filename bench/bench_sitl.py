"""SITL lockstep speed: agent seconds per wall second of the firmware core and the plant.

One dive = arm, homing, the 1 s wait, a 64 s dive, surfacing; every 40 Hz loop is one
MS5803 read, one firmware loop and its 25 ms of step pulses, one plant step. Printed as
ratios: agent time / wall time (target >= 1000x real time, issue 10), and against the
Python agent on the same raw-sensor path (SimAgent(raw_sensor=True)).

Run: .venv/bin/python bench/bench_sitl.py [--dives 5] [--personality paper]
Exit code 1 if the target is missed.
"""

from __future__ import annotations

import argparse
import sys
import time

from ada_ground.sim.agent import SimAgent
from ada_ground.sitl.agent import SitlAgent
from firmware_protocol.dive import DiveState

TARGET = 1000.0


def one_dive(agent: SimAgent | SitlAgent) -> tuple[int, float]:
    """(loops, wall seconds) of one whole dive from arming to surfaced."""
    t0 = time.perf_counter()
    agent.arm()
    agent.start_dive()
    n = 0
    while agent.state != DiveState.SURFACED and n < 10_000:
        agent.step()
        n += 1
    return n, time.perf_counter() - t0


def ratio(make, dives: int) -> float:  # noqa: ANN001
    """Agent time / wall time over ``dives`` dives (the first, warming up, not counted)."""
    make(99).step()
    loops = wall = 0.0
    for seed in range(dives):
        n, w = one_dive(make(seed))
        loops += n
        wall += w
    return loops * SitlAgent.dt_s / wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dives", type=int, default=5)
    ap.add_argument("--personality", default="paper", choices=("paper", "ada-affl-2017"))
    args = ap.parse_args()
    pers = args.personality
    sitl = ratio(lambda s: SitlAgent(personality=pers, seed=s), args.dives)
    sim = ratio(lambda s: SimAgent(personality=pers, seed=s, raw_sensor=True),
                max(1, args.dives // 2))
    print(f"SITL lockstep, {pers}, {args.dives} dives of 64 s: {sitl:,.0f}x real time "
          f"(target >= {TARGET:,.0f}x)")
    print(f"Python agent, same raw-sensor path:       {sim:,.0f}x real time "
          f"(SITL / Python = {sitl / sim:.1f})")
    return 0 if sitl >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
