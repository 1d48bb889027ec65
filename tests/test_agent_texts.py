"""What the agent says to a third-party ground station (issue 14, item 11): a refused
value's STATUSTEXT keeps its allowed range within MAVLink's 50 characters, and an FTP
request is answered with a NAK at once. Raw pymavlink frames into a real Responder."""

from __future__ import annotations

import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.responder import Responder
from ada_ground.sim.agent import SimAgent
from firmware_protocol.mavlink import STATUSTEXT_LEN, param_refused_text
from firmware_protocol.params import PARAMS


class Peer:
    """A MAVProxy-like peer (system 255, component 0) speaking to a Responder."""

    def __init__(self) -> None:
        self.agent = Responder(SimAgent(seed=1), build="paper", uid=7)
        self.mav = mavlink.MAVLink(None, 255, 0)
        self.rx = mavlink.MAVLink(None, 255, 0)
        self.agent.data_to_send()  # the boot heartbeat

    def send(self, msg: mavlink.MAVLink_message) -> list[mavlink.MAVLink_message]:
        self.agent.receive_data(bytes(msg.pack(self.mav)))
        return self.rx.parse_buffer(self.agent.data_to_send()) or []


def _texts(msgs: list[mavlink.MAVLink_message]) -> list[str]:
    return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


@pytest.mark.parametrize(("name", "value", "text"), [
    ("CTRL_LAMBDA", 99.0, "CTRL_LAMBDA must be 0.05..5 1/s, not 99"),
    ("CTRL_KIND", 2.0, "CTRL_KIND must be 0 or 1, not 2"),
    ("CTRL_FUZZ_N", 4.0, "CTRL_FUZZ_N must be 3,5,7,9,11,13 or 15, not 4"),
    ("LOG_RATE", 3.0, "LOG_RATE must divide 40 Hz, not 3"),
    ("SENS_OSR", 100.0, "SENS_OSR must be 256,512,1024,2048 or 4096"),  # ", not 100" won't fit
])
def test_a_refused_value_says_the_range_first_and_fits_statustext(name, value, text):
    peer = Peer()
    before = peer.agent.params[name]
    got = peer.send(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value,
                                                      mavlink.MAV_PARAM_TYPE_REAL32))
    assert _texts(got) == [text]
    echo = [m for m in got if m.get_type() == "PARAM_VALUE"]
    assert len(echo) == 1 and echo[0].param_value == pytest.approx(before)


def test_every_refusal_text_fits_whatever_the_value():
    worst = [param_refused_text(p.name, v) for p in PARAMS
             for v in (-1.2345678e38, float("nan"), float("inf"), p.max * 3 + 1, p.min - 1)]
    assert max(map(len, worst)) <= STATUSTEXT_LEN
    assert all(t.split(" must ")[1][:2] in ("be", "di") for t in worst)  # the rule is there


def test_an_unknown_name_is_named():
    got = Peer().send(mavlink.MAVLink_param_set_message(1, 1, b"CTRL_NOPE", 1.0, 9))
    assert _texts(got) == ["CTRL_NOPE: unknown parameter"]


def test_ftp_gets_a_nak_at_once_so_mavproxy_falls_back_to_the_parameter_list():
    peer = Peer()
    name = b"@PARAM/param.pck?withdefaults=1"
    header = struct.pack("<HBBBBBxI", 41, 107, 4, len(name), 0, 0, 0)  # OpenFileRO
    got = peer.send(mavlink.MAVLink_file_transfer_protocol_message(
        0, 1, 0, (header + name).ljust(251, b"\0")))
    (nak,) = [m for m in got if m.get_type() == "FILE_TRANSFER_PROTOCOL"]
    assert (nak.target_system, nak.target_component) == (255, 0)
    seq, session, opcode, size, req_opcode, burst, offset = struct.unpack_from(
        "<HBBBBBxI", bytes(nak.payload))
    assert (seq, session, opcode, size, req_opcode, offset) == (42, 107, 129, 1, 4, 0)
    assert bytes(nak.payload)[12] == 7  # UnknownCommand
    other = peer.send(mavlink.MAVLink_file_transfer_protocol_message(0, 9, 0, bytes(251)))
    assert not [m for m in other if m.get_type() == "FILE_TRANSFER_PROTOCOL"]  # not for us
