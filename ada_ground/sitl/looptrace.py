"""Loop-cost traces: one session of the SITL firmware, recorded, to be played again into
any build of the firmware (``firmware/tools/replay.h``) and counted period by period.

The recording is a real session: the ground's own link core (``Session`` and its ops)
sets the parameters, arms, starts the dive, follows it to the surface, lists and
downloads both logs, against the SITL firmware in lockstep with the plant. Every call
into the firmware is written down with its arguments (bytes from the ground, the loop's
MS5803 counts, reads), the reads at the wire's rate (115200 baud 8N1: 288 bytes a
loop). The firmware is deterministic, so a build that plays the trace takes the same
path, byte for byte (the player checks the bytes' CRC-32 and the final state).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from ada_ground.control.hardware import DT_S
from ada_ground.link.events import Event
from ada_ground.link.logops import LogDownload, LogList, LogTransfer
from ada_ground.link.ops import CommandOp, Op, ParamWrite
from ada_ground.link.session import Session
from ada_ground.sitl.agent import SitlAgent
from ada_ground.sitl.errors import SitlError
from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import Command
from firmware_protocol.wire import BITS_PER_BYTE, DEFAULT_BAUD

TRACE_VERSION = 1  # firmware/tools/replay.h VERSION
#: What the ground reads from the firmware per 40 Hz loop: the wire's bytes in 25 ms.
WIRE_BYTES_PER_LOOP = int(DEFAULT_BAUD / BITS_PER_BYTE * DT_S)
_U16_MAX = 0xFFFF


@dataclass(frozen=True)
class Scenario:
    """What a recorded session does: the parameters set over the link before the dive."""

    name: str
    params: tuple[tuple[str, float], ...] = ()
    personality: str = "paper"
    seed: int = 0
    surface_wait_s: float = 200.0  # the longest the dive (homing, dive, surfacing) may take


@dataclass(frozen=True)
class Trace:
    """A recorded session: the bytes the player reads, and per period what happened."""

    scenario: Scenario
    data: bytes
    states: tuple[int, ...]  # DiveState after each period's loop
    transfer: tuple[bool, ...]  # a log download in flight during the period
    bytes_out: tuple[int, ...]  # bytes the firmware sent in the period
    pulses: tuple[int, ...]  # step pulses the loop gave
    osr: tuple[int, ...]  # the MS5803 oversampling of the loop's conversions
    loops: int
    crc_out: int  # CRC-32 of every byte the firmware sent


@dataclass
class _Recorder:
    """Sits where the SessionPair expects an agent; passes every call to the SitlAgent
    and writes it into the trace."""

    agent: SitlAgent
    out: bytearray = field(default_factory=bytearray)
    states: list[int] = field(default_factory=list)
    transfer_flags: list[bool] = field(default_factory=list)
    bytes_per_period: list[int] = field(default_factory=list)
    pulses: list[int] = field(default_factory=list)
    osr: list[int] = field(default_factory=list)
    transfer: bool = False  # set by the session while a download runs
    total_out: int = 0
    crc_out: int = 0
    _in_period: bool = False
    _period_bytes: int = 0

    @property
    def now_s(self) -> float:
        return self.agent.now_s

    def receive_data(self, data: bytes) -> None:
        for i in range(0, len(data), _U16_MAX):
            chunk = data[i:i + _U16_MAX]
            self.out += b"W" + struct.pack("<H", len(chunk)) + chunk
            self.agent.receive_data(chunk)

    def data_to_send(self, max_bytes: int | None = None) -> bytes:
        n = WIRE_BYTES_PER_LOOP if max_bytes is None else min(max_bytes, WIRE_BYTES_PER_LOOP)
        self.out += b"R" + struct.pack("<H", n)
        got = self.agent.data_to_send(n)
        self.total_out += len(got)
        self.crc_out = zlib.crc32(got, self.crc_out)
        self._period_bytes += len(got)
        return got

    def step(self) -> DiveState:
        self.end_period()
        state = self.agent.step()
        io = self.agent.io
        self.out += b"S" + struct.pack("<II", io.d1, io.d2)
        self._in_period = True
        return state

    def end_period(self) -> None:
        if not self._in_period:
            return
        self.out += b"E"
        self.states.append(int(self.agent.io.state))
        self.transfer_flags.append(self.transfer)
        self.bytes_per_period.append(self._period_bytes)
        io = self.agent.io
        self.pulses.append(abs(io.rack_pos - io.rack_pos_start))
        self.osr.append(int(io.osr))
        self._period_bytes = 0
        self._in_period = False


def _header(agent: SitlAgent) -> bytes:
    cfg = bytes(agent.config)
    return b"ADAT" + struct.pack("<II", TRACE_VERSION, len(cfg)) + cfg


@dataclass
class _Session:
    """The ground's link core and the recorded firmware, one 40 Hz loop at a time: the
    loop, then the ground's bytes up and one loop's wire bytes down."""

    ground: Session
    rec: _Recorder
    name: str

    def loop(self) -> list[Event]:
        self.rec.step()
        now = self.rec.now_s
        self.ground.tick(now)
        up = self.ground.data_to_send()
        if up:
            self.rec.receive_data(up)
        self.ground.receive_data(self.rec.data_to_send())
        return self.ground.events()

    def run(self, seconds: float, until: Callable[[], bool] = lambda: False) -> bool:
        for _ in range(round(seconds / DT_S)):
            if until():
                return True
            self.loop()
        return until()

    def op(self, op: Op, max_s: float = 30.0) -> Op:
        """Drive ``op`` to its end; SitlError if it fails (the trace would not be the
        session it claims)."""
        op.start(self.rec.now_s)
        for _ in range(round(max_s / DT_S)):
            for ev in self.loop():
                op.handle(ev)
            op.tick(self.rec.now_s)
            if op.finished:
                break
        if not op.done:
            raise SitlError(f"loop-cost scenario {self.name}: {op.error or 'no answer'}")
        return op


def record(scenario: Scenario) -> Trace:
    """Run ``scenario`` against the SITL firmware and return its trace."""
    agent = SitlAgent(personality=scenario.personality, seed=scenario.seed)
    rec = _Recorder(agent)
    rec.out += _header(agent)
    s = _Session(Session(), rec, scenario.name)
    s.run(1.0)  # boot, first heartbeats
    for name, value in scenario.params:
        s.op(ParamWrite(s.ground, name, value))
    s.op(CommandOp(s.ground, Command.ARM_DISARM, 1.0))
    s.op(CommandOp(s.ground, Command.START_DIVE))
    if not s.run(scenario.surface_wait_s, until=lambda: agent.state == DiveState.SURFACED):
        raise SitlError(f"loop-cost scenario {scenario.name}: no surfacing in "
                        f"{scenario.surface_wait_s:g} s")
    s.run(1.0)
    listing = s.op(LogList(s.ground))
    rec.transfer = True
    for info in listing.result():
        s.op(LogDownload(s.ground, LogTransfer(info.log_id, info.size_bytes)), max_s=120.0)
    rec.transfer = False
    s.run(1.0)
    rec.end_period()
    io = agent.io
    rec.out += b"Z" + struct.pack("<IIIi", io.loops, rec.total_out, rec.crc_out, io.state)
    return Trace(scenario, bytes(rec.out), tuple(rec.states), tuple(rec.transfer_flags),
                 tuple(rec.bytes_per_period), tuple(rec.pulses), tuple(rec.osr),
                 int(io.loops), rec.crc_out)


def scenario(name: str, params: Mapping[str, float] | None = None,
             personality: str = "paper") -> Scenario:
    """A Scenario with its parameters in a stable order."""
    return Scenario(name, tuple(sorted((params or {}).items())), personality)
