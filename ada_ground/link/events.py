"""Events the ground Session core hands out (frozen: compare whole with ``==`` in tests)."""

from __future__ import annotations

from dataclasses import dataclass

from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import Identity
from firmware_protocol.telemetry import Sample


class _NeedData:
    """Sentinel: no complete event buffered; feed more bytes."""

    _instance: _NeedData | None = None

    def __new__(cls) -> _NeedData:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "NEED_DATA"


NEED_DATA = _NeedData()


@dataclass(frozen=True, slots=True)
class Event:
    """Base of all session events."""


@dataclass(frozen=True, slots=True)
class HeartbeatReceived(Event):
    """A HEARTBEAT from the agent; ``state`` is None if custom_mode is not a DiveState."""

    sysid: int
    compid: int
    mav_type: int
    state: DiveState | None
    armed: bool


@dataclass(frozen=True, slots=True)
class IdentityReceived(Event):
    """AUTOPILOT_VERSION from the agent."""

    identity: Identity


@dataclass(frozen=True, slots=True)
class ParamReceived(Event):
    """PARAM_VALUE: value as the table stores it (whole numbers for INT32)."""

    name: str
    value: float
    index: int
    count: int


@dataclass(frozen=True, slots=True)
class CommandAcked(Event):
    """COMMAND_ACK: ``result`` is a MAV_RESULT."""

    command: int
    result: int


@dataclass(frozen=True, slots=True)
class LogEntryReceived(Event):
    """LOG_ENTRY: one log of ``num_logs`` (``num_logs == 0``: the agent holds none)."""

    log_id: int
    num_logs: int
    last_log_num: int
    size_bytes: int
    time_utc: int


@dataclass(frozen=True, slots=True)
class LogDataReceived(Event):
    """LOG_DATA: ``data`` at byte ``ofs`` of log ``log_id`` (empty past the end)."""

    log_id: int
    ofs: int
    data: bytes


@dataclass(frozen=True, slots=True)
class TelemetryReceived(Event):
    """Samples decoded from one telemetry message (firmware_protocol.telemetry)."""

    samples: tuple[Sample, ...]


@dataclass(frozen=True, slots=True)
class StatusTextReceived(Event):
    """STATUSTEXT: ``severity`` is a MAV_SEVERITY."""

    severity: int
    text: str


@dataclass(frozen=True, slots=True)
class FrameReceived(Event):
    """The raw bytes of a good frame (only when the session records)."""

    data: bytes


@dataclass(frozen=True, slots=True)
class ConnectionClosed(Event):
    """``receive_data(b"")``: the peer closed the stream."""
