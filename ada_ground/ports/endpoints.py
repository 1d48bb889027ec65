"""Which agent runs behind a simulated port: the options ``sim://`` and ``sim serve`` take.

An *agent endpoint* is what a port adapter drives (:class:`AgentEndpoint`): bytes in
from the ground, bytes out, one 40 Hz loop at a time, told the link's clock. Three kinds:
the Python simulated agent behind its MAVLink :class:`Responder` (``firmware=python``),
the firmware core built for the host in lockstep with the same simulator,
:class:`ada_ground.sitl.agent.SitlAgent` (``firmware=sitl``), and a simulated ADA running
the published sketch (``build=published``: text, no MAVLink; :mod:`ada_ground.ports.published`).
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass
from typing import Protocol

from ada_ground.errors import UsageError
from ada_ground.link.flash import Flash
from ada_ground.link.responder import Responder
from ada_ground.ports.flash import FileFlash
from firmware_protocol import builds
from firmware_protocol.errors import ProtocolError


class AgentEndpoint(Protocol):
    """What a port adapter drives (``ports.runner.AgentRunner``)."""

    build: str

    @property
    def dt_s(self) -> float: ...

    @property
    def personality(self) -> str: ...

    @property
    def now_s(self) -> float: ...

    @property
    def params(self) -> dict[str, float]: ...  # what the agent holds (tests, banners)

    def logs(self) -> dict[int, bytes]: ...  # log id -> image as the agent holds it

    def receive_data(self, data: bytes) -> None: ...
    def data_to_send(self, max_bytes: int | None = None) -> bytes: ...
    def step(self) -> object: ...
    def tick(self, now_s: float) -> None: ...
    # optional: ``usb_serial = True`` -- with baud 0 the runner moves bytes only as fast
    # as the host reads them (USB flow control) instead of all at once


PUBLISHED = "published"
BUILDS = (PUBLISHED,)  # sim://?build=...; absent: our firmware (MAVLink)


FIRMWARES = ("python", "sitl")  # the Python agent, or the firmware core in SITL


@dataclass(frozen=True, slots=True)
class SimOptions:
    """What a simulated agent is made of; ``flash`` is the parameter file (None: memory)."""

    plan: str | None = None
    personality: str | None = None  # None: the plan's, else paper
    seed: int | None = None  # None: the plan's, else 0
    flash: str | None = None
    firmware: str = "python"  # one of FIRMWARES
    build: str | None = None  # None: our firmware (MAVLink); "published": the sketch
    press_s: float | None = 0.0  # published: pressed under water at this agent time
    join_bytes: int | None = None  # published: the host joins this far into the dump
    noise: float = 0.0  # published: probability that a dump character is corrupted


def open_flash(path: str | None) -> Flash | None:
    """The agent's flash: a file (``~`` expanded), or None for memory only."""
    return FileFlash(os.path.expanduser(path)) if path else None


def make_endpoint(opts: SimOptions) -> AgentEndpoint:
    """A freshly booted simulated agent behind its port (UsageError for bad options)."""
    if opts.build is not None:
        return _make_published(opts)
    from ada_ground.sim.agent import SimAgent  # the simulator is imported only when used
    from ada_ground.sim.plan import load_plan

    personality, seed = opts.personality, opts.seed
    params: dict[str, float] | None = None
    plant: dict[str, float] | None = None
    if opts.plan is not None:
        plan = load_plan(opts.plan)
        params, plant = dict(plan.params), dict(plan.plant)
        personality = personality or plan.personality
        seed = plan.seed if seed is None else seed
    personality = personality or builds.PAPER
    seed = 0 if seed is None else seed
    try:
        build = builds.build_name(personality)
    except ProtocolError as exc:
        raise UsageError(str(exc)) from None
    uid = zlib.crc32(f"{personality}/{seed}".encode())
    if opts.firmware not in FIRMWARES:
        raise UsageError(f"firmware {opts.firmware!r} is not one of {', '.join(FIRMWARES)}")
    if opts.firmware == "sitl":
        from ada_ground.sitl.agent import SitlAgent

        return SitlAgent(params, personality=personality, plant=plant, seed=seed,
                         flash=open_flash(opts.flash), build=build, uid=uid)
    agent = SimAgent(params, personality=personality, plant=plant, seed=seed)
    return Responder(agent, flash=open_flash(opts.flash), build=build, uid=uid)


def _make_published(opts: SimOptions) -> AgentEndpoint:
    """The simulated ADA that runs the published sketch (its constants are compiled in:
    no plan, personality or parameter file)."""
    from ada_ground.ports.published import LineNoise, make_published

    if opts.build != PUBLISHED:
        raise UsageError(f"build: {opts.build!r} is not known (known: {', '.join(BUILDS)})")
    for name, value in (("plan", opts.plan), ("personality", opts.personality),
                        ("flash", opts.flash),
                        ("firmware", None if opts.firmware == "python" else opts.firmware)):
        if value:
            raise UsageError(f"{name}: not for build=published (the sketch's constants are "
                             "compiled in)")
    if not 0.0 <= opts.noise <= 0.5:
        raise UsageError(f"noise: {opts.noise!r} is not a probability in [0, 0.5]")
    if opts.join_bytes is not None and opts.join_bytes < 0:
        raise UsageError(f"join: {opts.join_bytes!r} is not a byte offset (>= 0)")
    if opts.press_s is not None and not opts.press_s >= 0:
        raise UsageError(f"press: {opts.press_s!r} is not a time in seconds (>= 0)")
    seed = 0 if opts.seed is None else opts.seed
    return make_published(seed=seed, press_at_s=opts.press_s,
                          noise=LineNoise(opts.join_bytes, opts.noise, seed))


_WARM: set[tuple[str, str]] = set()


def warm_up(personality: str, firmware: str = "python") -> None:
    """Step a throwaway agent once so the compiled kernels (and, for the SITL, its built
    library) are loaded before a link starts (the first loop of a process can take
    seconds; a real agent never stalls)."""
    if (personality, firmware) in _WARM:
        return
    if firmware == "sitl":
        from ada_ground.sitl.agent import SitlAgent

        SitlAgent(personality=personality).step()
    else:
        from ada_ground.sim.agent import SimAgent

        SimAgent(personality=personality).step()
    _WARM.add((personality, firmware))
