"""The published sketch on a simulated ADA: the simulator's own dive, printed as the sketch does.

What the published firmware does on its serial port (shared/firmware-facts.md, "What it
stores and prints"; SPEC.md "Serial text dump"): nothing until it is pressed under water
(P >= 1050 mbar), has homed its motor and waited 1 s; ``dummy`` in each 25 ms loop of the
dive; ``up, up, up you go`` at each motor step of the surfacing; then its 40 Hz RAM log
as text blocks, forever. It speaks no MAVLink and reads nothing.

The dive is the simulator's (a :class:`~ada_ground.sim.agent.SimAgent` with the
published build's constants and the ada-affl-2017 arithmetic, held at ``press_depth_m``
until it starts by pressure, as the sketch does); the RAM log is what that agent logged,
the doubles the dump prints. Nothing here is paced: output accumulates per loop and the
dump is rendered as it is read, so the port in front sets the pace.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum

import numpy as np

from ada_ground.control.hardware import STEP_DEG
from ada_ground.sim import firmware as F
from ada_ground.sim.agent import SimAgent
from firmware_protocol import textdump
from firmware_protocol.builds import PUBLISHED_BUILD, PUBLISHED_PERSONALITY
from firmware_protocol.dive import DiveState

# held here the pressure is 1013.25 mbar + 39 mbar, above the sketch's 1050 mbar start
PRESS_DEPTH_M = 0.40


class Phase(StrEnum):
    """What the sketch is doing, as its serial output shows it."""

    WAITING = "waiting"  # not pressed yet, or homing and the 1 s wait: silent
    DIVING = "diving"  # 'dummy' every loop
    SURFACING = "surfacing"  # 'up, up, up you go' every motor step
    DUMPING = "dumping"  # the RAM log, block after block, forever


class PublishedSketch:
    """One simulated ADA running the published sketch; see the module docstring."""

    personality = PUBLISHED_PERSONALITY

    def __init__(self, *, seed: int = 0, plant: Mapping[str, float] | None = None,
                 press_depth_m: float = PRESS_DEPTH_M, press_at_s: float | None = 0.0) -> None:
        """``press_at_s``: agent time at which the experimenter presses it under water
        (None: only when :meth:`press` is called)."""
        self.agent = SimAgent(PUBLISHED_BUILD, personality=PUBLISHED_PERSONALITY,
                              plant={**dict(plant or {}), "z0_m": press_depth_m}, seed=seed)
        self.dt_s = self.agent.dt_s
        self.press_at_s = press_at_s
        self.pressed = False
        self.loops = 0
        self._out = bytearray()  # printed, not read yet (before the dump)
        self._gamma_deg = 0.0
        self._ram: tuple[np.ndarray, np.ndarray] | None = None
        self._block = b""
        self.dump_bytes_read = 0  # bytes of the dump handed out so far

    # --- what it is doing
    @property
    def now_s(self) -> float:
        """Time since power-up: loops x 25 ms."""
        return self.loops * self.dt_s

    @property
    def phase(self) -> Phase:
        if self._ram is not None:
            return Phase.DUMPING
        st = self.agent.state
        if st == DiveState.DIVING:
            return Phase.DIVING
        if st in (DiveState.SURFACING, DiveState.SURFACED):
            return Phase.SURFACING
        return Phase.WAITING

    @property
    def params(self) -> dict[str, float]:
        """The compiled constants (the full snapshot the simulated agent runs)."""
        return self.agent.params

    def ram(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(z_m, gamma_deg) as the sketch holds them in RAM after the dive (doubles), or
        None before the dive has ended."""
        if self._ram is None:
            return None
        return self._ram[0].copy(), self._ram[1].copy()

    @property
    def block(self) -> bytes:
        """One dump block as printed (empty before the dump)."""
        return self._block

    # --- the loop
    def press(self) -> None:
        """The experimenter presses it under water: it homes, waits 1 s, then dives
        once its pressure reading is at least 1050 mbar (DIVE_START_P)."""
        if not self.pressed:
            self.pressed = True
            self.agent.arm()

    def step(self) -> None:
        """One 25 ms loop of the sketch."""
        self.loops += 1
        if not self.pressed:
            if self.press_at_s is None or self.now_s < self.press_at_s:
                return
            self.press()
        if self._ram is not None:
            return  # dumping: the loop only prints, which the reader paces
        before = self.agent.state
        tel = self.agent.step()
        if DiveState.DIVING in (before, tel.state):
            self._out += textdump.DUMMY_LINE.encode()
        elif before == DiveState.SURFACING:
            steps = round(abs(tel.gamma_deg - self._gamma_deg) / STEP_DEG)
            self._out += textdump.UP_LINE.encode() * steps
        self._gamma_deg = tel.gamma_deg
        if tel.state == DiveState.SURFACED:
            rec = self.agent.last_dive_records()
            self._ram = (rec[:, F.R_ZM].copy(), rec[:, F.R_GAMMA].copy())
            self._block = textdump.encode(*self._ram)

    def skip_dump_to(self, offset: int) -> None:
        """Drop what was printed before the dump and move on to dump byte ``offset``
        (the host joins late; the blocks repeat, so nothing has to be rendered)."""
        self._out.clear()
        self.dump_bytes_read = max(self.dump_bytes_read, int(offset))

    def read(self, max_bytes: int | None = None) -> tuple[bytes, int | None]:
        """Printed bytes not read yet, at most ``max_bytes`` (None: what the loops printed
        and, while dumping, the rest of the current block). Returns (bytes, offset of
        the first byte in the dump, or None for bytes printed before the dump); one read
        never spans both."""
        if self._out:
            n = len(self._out) if max_bytes is None else max_bytes
            data = bytes(self._out[:n])
            del self._out[:n]
            return data, None
        if not self._block:
            return b"", None
        offset = self.dump_bytes_read
        at = offset % len(self._block)
        n = len(self._block) - at if max_bytes is None else max_bytes
        out = bytearray()
        while len(out) < n:
            piece = self._block[at:at + n - len(out)]
            out += piece
            at = 0
        self.dump_bytes_read += len(out)
        return bytes(out), offset
