"""ADA's MAVLink 2 profile as data and pure helpers (SPEC.md, "MAVLink profile").

pymavlink's ``common`` dialect is the codec; this module only says which of its
messages, ids, commands and encodings ADA uses. No I/O, no clocks: every function
takes the values it needs and returns messages or plain values.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum

from pymavlink.dialects.v20 import common as mavlink

from firmware_protocol.dive import DiveState
from firmware_protocol.errors import DecodeError, ParamError
from firmware_protocol.params import BY_NAME, INDEX, INT32, PARAMS, ParamSpec, spec

# --- identities -----------------------------------------------------------------------
AGENT_SYSID = 1
AGENT_COMPID = mavlink.MAV_COMP_ID_AUTOPILOT1  # 1
GROUND_SYSID = 255
GROUND_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER  # 190, what QGroundControl uses
AGENT_MAV_TYPE = mavlink.MAV_TYPE_SUBMARINE  # 12
AGENT_AUTOPILOT = mavlink.MAV_AUTOPILOT_GENERIC  # 0
HEARTBEAT_PERIOD_S = 1.0
TELEMETRY_RATE_HZ = 10.0  # one telemetry set every 4th 40 Hz loop

SIGNING_EPOCH_UNIX_S = 1_420_070_400  # 2015-01-01T00:00:00Z, MAVLink's signing epoch


def signing_timestamp(unix_s: float) -> int:
    """MAVLink 2's signing clock at ``unix_s``: 10 us units since 2015-01-01."""
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * 100_000))


# --- firmware identity (AUTOPILOT_VERSION) ---------------------------------------------
FIRMWARE_VERSION = (0, 1, 0)
PRODUCT_ID = 0x0ADA
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)


class LogId(IntEnum):
    """Log ids in LOG_ENTRY / LOG_REQUEST_DATA (1-based as MAVLink expects)."""

    EEPROM = 1  # 2 Hz records, 2048-byte EEPROM image (v1 or v2)
    RAM = 2  # 40 Hz samples, RAM log image


LOG_DATA_LEN = 90  # bytes of data in one LOG_DATA
LOG_REQUEST_ALL = 0xFFFFFFFF  # LOG_REQUEST_DATA.count meaning "to the end"


class Command(IntEnum):
    """The MAV_CMDs ADA accepts in COMMAND_LONG (answered by COMMAND_ACK)."""

    ARM_DISARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM  # 400, param1 1 = arm, 0 = disarm
    START_DIVE = mavlink.MAV_CMD_MISSION_START  # 300
    ABORT = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH  # 20: surface now
    REBOOT = mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN  # 246, param1 = 1
    REQUEST_MESSAGE = mavlink.MAV_CMD_REQUEST_MESSAGE  # 512, param1 = message id
    REQUEST_CAPABILITIES = mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES  # 520


# --- heartbeat ------------------------------------------------------------------------
_ARMED_STATES = (DiveState.ARMED, DiveState.DIVING, DiveState.SURFACING)
_ACTIVE_STATES = (DiveState.DIVING, DiveState.SURFACING)


def agent_heartbeat(state: DiveState) -> mavlink.MAVLink_heartbeat_message:
    """The agent's HEARTBEAT: custom_mode = DiveState, SAFETY_ARMED while armed or diving."""
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if state in _ARMED_STATES:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    status = mavlink.MAV_STATE_ACTIVE if state in _ACTIVE_STATES else mavlink.MAV_STATE_STANDBY
    return mavlink.MAVLink_heartbeat_message(AGENT_MAV_TYPE, AGENT_AUTOPILOT, base,
                                             int(state), status, 3)


def ground_heartbeat() -> mavlink.MAVLink_heartbeat_message:
    """The ground station's HEARTBEAT, as a GCS sends it."""
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                             0, 0, mavlink.MAV_STATE_ACTIVE, 3)


def dive_state_of(hb: mavlink.MAVLink_heartbeat_message) -> DiveState | None:
    """DiveState from an agent HEARTBEAT's custom_mode, None if it is not one of ours."""
    try:
        return DiveState(hb.custom_mode)
    except ValueError:
        return None


# --- identity -------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Identity:
    """What AUTOPILOT_VERSION tells about the agent."""

    firmware_version: tuple[int, int, int]
    build: str  # flight_custom_version: 8 ASCII bytes, e.g. the personality
    capabilities: int
    product_id: int
    uid: int

    @property
    def mavlink2(self) -> bool:
        """True when the MAVLINK2 capability bit is set."""
        return bool(self.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2)

    @property
    def version_text(self) -> str:
        """``0.1.0 (paper)``."""
        return ".".join(str(v) for v in self.firmware_version) + f" ({self.build})"


def autopilot_version(build: str, uid: int) -> mavlink.MAVLink_autopilot_version_message:
    """AUTOPILOT_VERSION with the MAVLINK2 and PARAM_ENCODE_C_CAST capability bits."""
    major, minor, patch = FIRMWARE_VERSION
    sw = (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_DEV
    custom = list(build.encode("ascii", "replace")[:8].ljust(8, b"\0"))
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, sw, 0, 0, 0, custom, [0] * 8, [0] * 8, 0, PRODUCT_ID, uid & (2**64 - 1))


def identity_of(msg: mavlink.MAVLink_autopilot_version_message) -> Identity:
    """Decode AUTOPILOT_VERSION into an :class:`Identity`."""
    sw = msg.flight_sw_version
    raw = msg.flight_custom_version
    build = bytes(raw).rstrip(b"\0").decode("ascii", "replace") if raw else ""
    return Identity(((sw >> 24) & 0xFF, (sw >> 16) & 0xFF, (sw >> 8) & 0xFF), build,
                    msg.capabilities, msg.product_id, msg.uid)


# --- parameters -----------------------------------------------------------------------
# INT32 parameters use the C-cast encoding (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
# as ArduPilot): param_value is float(value). Every INT32 in the table is far below
# 2**24, so the cast is exact. PARAM_SET's param_type is not trusted: the table's type is.

def mav_param_type(p: ParamSpec) -> int:
    """MAV_PARAM_TYPE_INT32 or MAV_PARAM_TYPE_REAL32 for a table row."""
    return mavlink.MAV_PARAM_TYPE_INT32 if p.type == INT32 else mavlink.MAV_PARAM_TYPE_REAL32


def as_float32(value: float) -> float:
    """``value`` rounded to the nearest float32, the precision every param travels at."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


def shortest(value: float) -> str:
    """The shortest decimal text that reads back as the same float32 (``0.8``, not
    ``0.800000011920929``): how values are shown and written to parameter files."""
    target = as_float32(value)
    if target == int(target) and abs(target) < 2**24:
        return str(int(target))
    for digits in range(1, 10):
        text = f"{target:.{digits}g}"
        if as_float32(float(text)) == target:
            return text
    return repr(target)


def float32_equal(a: float, b: float) -> bool:
    """The echo check of MAVProxy/QGroundControl: equal once both are float32."""
    return as_float32(a) == as_float32(b)


def param_id_bytes(name: str) -> bytes:
    """PARAM id field: the name as ASCII (pymavlink pads it to 16 bytes)."""
    return name.encode("ascii")


def param_name_of(param_id: str | bytes) -> str:
    """The name from a decoded param_id (str or bytes, NUL padded)."""
    if isinstance(param_id, bytes):
        param_id = param_id.decode("ascii", "replace")
    return param_id.split("\0", 1)[0]


def param_value(name: str, value: float) -> mavlink.MAVLink_param_value_message:
    """PARAM_VALUE for one table entry; index and count from the table."""
    p = spec(name)
    return mavlink.MAVLink_param_value_message(param_id_bytes(name), float(value),
                                               mav_param_type(p), len(PARAMS), INDEX[name])


def decode_param_value(msg: mavlink.MAVLink_param_value_message) -> tuple[str, float]:
    """(name, value) from PARAM_VALUE, value as the table stores it (int for INT32)."""
    name = param_name_of(msg.param_id)
    value = float(msg.param_value)
    if msg.param_type == mavlink.MAV_PARAM_TYPE_INT32:
        if not math.isfinite(value):
            raise DecodeError("PARAM_VALUE payload", 0,
                              f"{name}: INT32 value {value!r} is not a whole number")
        value = float(round(value))
    return name, value


def param_set(name: str, value: float) -> mavlink.MAVLink_param_set_message:
    """PARAM_SET for one table entry (value checked against the table first)."""
    p = spec(name)
    v = p.check(value)
    return mavlink.MAVLink_param_set_message(AGENT_SYSID, AGENT_COMPID, param_id_bytes(name),
                                             float(v), mav_param_type(p))


def spec_name(name: str) -> str:
    """``name`` if the table has it, else :class:`ParamError` (unknown parameter)."""
    return spec(name).name


def param_of_index(index: int) -> ParamSpec:
    """Table row at ``index`` (PARAM_REQUEST_READ by index), ParamError if out of range."""
    if not 0 <= index < len(PARAMS):
        raise ParamError(f"#{index}", f"index out of range 0 .. {len(PARAMS) - 1}")
    return PARAMS[index]


def param_values_wire_bytes(values: Mapping[str, float]) -> int:
    """Bytes the PARAM_VALUE frames of ``values`` take on the wire (MAVLink 2, unsigned)."""
    mav = mavlink.MAVLink(None, AGENT_SYSID, AGENT_COMPID)
    return sum(len(param_value(n, v).pack(mav)) for n, v in values.items())


# --- what the agent says when it refuses (STATUSTEXT) and FTP ------------------------------
STATUSTEXT_LEN = 50  # MAVLink's STATUSTEXT.text: longer texts are cut by the receiver
FTP_OPCODE_NAK = 129  # MAVLink FTP (MAV_FTP_OPCODE_NAK)
FTP_ERR_UNKNOWN_COMMAND = 7  # MAV_FTP_ERR_UNKNOWNCOMMAND: this agent has no FTP server
_FTP_HEADER = struct.Struct("<HBBBBBxI")  # seq, session, opcode, size, req_opcode, burst, ofs


def _compact_range(p: ParamSpec) -> str:
    if p.choices is not None:
        *head, last = (str(c) for c in p.choices)
        return f"{','.join(head)} or {last}" if head else last
    unit = f" {p.unit}" if p.unit else ""
    return f"{p.min:g}..{p.max:g}{unit}"


def param_refused_text(name: str, value: float) -> str:
    """The STATUSTEXT for a PARAM_SET value the table refuses, allowed range first, at most
    STATUSTEXT_LEN characters (SPEC.md "Parameters"): ``CTRL_LAMBDA must be 0.05..5 1/s,
    not 99``; ``LOG_RATE must divide 40 Hz, not 3``; without ``, not V`` when it would not
    fit."""
    p = spec(name)
    in_range = math.isfinite(value) and p.min <= value <= p.max
    rule = "divide 40 Hz" if p.name == "LOG_RATE" and in_range else f"be {_compact_range(p)}"
    text = f"{p.name} must {rule}, not {value:.6g}"
    return text if len(text) <= STATUSTEXT_LEN else f"{p.name} must {rule}"[:STATUSTEXT_LEN]


def param_error_text(exc: Exception, value: float | None = None, about: str = "") -> str:
    """The STATUSTEXT for a refused parameter request: an unknown name is
    ``NAME: unknown parameter``, a value the table refuses :func:`param_refused_text`,
    anything else (the dive state's refusal) ``ABOUT: reason``."""
    if not isinstance(exc, ParamError):
        return f"{about}: {exc}"[:STATUSTEXT_LEN] if about else str(exc)[:STATUSTEXT_LEN]
    if exc.name not in BY_NAME and not exc.name.startswith("#"):
        return f"{exc.name}: unknown parameter"[:STATUSTEXT_LEN]
    if exc.name in BY_NAME and value is not None:
        return param_refused_text(exc.name, value)
    return str(exc)[:STATUSTEXT_LEN]


def ftp_nak(request: mavlink.MAVLink_file_transfer_protocol_message
            ) -> mavlink.MAVLink_file_transfer_protocol_message:
    """The agent's answer to any MAVLink FTP request: NAK, UnknownCommand, so a ground
    station that tries FTP first (MAVProxy's parameter download) gives up at once instead
    of waiting for its request to time out (SPEC.md "FTP")."""
    payload = bytes(request.payload)
    seq, session, opcode = (_FTP_HEADER.unpack_from(payload)[:3]
                            if len(payload) >= _FTP_HEADER.size else (0, 0, 0))
    header = _FTP_HEADER.pack((seq + 1) & 0xFFFF, session, FTP_OPCODE_NAK, 1, opcode, 0, 0)
    body = header + bytes([FTP_ERR_UNKNOWN_COMMAND])
    return mavlink.MAVLink_file_transfer_protocol_message(
        0, request.get_srcSystem(), request.get_srcComponent(), body.ljust(251, b"\0"))
