"""The MAVLink profile: golden frames written from the MAVLink 2 spec, encodings, telemetry.

The expected frames are built here from the spec (field order by size, trailing zero
bytes of the payload trimmed, CRC-16/MCRF4XX "X.25" over header-after-STX + payload +
CRC_EXTRA), not by pymavlink or our code; the first one is a literal byte vector.
"""

from __future__ import annotations

import math
import struct
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.codec import Codec
from firmware_protocol import mavlink as profile
from firmware_protocol import telemetry
from firmware_protocol.dive import DiveState
from firmware_protocol.params import PARAMS

# CRC_EXTRA from the message definitions (mavlink/message_definitions/v1.0/common.xml)
CRC_EXTRA = {"HEARTBEAT": 50, "PARAM_VALUE": 220, "COMMAND_LONG": 152, "LOG_DATA": 134}
MSG_ID = {"HEARTBEAT": 0, "PARAM_VALUE": 22, "COMMAND_LONG": 76, "LOG_DATA": 120}


def x25(data: bytes) -> int:
    """crc_accumulate() of the MAVLink spec, seed 0xFFFF."""
    crc = 0xFFFF
    for b in data:
        t = (b ^ (crc & 0xFF)) & 0xFF
        t = (t ^ (t << 4)) & 0xFF
        crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return crc


def frame(name: str, payload: bytes, seq: int, sysid: int, compid: int) -> bytes:
    """A MAVLink 2 frame as the spec lays it out (unsigned)."""
    payload = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 trims trailing zeros
    msgid = MSG_ID[name]
    header = bytes([0xFD, len(payload), 0, 0, seq, sysid, compid,
                    msgid & 0xFF, (msgid >> 8) & 0xFF, msgid >> 16])
    crc = x25(header[1:] + payload + bytes([CRC_EXTRA[name]]))
    return header + payload + struct.pack("<H", crc)


# HEARTBEAT of an idle ADA, seq 0: custom_mode 0 (IDLE), type 12 (SUBMARINE),
# autopilot 0 (GENERIC), base_mode 1 (CUSTOM_MODE_ENABLED), status 3 (STANDBY), version 3
HEARTBEAT_IDLE = bytes.fromhex("fd 09 00 00 00 01 01 00 00 00 00 00 00 00 0c 00 01 03 03 9a 63")


def feed_all(codec: Codec, data: bytes, chunk: int) -> list[mavlink.MAVLink_message]:
    out = []
    for i in range(0, len(data), chunk):
        out += codec.feed(data[i:i + chunk])
    return out


def test_golden_vector_matches_the_spec_layout():
    payload = struct.pack("<IBBBBB", 0, 12, 0, 1, 3, 3)
    assert frame("HEARTBEAT", payload, 0, 1, 1) == HEARTBEAT_IDLE


def test_agent_heartbeat_packs_to_the_golden_bytes():
    codec = Codec(profile.AGENT_SYSID, profile.AGENT_COMPID)
    assert codec.pack(profile.agent_heartbeat(DiveState.IDLE)) == HEARTBEAT_IDLE


def golden_frames() -> list[tuple[str, mavlink.MAVLink_message, bytes, tuple[int, int]]]:
    """(label, message, expected frame, (sysid, compid)); each at seq 0."""
    pv = struct.pack("<fHH16sB", 0.8, len(PARAMS), 1, b"CTRL_LAMBDA", 9)
    armed = struct.pack("<IBBBBB", 2, 12, 0, 1 | 128, 4, 3)
    cmd = struct.pack("<7fHBBB", 0, 0, 0, 0, 0, 0, 0, 300, 1, 1, 0)
    data = bytes(range(40)) + bytes(50)  # trailing zeros are trimmed on the wire
    ld = struct.pack("<IHB90s", 180, 1, 40, data)
    return [
        ("heartbeat diving", profile.agent_heartbeat(DiveState.DIVING),
         frame("HEARTBEAT", armed, 0, 1, 1), (1, 1)),
        ("param_value", profile.param_value("CTRL_LAMBDA", 0.8),
         frame("PARAM_VALUE", pv, 0, 1, 1), (1, 1)),
        ("command_long start", mavlink.MAVLink_command_long_message(
            1, 1, profile.Command.START_DIVE, 0, 0, 0, 0, 0, 0, 0, 0),
         frame("COMMAND_LONG", cmd, 0, 255, 190), (255, 190)),
        ("log_data", mavlink.MAVLink_log_data_message(1, 180, 40, list(data)),
         frame("LOG_DATA", ld, 0, 1, 1), (1, 1)),
    ]


@pytest.mark.parametrize("label,msg,expected,ids", golden_frames(),
                         ids=[g[0] for g in golden_frames()])
def test_golden_frames_pack_and_parse(label, msg, expected, ids):
    assert Codec(*ids).pack(msg) == expected
    for chunk in (1, 3, len(expected)):
        rx = Codec(9, 9)
        got = feed_all(rx, expected, chunk)
        assert len(got) == 1, chunk
        assert got[0].get_type() == msg.get_type()
        assert bytes(got[0].get_msgbuf()) == expected
        assert rx.stats().crc_errors == 0


def test_crc_error_is_counted_and_next_frame_survives():
    good = HEARTBEAT_IDLE
    bad = bytearray(good)
    bad[12] ^= 0x40  # a payload bit
    rx = Codec(255, 190)
    for chunk in (1, 5, 100):
        rx = Codec(255, 190)
        msgs = feed_all(rx, bytes(bad) + good, chunk)
        assert [m.get_type() for m in msgs] == ["HEARTBEAT"]
        assert rx.stats().crc_errors == 1
        assert rx.stats().frames_received == 1


def test_sequence_gaps_and_junk_are_counted():
    tx = Codec(1, 1)
    frames = [tx.pack(profile.agent_heartbeat(DiveState.IDLE)) for _ in range(6)]
    rx = Codec(255, 190)
    junk = b"0.123456, -1.234567\r\ndummy\r\n"
    msgs = rx.feed(junk + frames[0] + frames[1] + frames[4] + frames[5])
    assert len(msgs) == 4
    s = rx.stats()
    assert (s.seq_gaps, s.frames_lost, s.junk_bytes) == (1, 2, len(junk))
    assert bytes(rx.junk_sample) == junk


def test_int32_params_use_c_cast_and_the_capability_bit_says_so():
    msg = profile.param_value("SENS_OSR", 4096)
    assert msg.param_type == mavlink.MAV_PARAM_TYPE_INT32
    assert msg.param_value == 4096.0  # C-cast, not the int's bytes
    assert profile.CAPABILITIES & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert not profile.CAPABILITIES & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    name, value = profile.decode_param_value(msg)
    assert (name, value) == ("SENS_OSR", 4096.0)


def test_every_int32_default_and_bound_is_exact_in_float32():
    for p in PARAMS:
        for v in (p.default, p.min, p.max):
            assert profile.as_float32(v) == v or p.type != "INT32"


@pytest.mark.parametrize("value,text", [(0.8, "0.8"), (0.37577, "0.37577"), (4096, "4096"),
                                        (0.03, "0.03"), (1e-3, "0.001")])
def test_shortest_text_round_trips_float32(value, text):
    assert profile.shortest(profile.as_float32(value)) == text
    assert profile.float32_equal(float(text), value)


def test_identity_round_trip_has_mavlink2():
    codec = Codec(1, 1)
    data = codec.pack(profile.autopilot_version("paper", 42))
    (msg,) = Codec(255, 190).feed(data)
    ident = profile.identity_of(msg)
    assert ident.mavlink2 and ident.build == "paper" and ident.uid == 42
    assert ident.firmware_version == profile.FIRMWARE_VERSION
    assert ident.product_id == profile.PRODUCT_ID


def test_telemetry_encoding_follows_ardusub_signs():
    t = SimpleNamespace(t_s=12.5, z_m=0.3, zdot_m_s=0.05, zddot_m_s2=-0.01, z_d_m=0.25,
                        sigma_m_s2=0.2, d_hat_n_s=-0.004, alpha_cmd_deg=-12.0,
                        gamma_deg=-11.5, pressure_pa=104_270.0, temperature_c=17.25)
    msgs = telemetry.encode(t)
    kinds = [m.get_type() for m in msgs]
    assert kinds[:3] == ["GLOBAL_POSITION_INT", "VFR_HUD", "SCALED_PRESSURE2"]
    gpi, hud, sp2 = msgs[:3]
    assert hud.alt == pytest.approx(-0.3) and hud.climb == pytest.approx(-0.05)
    assert gpi.relative_alt == -300 and gpi.vz == 5 and gpi.time_boot_ms == 12500
    assert sp2.press_abs == pytest.approx(1042.70) and sp2.temperature == 1725
    tx, rx = Codec(1, 1), Codec(255, 190)
    got: dict[str, float] = {}
    for m in rx.feed(b"".join(tx.pack(m) for m in msgs)):
        for s in telemetry.decode(m):
            got[s.key] = s.value
    for key in telemetry.SNAPSHOT_KEYS:
        if key == "state":
            continue
        assert math.isclose(got[key], getattr(t, key), rel_tol=1e-6, abs_tol=1e-6), key
    assert all(len(n) <= 10 for n in telemetry.NAMED_VALUES)


def test_dive_state_rides_in_custom_mode():
    for state in DiveState:
        hb = profile.agent_heartbeat(state)
        assert profile.dive_state_of(hb) is state
        armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        assert armed == (state in (DiveState.ARMED, DiveState.DIVING, DiveState.SURFACING))


def params_markdown() -> str:
    """The SPEC.md parameter table, generated from firmware_protocol.params."""
    from firmware_protocol.params import INDEX, allowed

    rows = ["| # | name | type | default | allowed | source | meaning |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    rows += [f"| {INDEX[p.name]} | `{p.name}` | {p.type} | {profile.shortest(p.default)} | "
             f"{allowed(p)} | {p.source} | {p.doc} |" for p in PARAMS]
    return "\n".join(rows)


def test_spec_parameter_table_matches_params_py():
    from pathlib import Path

    spec = (Path(__file__).parents[1] / "firmware_protocol" / "SPEC.md").read_text()
    section = spec.split("## Parameters", 1)[1].split("\n## ", 1)[0]
    assert params_markdown() in section, \
        "SPEC.md's parameter table is stale; replace it with:\n" + params_markdown()


def dive_table_markdown() -> str:
    """SPEC.md's dive-state table, generated from firmware_protocol.dive."""
    from firmware_protocol.dive import ALLOWED

    states = list(DiveState)
    rows = ["| action | " + " | ".join(s.name.lower() for s in states) + " |",
            "| --- |" + " --- |" * len(states)]
    rows += [f"| {a.value} | " + " | ".join("yes" if s in ok else "—" for s in states) + " |"
             for a, ok in ALLOWED.items()]
    return "\n".join(rows)


def test_spec_dive_state_table_matches_dive_py():
    from pathlib import Path

    spec = (Path(__file__).parents[1] / "firmware_protocol" / "SPEC.md").read_text()
    section = spec.split("## Commands", 1)[1].split("\n## ", 1)[0]
    assert dive_table_markdown() in section, \
        "SPEC.md's dive-state table is stale; replace it with:\n" + dive_table_markdown()


def test_signing_is_pymavlinks_and_an_unsigned_frame_is_refused_once_keyed():
    key = bytes(range(32))
    tx, rx = Codec(255, 190), Codec(1, 1)
    tx.setup_signing(key, timestamp_10us=1_000_000)
    rx.setup_signing(key, sign_outgoing=False, allow_unsigned=lambda msg_id: msg_id == 0)
    signed = tx.pack(profile.param_set("CTRL_LAMBDA", 1.0))
    assert signed[2] & 0x01 and len(signed) == signed[1] + 12 + 13  # incompat flag + block
    (msg,) = rx.feed(signed)
    assert msg.get_type() == "PARAM_SET"
    assert rx.feed(signed) == [] and rx.stats().bad_signatures == 1  # a replay
    unsigned = Codec(255, 190)
    assert rx.feed(unsigned.pack(profile.param_set("CTRL_LAMBDA", 2.0))) == []
    assert [m.get_type() for m in rx.feed(unsigned.pack(profile.ground_heartbeat()))] \
        == ["HEARTBEAT"]
