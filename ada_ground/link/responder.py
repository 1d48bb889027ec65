"""The agent's side of the link, sans-I/O: a MAVLink responder around an agent.

The agent is anything with the :class:`FirmwareAgent` calls (the simulated
:class:`ada_ground.sim.agent.SimAgent`); the flash any :class:`ada_ground.link.flash.Flash`.
A Responder is an *agent endpoint*: the port adapters (:mod:`ada_ground.ports`) drive it
with ``receive_data``, ``data_to_send``, ``step`` and ``tick``.

Rules (SPEC.md "MAVLink profile" .. "Logs over MAVLink"):
- ``receive_data(bytes)`` parses and answers at once (answers are queued).
- ``step()`` runs one 40 Hz loop of the agent. ``tick(now_s)`` queues the 1 Hz
  HEARTBEAT and the telemetry sets (TELEMETRY_RATE_HZ, the latest loop's values) on the
  link's clock (wall time behind a port, simulated time in SessionPair), so a sped-up
  agent does not flood the wire. A change of dive state sends a HEARTBEAT at once.
- ``data_to_send(max_bytes)`` frames what is queued in priority order: replies
  (heartbeats, acks, PARAM_VALUE, LOG_ENTRY), then LOG_DATA of the transfer in
  progress, then telemetry. Telemetry is not queued up: while one set is still
  leaving, the sets that fall due are skipped (as firmware skips a stream when its
  UART buffer is full), and no telemetry is sent while a log transfer runs.
- What each dive state allows is :mod:`firmware_protocol.dive`'s table: a refused
  parameter write echoes the current value, a refused log request sends nothing, a
  refused command is TEMPORARILY_REJECTED, each with a STATUSTEXT saying why.
- Parameters live in the agent's flash (:class:`ada_ground.link.flash.AgentStore`),
  put back after a reboot and at start. FTP requests get a NAK (no FTP server).
- Signing (SPEC.md "Signing"): ``SETUP_SIGNING`` installs a key (unsigned only while
  none is set; then it must be signed with the current key; an all-zero key disables).
  Once keyed, pymavlink drops unsigned frames except ALLOWED_UNSIGNED and wrongly
  signed or replayed ones; the key, the signing clock and the last timestamp of every
  stream are kept in the flash after each accepted signed write and at a reboot.
"""

from __future__ import annotations

from collections import deque
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from ada_ground.errors import AdaGroundError
from ada_ground.link.agent import FirmwareAgent
from ada_ground.link.codec import Codec, LinkStats
from ada_ground.link.flash import AgentStore, Flash, SigningState
from ada_ground.link.logserver import LogServer, log_entries, present_logs
from firmware_protocol import mavlink as profile
from firmware_protocol import telemetry
from firmware_protocol.dive import Action, allowed, refusal
from firmware_protocol.errors import ProtocolError
from firmware_protocol.mavlink import Command
from firmware_protocol.params import PARAMS

ALLOWED_UNSIGNED = frozenset({  # SPEC.md "Signing": heartbeats and reads
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_LOG_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_LOG_REQUEST_DATA,
    mavlink.MAVLINK_MSG_ID_LOG_REQUEST_END,
    mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL,  # answered only with a NAK
})
AGENT_LINK_ID = 0
_TELEMETRY_PERIOD_S = 1.0 / profile.TELEMETRY_RATE_HZ


class RefusedError(AdaGroundError):
    """A request the agent's dive state does not allow (its text is the STATUSTEXT)."""


class Responder:
    """MAVLink responder of one simulated agent (the firmware's link task)."""

    def __init__(self, agent: FirmwareAgent, *, flash: Flash | None = None,
                 build: str = "sim", uid: int = 0) -> None:
        self.agent = agent
        self.store = AgentStore(flash)
        self.build = build
        self.uid = uid
        self.codec = Codec(profile.AGENT_SYSID, profile.AGENT_COMPID)
        self.loops = 0
        self.last_telemetry: Any = None
        self._replies: deque[mavlink.MAVLink_message] = deque()
        self.logserver = LogServer()
        self._telemetry: list[mavlink.MAVLink_message] = []
        self._held = b""
        self._next_heartbeat_s: float | None = None
        self._next_telemetry_s = 0.0
        self._last_state = self.agent.state
        self._restore_params()
        self._restore_signing()
        self._replies.append(profile.agent_heartbeat(self.agent.state))

    # --- the agent endpoint
    @property
    def dt_s(self) -> float:
        """One loop of the agent."""
        return self.agent.dt_s

    @property
    def personality(self) -> str:
        return self.agent.personality

    @property
    def params(self) -> dict[str, float]:
        """The parameters the agent holds now."""
        return self.agent.params

    def logs(self) -> dict[int, bytes]:
        """The agent's log images by log id, as it holds them."""
        return self.agent.logs()

    @property
    def now_s(self) -> float:
        """Agent time since the responder started: loops x 25 ms."""
        return self.loops * self.agent.dt_s

    def step(self) -> Any:
        """One 40 Hz loop; queues HEARTBEAT and telemetry when due. Returns Telemetry."""
        t = self.agent.step()
        self.loops += 1
        self.last_telemetry = t
        for text in self.agent.take_notices():  # safety notices (SPEC.md "Safety")
            self._status(text, mavlink.MAV_SEVERITY_CRITICAL)
        if self.agent.state != self._last_state:  # a state change is told at once
            self._last_state = self.agent.state
            self._replies.append(profile.agent_heartbeat(self._last_state))
        return t

    def tick(self, now_s: float) -> None:
        """Queue a HEARTBEAT when one is due on the link's clock (wall time behind a
        paced port, simulated time in SessionPair), so a sped-up agent does not flood
        the wire with heartbeats."""
        if self._next_heartbeat_s is None:
            self._next_heartbeat_s = now_s + profile.HEARTBEAT_PERIOD_S
        elif now_s >= self._next_heartbeat_s:
            self._replies.append(profile.agent_heartbeat(self.agent.state))
            self._next_heartbeat_s = max(self._next_heartbeat_s + profile.HEARTBEAT_PERIOD_S,
                                         now_s)
        self.codec.tick_signing_clock(now_s)
        if now_s >= self._next_telemetry_s and self.last_telemetry is not None:
            self._next_telemetry_s = max(self._next_telemetry_s + _TELEMETRY_PERIOD_S, now_s)
            if not self.transferring and not self._telemetry:  # a set still leaving is
                self._telemetry = telemetry.encode(self.last_telemetry)  # not replaced

    @property
    def transferring(self) -> bool:
        """True while LOG_DATA is being sent."""
        return self.logserver.busy

    @property
    def stats(self) -> LinkStats:
        """What the agent received."""
        return self.codec.stats()

    # --- bytes in
    def receive_data(self, data: bytes) -> None:
        """Parse ``data`` and queue the answers."""
        for msg in self.codec.feed(data):
            if msg.get_srcSystem() == profile.AGENT_SYSID:
                continue  # our own echo on a shared wire
            handler = getattr(self, "_on_" + msg.get_type().lower(), None)
            if handler is not None:
                handler(msg)
            if msg.get_signed() and msg.get_msgId() not in ALLOWED_UNSIGNED:
                self._save_signing()  # a replay of this write is refused after a reboot

    # --- bytes out
    def data_to_send(self, max_bytes: int | None = None) -> bytes:
        """Framed bytes, at most ``max_bytes`` (None: everything queued)."""
        if max_bytes is not None and len(self._held) > max_bytes:
            return b""
        out = bytearray(self._held)
        self._held = b""
        while max_bytes is None or len(out) < max_bytes:
            msg = self._next_message()
            if msg is None:
                break
            frame = self.codec.pack(msg)
            if max_bytes is not None and len(out) + len(frame) > max_bytes:
                self._held = frame
                break
            out += frame
        return bytes(out)

    def _next_message(self) -> mavlink.MAVLink_message | None:
        if self._replies:
            return self._replies.popleft()
        frame = self.logserver.next_frame()
        if frame is not None:
            return frame
        if self._telemetry:
            return self._telemetry.pop(0)
        return None

    # --- helpers
    def _status(self, text: str, severity: int = mavlink.MAV_SEVERITY_WARNING) -> None:
        self._replies.append(mavlink.MAVLink_statustext_message(
            severity, text.encode("ascii", "replace")[:profile.STATUSTEXT_LEN]))

    def _require(self, action: Action) -> None:
        """RefusedError when the agent's state does not allow ``action``."""
        if not allowed(action, self.agent.state):
            raise RefusedError(refusal(action, self.agent.state))

    def _restore_params(self) -> None:
        for name, v in self.store.load().items():
            if self.agent.params.get(name) != v:
                try:
                    self.agent.set_param(name, v)
                except (ProtocolError, AdaGroundError):
                    continue

    def _restore_signing(self) -> None:
        st = self.store.load_signing()
        if st is None:
            self.codec.clear_signing()
            return
        self.codec.setup_signing(st.key, link_id=AGENT_LINK_ID, timestamp_10us=st.timestamp_10us,
                                 allow_unsigned=ALLOWED_UNSIGNED.__contains__,
                                 streams=st.streams)

    def _save_signing(self) -> None:
        key = self.codec.mav.signing.secret_key
        if key is not None:
            self.store.save_signing(SigningState(bytes(key), self.codec.signing_timestamp,
                                                 self.codec.signing_streams()))

    @property
    def signing(self) -> bool:
        """True once a key is installed."""
        return self.codec.signing

    def _for_us(self, msg: mavlink.MAVLink_message) -> bool:
        return msg.target_system in (0, profile.AGENT_SYSID) and \
            msg.target_component in (0, profile.AGENT_COMPID)

    # --- parameters
    def _on_param_request_list(self, msg: mavlink.MAVLink_message) -> None:
        if self._for_us(msg):
            values = self.agent.params
            self._replies.extend(profile.param_value(p.name, values[p.name]) for p in PARAMS)

    def _on_param_request_read(self, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        try:
            name = (profile.param_of_index(msg.param_index).name if msg.param_index >= 0
                    else profile.spec_name(profile.param_name_of(msg.param_id)))
        except ProtocolError as exc:
            self._status(profile.param_error_text(exc))
            return
        self._replies.append(profile.param_value(name, self.agent.params[name]))

    def _on_param_set(self, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        try:
            name = profile.spec_name(profile.param_name_of(msg.param_id))
        except ProtocolError as exc:
            self._status(profile.param_error_text(exc))
            return
        try:
            self._require(Action.PARAM_WRITE)
            self.agent.set_param(name, float(msg.param_value))
            self.store.save(dict(self.agent.params))
        except (ProtocolError, AdaGroundError) as exc:  # a table refusal: the range first
            self._status(profile.param_error_text(exc, float(msg.param_value), name))
        self._replies.append(profile.param_value(name, self.agent.params[name]))

    def _on_file_transfer_protocol(self, msg: mavlink.MAVLink_message) -> None:
        """No FTP here: a NAK, so the ground gives up at once (SPEC.md "FTP")."""
        if self._for_us(msg):
            self._replies.append(profile.ftp_nak(msg))

    # --- commands
    def _on_command_long(self, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        cmd = msg.command
        result = mavlink.MAV_RESULT_ACCEPTED
        after = None
        try:
            if cmd == Command.ARM_DISARM:
                (self.agent.arm if msg.param1 >= 0.5 else self.agent.disarm)()
            elif cmd == Command.START_DIVE:
                self.agent.start_dive()
            elif cmd == Command.ABORT:
                self.agent.abort()
            elif cmd == Command.REBOOT:
                if int(msg.param1) != 1:
                    result = mavlink.MAV_RESULT_UNSUPPORTED
                else:
                    self._require(Action.REBOOT)
                    after = self._reboot
            elif cmd == Command.REQUEST_MESSAGE:
                after = self._request_message(int(msg.param1))
                if after is None:
                    result = mavlink.MAV_RESULT_UNSUPPORTED
            elif cmd == Command.REQUEST_CAPABILITIES:
                after = self._send_version
            else:
                result = mavlink.MAV_RESULT_UNSUPPORTED
        except (ProtocolError, AdaGroundError) as exc:
            result = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
            self._status(str(exc))
        self._replies.append(mavlink.MAVLink_command_ack_message(
            cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        if after is not None:
            after()

    def _request_message(self, msg_id: int) -> Any:
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return self._send_version
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return lambda: self._replies.append(profile.agent_heartbeat(self.agent.state))
        return None

    def _send_version(self) -> None:
        self._replies.append(profile.autopilot_version(self.build, self.uid))

    def _reboot(self) -> None:
        self._save_signing()
        self.agent.reboot()
        self.logserver.clear()
        self._restore_params()
        self._restore_signing()
        self._replies.append(profile.agent_heartbeat(self.agent.state))

    # --- signing
    def _on_setup_signing(self, msg: mavlink.MAVLink_message) -> None:
        """Install, replace (signed with the current key) or, with an all-zero key,
        remove the key; refused while armed or diving."""
        if not self._for_us(msg):
            return
        if not allowed(Action.SIGNING_SETUP, self.agent.state):
            self._status(refusal(Action.SIGNING_SETUP, self.agent.state))
            return
        key = bytes(msg.secret_key)
        if key == bytes(32):
            self.codec.clear_signing()
            self.store.save_signing(None)
            self._status("signing disabled", mavlink.MAV_SEVERITY_INFO)
            return
        ts = max(int(msg.initial_timestamp), self.codec.signing_timestamp)
        self.codec.setup_signing(key, link_id=AGENT_LINK_ID, timestamp_10us=ts,
                                 allow_unsigned=ALLOWED_UNSIGNED.__contains__)
        self._save_signing()
        self._status("signing key installed", mavlink.MAV_SEVERITY_INFO)

    # --- logs
    def _logs(self) -> dict[int, bytes]:
        return present_logs(self.agent.logs())

    def _on_log_request_list(self, msg: mavlink.MAVLink_message) -> None:
        if self._for_us(msg):
            self._replies.extend(log_entries(self._logs(), msg.start, msg.end))

    def _on_log_request_data(self, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        if not allowed(Action.LOG_READ, self.agent.state):
            self._status(refusal(Action.LOG_READ, self.agent.state))
            return
        image = self._logs().get(msg.id)
        if not image:
            self._status(f"no log {msg.id}")
            return
        if self.logserver.request(msg.id, image, msg.ofs, msg.count):
            self._telemetry = []

    def _on_log_request_end(self, msg: mavlink.MAVLink_message) -> None:
        if self._for_us(msg):
            self.logserver.clear()

    def _on_log_erase(self, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        if not allowed(Action.LOG_ERASE, self.agent.state):
            self._status(refusal(Action.LOG_ERASE, self.agent.state))
            return
        self.logserver.clear()
        self.agent.erase_logs()
        self._status("logs erased", mavlink.MAV_SEVERITY_INFO)
