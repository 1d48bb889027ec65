"""The ground station's MAVLink session, sans-I/O (the h11 pattern).

Rules:
- ``receive_data(bytes)`` only buffers and parses; ``b""`` means the peer closed.
- ``next_event()`` returns the next :mod:`ada_ground.link.events` event or ``NEED_DATA``.
- Requests (``request_param_list()``, ``set_param()``, ``command()``, ...) queue frames;
  ``data_to_send()`` returns and clears them.
- ``tick(now_s)`` is the only way time enters: it queues a HEARTBEAT once per
  HEARTBEAT_PERIOD_S. ``now_s`` is any monotonic clock (wall clock in the station).
- Only frames from the agent (system 1, component 1) become events; the link
  statistics count every frame.
- Signing: ``setup_signing(key, timestamp_10us)`` (the caller reads the wall clock):
  from then on every frame is signed and only frames signed with ``key`` are accepted
  (pymavlink checks; the signing clock runs with ``tick``'s ``now_s``).
"""

from __future__ import annotations

import math
from collections import deque

from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.codec import Codec, LinkStats
from ada_ground.link.events import (
    NEED_DATA,
    CommandAcked,
    ConnectionClosed,
    Event,
    FrameReceived,
    HeartbeatReceived,
    IdentityReceived,
    LogDataReceived,
    LogEntryReceived,
    ParamReceived,
    StatusTextReceived,
    TelemetryReceived,
    _NeedData,
)
from firmware_protocol import mavlink as profile
from firmware_protocol import telemetry
from firmware_protocol.dive import DiveState
from firmware_protocol.errors import ProtocolError
from firmware_protocol.mavlink import Command, Identity


class Session:
    """Ground end of one link: identity, dive state, telemetry snapshot, statistics."""

    def __init__(self, *, sysid: int = profile.GROUND_SYSID,
                 compid: int = profile.GROUND_COMPID, record: bool = False) -> None:
        self.codec = Codec(sysid, compid)
        self.target = (profile.AGENT_SYSID, profile.AGENT_COMPID)
        self.record = record
        self._events: deque[Event] = deque()
        self._out = bytearray()
        self._next_heartbeat_s: float | None = None
        self.closed = False
        self.identity: Identity | None = None
        self.state: DiveState | None = None
        self.armed = False
        self.heartbeats = 0
        self.telemetry: dict[str, float] = {}
        self.retries = 0  # requests sent again by the ops (shown by `connect`)

    # --- bytes in / events out
    def receive_data(self, data: bytes) -> None:
        """Buffer and parse ``data``; ``b""`` closes the session."""
        if not data:
            if not self.closed:
                self.closed = True
                self._events.append(ConnectionClosed())
            return
        for msg in self.codec.feed(data):
            if self.record:
                self._events.append(FrameReceived(bytes(msg.get_msgbuf())))
            if (msg.get_srcSystem(), msg.get_srcComponent()) != self.target:
                continue
            try:
                ev = self._event_of(msg)
            except ProtocolError:  # e.g. an INT32 PARAM_VALUE of NaN: dropped like a
                self.codec.reject()  # corrupted frame, so the ops ask for it again
                continue
            if ev is not None:
                self._events.append(ev)

    def next_event(self) -> Event | _NeedData:
        """The next event, or NEED_DATA."""
        return self._events.popleft() if self._events else NEED_DATA

    def events(self) -> list[Event]:
        """All buffered events at once."""
        out = list(self._events)
        self._events.clear()
        return out

    def data_to_send(self) -> bytes:
        """Frames queued since the last call."""
        out = bytes(self._out)
        self._out.clear()
        return out

    def setup_signing(self, key: bytes, timestamp_10us: int) -> None:
        """Sign everything from now on with ``key`` and accept only frames signed with it.
        ``timestamp_10us``: 10 us units since 2015-01-01 (MAVLink's signing clock)."""
        self.codec.setup_signing(key, timestamp_10us=timestamp_10us)

    @property
    def signing(self) -> bool:
        """True when this session signs."""
        return self.codec.signing

    def tick(self, now_s: float) -> None:
        """Queue a HEARTBEAT when one is due (first call sends one at once)."""
        self.codec.tick_signing_clock(now_s)
        if self._next_heartbeat_s is None or now_s >= self._next_heartbeat_s:
            self.send(profile.ground_heartbeat())
            self._next_heartbeat_s = now_s + profile.HEARTBEAT_PERIOD_S

    @property
    def stats(self) -> LinkStats:
        """Link statistics of what this end received and sent."""
        return self.codec.stats()

    # --- requests
    def send(self, msg: mavlink.MAVLink_message) -> None:
        """Queue any message (framed now, so sequence numbers follow the send order)."""
        self._out += self.codec.pack(msg)

    def request_identity(self) -> None:
        """Ask for AUTOPILOT_VERSION."""
        self.command(Command.REQUEST_MESSAGE, float(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION))

    def request_param_list(self) -> None:
        """PARAM_REQUEST_LIST: the agent answers with every PARAM_VALUE."""
        self.send(mavlink.MAVLink_param_request_list_message(*self.target))

    def request_param(self, name: str | None = None, index: int = -1) -> None:
        """PARAM_REQUEST_READ by name (index -1) or by index."""
        pid = profile.param_id_bytes(name) if name is not None else b""
        self.send(mavlink.MAVLink_param_request_read_message(*self.target, pid, index))

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET after checking ``value`` against the table (ParamError otherwise)."""
        self.send(profile.param_set(name, value))

    def command(self, command: int, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0,
                p4: float = 0.0, p5: float = 0.0, p6: float = 0.0, p7: float = 0.0,
                confirmation: int = 0) -> None:
        """COMMAND_LONG to the agent; it answers with COMMAND_ACK."""
        self.send(mavlink.MAVLink_command_long_message(
            *self.target, int(command), confirmation, p1, p2, p3, p4, p5, p6, p7))

    def request_log_list(self) -> None:
        """LOG_REQUEST_LIST for every log."""
        self.send(mavlink.MAVLink_log_request_list_message(*self.target, 0, 0xFFFF))

    def request_log_data(self, log_id: int, ofs: int, count: int) -> None:
        """LOG_REQUEST_DATA: ``count`` bytes of ``log_id`` from ``ofs``."""
        self.send(mavlink.MAVLink_log_request_data_message(*self.target, log_id, ofs, count))

    def log_request_end(self) -> None:
        """LOG_REQUEST_END: stop any transfer (the agent resumes telemetry)."""
        self.send(mavlink.MAVLink_log_request_end_message(*self.target))

    def setup_agent_signing(self, key: bytes, timestamp_10us: int) -> None:
        """SETUP_SIGNING: install ``key`` on the agent (all zeros: remove it). Sent in
        the clear (signed with the current key if this session signs): wired links only."""
        self.send(mavlink.MAVLink_setup_signing_message(*self.target, list(key),
                                                        timestamp_10us))

    def log_erase(self) -> None:
        """LOG_ERASE (MAVLink gives no acknowledgement: list again to confirm)."""
        self.send(mavlink.MAVLink_log_erase_message(*self.target))

    # --- decoding
    def _event_of(self, msg: mavlink.MAVLink_message) -> Event | None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heartbeats += 1
            self.state = profile.dive_state_of(msg)
            self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            return HeartbeatReceived(msg.get_srcSystem(), msg.get_srcComponent(), msg.type,
                                     self.state, self.armed)
        if kind == "PARAM_VALUE":
            name, value = profile.decode_param_value(msg)
            return ParamReceived(name, value, msg.param_index, msg.param_count)
        if kind == "COMMAND_ACK":
            return CommandAcked(msg.command, msg.result)
        if kind == "LOG_ENTRY":
            return LogEntryReceived(msg.id, msg.num_logs, msg.last_log_num, msg.size,
                                    msg.time_utc)
        if kind == "LOG_DATA":
            n = max(0, min(msg.count, profile.LOG_DATA_LEN))
            return LogDataReceived(msg.id, msg.ofs, bytes(msg.data[:n]))
        if kind == "AUTOPILOT_VERSION":
            self.identity = profile.identity_of(msg)
            return IdentityReceived(self.identity)
        if kind == "STATUSTEXT":
            text = msg.text.decode("utf-8", "replace") if isinstance(msg.text, bytes) \
                else str(msg.text)
            return StatusTextReceived(msg.severity, text.rstrip("\0"))
        samples = telemetry.decode(msg)
        if samples:
            for s in samples:
                self.telemetry[s.key] = s.value
                if not math.isnan(s.t_s):
                    self.telemetry["t_s"] = s.t_s
            return TelemetryReceived(tuple(samples))
        return None
