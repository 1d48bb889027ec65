"""Build the responder of a simulated agent from the options ``sim://`` and ``sim serve`` take."""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass

from ada_ground.errors import UsageError
from ada_ground.link.responder import ParamFlash, Responder

PERSONALITIES = ("paper", "ada-affl-2017")
BUILD_NAMES = {"paper": "paper", "ada-affl-2017": "affl2017"}


@dataclass(frozen=True, slots=True)
class SimOptions:
    """What a simulated agent is made of; ``flash`` is the parameter file (None: memory)."""

    plan: str | None = None
    personality: str | None = None  # None: the plan's, else paper
    seed: int | None = None  # None: the plan's, else 0
    flash: str | None = None


def make_responder(opts: SimOptions) -> Responder:
    """A fresh simulated agent behind its responder (UsageError for bad options)."""
    from ada_ground.sim.agent import SimAgent  # the simulator is imported only when used

    personality, seed = opts.personality, opts.seed
    params: dict[str, float] | None = None
    plant: dict[str, float] | None = None
    if opts.plan is not None:
        plan = _load_plan(opts.plan)
        params, plant = dict(plan.params), dict(plan.plant)
        personality = personality or plan.personality
        seed = plan.seed if seed is None else seed
    personality = personality or "paper"
    seed = 0 if seed is None else seed
    if personality not in PERSONALITIES:
        raise UsageError(f"personality {personality!r} is not one of "
                         f"{', '.join(PERSONALITIES)}")
    agent = SimAgent(params, personality=personality, plant=plant, seed=seed)
    uid = zlib.crc32(f"{personality}/{seed}".encode())
    flash = ParamFlash(os.path.expanduser(opts.flash) if opts.flash else None)
    return Responder(agent, flash=flash, build=BUILD_NAMES[personality], uid=uid)


def _load_plan(path: str):  # -> ada_ground.sim.plan.Plan
    """The simulator's plan loader (it raises UsageError naming the bad key)."""
    from ada_ground.sim.plan import load_plan

    return load_plan(path)


_WARM: set[str] = set()


def warm_up(personality: str) -> None:
    """Step a throwaway agent once so the compiled kernels are loaded before a link
    starts (the first loop of a process can take seconds; a real agent never stalls)."""
    if personality in _WARM:
        return
    from ada_ground.sim.agent import SimAgent

    SimAgent(personality=personality).step()
    _WARM.add(personality)
