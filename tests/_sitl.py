"""Helpers of the SITL tests: one dive driven the same way on both agents."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ada_ground.sim.agent import SimAgent
from ada_ground.sitl.agent import SitlAgent
from firmware_protocol.dive import DiveState

MAX_LOOPS = 8000


def f32(params: Mapping[str, float]) -> dict[str, float]:
    """Parameters as they travel over MAVLink and as the firmware holds them (float32)."""
    return {k: float(np.float32(v)) for k, v in params.items()}


def pair(params: Mapping[str, float], personality: str, seed: int,
         plant: Mapping[str, float] | None = None) -> tuple[SimAgent, SitlAgent]:
    """The Python agent on the raw D1/D2 path and the SITL firmware, same inputs."""
    p = f32(params)
    return (SimAgent(p, personality=personality, plant=plant, seed=seed, raw_sensor=True),
            SitlAgent(p, personality=personality, plant=plant, seed=seed))


def dive(agent: SimAgent | SitlAgent, idle_loops: int = 3) -> list[tuple[int, float]]:
    """A few idle loops, arm, start, step until surfaced: (state, true depth) per loop."""
    out = []
    for _ in range(idle_loops):
        agent.step()
    agent.arm()
    agent.start_dive()
    while agent.state != DiveState.SURFACED and len(out) < MAX_LOOPS:
        agent.step()
        out.append((int(agent.state), agent.truth["z_m"]))
    return out
