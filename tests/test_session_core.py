"""The sans-I/O cores joined by SessionPair: a real SimAgent, simulated time, faults on the wire."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link import logops, ops
from ada_ground.link.codec import Codec
from ada_ground.link.events import (
    NEED_DATA,
    CommandAcked,
    HeartbeatReceived,
    IdentityReceived,
    LogEntryReceived,
    StatusTextReceived,
)
from ada_ground.link.responder import Responder
from ada_ground.link.session import Session
from ada_ground.ports.flash import FileFlash
from ada_ground.sim.agent import SimAgent
from ada_ground.testing.pair import SessionPair
from firmware_protocol import mavlink as profile
from firmware_protocol.dive import DiveState
from firmware_protocol.errors import ParamError
from firmware_protocol.mavlink import Command
from firmware_protocol.params import PARAMS, defaults


def make_pair(fault=None, flash=None, **params) -> SessionPair:
    agent = SimAgent({"DIVE_DURATION": 6.0, **params}, seed=1)
    return SessionPair(Session(), Responder(agent, flash=flash, build="paper", uid=7), fault)


def dive(pair: SessionPair) -> None:
    """Arm, start, and run until the heartbeat says DIVING (homing takes a few seconds)."""
    for c in ((Command.ARM_DISARM, 1), (Command.START_DIVE,)):
        assert pair.run_op(ops.CommandOp(pair.ground, *c)).done
    assert pair.run_until(lambda: pair.ground.state == DiveState.DIVING, 15.0)


def surfaced(pair: SessionPair) -> bool:
    return pair.run_until(lambda: pair.ground.state == DiveState.SURFACED, 30.0)


def test_heartbeats_flow_both_ways_at_one_hertz():
    pair = make_pair()
    events = pair.run(3.0)
    hbs = [e for e in events if isinstance(e, HeartbeatReceived)]
    assert 3 <= len(hbs) <= 4
    assert hbs[0] == HeartbeatReceived(1, 1, mavlink.MAV_TYPE_SUBMARINE, DiveState.IDLE, False)
    assert 3 <= pair.agent.stats.frames_received <= 4  # ground heartbeats
    assert pair.ground.stats.crc_errors == 0 and pair.ground.stats.seq_gaps == 0


def test_identity_on_request():
    pair = make_pair()
    pair.ground.request_identity()
    events = pair.run(0.1)
    acks = [e for e in events if isinstance(e, CommandAcked)]
    assert acks == [CommandAcked(Command.REQUEST_MESSAGE, mavlink.MAV_RESULT_ACCEPTED)]
    (ident,) = [e.identity for e in events if isinstance(e, IdentityReceived)]
    assert ident.mavlink2 and ident.build == "paper" and ident.uid == 7


def test_byte_by_byte_gives_the_same_events_as_one_chunk():
    pair = make_pair()
    pair.ground.request_param_list()
    pair.run(0.5)
    agent_bytes = Responder(SimAgent(seed=1)).data_to_send()  # a heartbeat
    for _ in range(8):
        agent_bytes += Responder(SimAgent(seed=1)).codec.pack(profile.param_value("OBS_TAU", 0.2))
    whole, split = Session(), Session()
    whole.receive_data(agent_bytes)
    for b in agent_bytes:
        split.receive_data(bytes([b]))
    assert whole.events() == split.events()
    assert split.next_event() is NEED_DATA


def test_param_list_is_complete_even_when_frames_are_lost():
    lost = []

    def drop_some(direction, data, now_s):
        if direction == "down" and b"CTRL_" in data and len(lost) < 3:
            lost.append(data)
            return b""
        return data

    pair = make_pair(fault=drop_some)
    op = pair.run_op(ops.ParamFetch(pair.ground))
    assert op.done, op.error
    assert list(op.result()) == [p.name for p in PARAMS]
    assert op.retries >= 1 and lost


def test_param_write_is_checked_before_sending_and_confirmed_by_echo():
    pair = make_pair()
    with pytest.raises(ParamError, match=r"0\.05 \.\. 5 1/s"):
        ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 7.0)
    assert pair.ground.data_to_send() == b""
    op = pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.3))
    assert op.done and op.sent == 1 and profile.float32_equal(op.echo, 1.3)
    assert pair.agent.agent.params["CTRL_LAMBDA"] == pytest.approx(1.3, rel=1e-6)


def test_param_write_refused_while_diving_fails_after_three_sends():
    pair = make_pair()
    dive(pair)
    op = pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.3))
    assert op.error is not None and op.sent == 3
    assert "agent echoed 0.8" in op.error and "diving" in op.error
    assert pair.agent.agent.params["CTRL_LAMBDA"] == 0.8


def test_commands_move_the_dive_state_and_bad_ones_are_refused():
    pair = make_pair()
    dive(pair)
    assert pair.ground.armed
    op = pair.run_op(ops.CommandOp(pair.ground, Command.START_DIVE))
    assert op.error and "TEMPORARILY_REJECTED" in op.error
    assert pair.run_op(ops.CommandOp(pair.ground, Command.ABORT)).done
    pair.run(1.1)
    assert pair.ground.state in (DiveState.SURFACING, DiveState.SURFACED)
    op = pair.run_op(ops.CommandOp(pair.ground, mavlink.MAV_CMD_DO_SET_SERVO, 1, 1500))
    assert op.error and "UNSUPPORTED" in op.error


def download_all(pair: SessionPair) -> dict[int, bytes]:
    listing = pair.run_op(logops.LogList(pair.ground))
    assert listing.done, listing.error
    out = {}
    for info in listing.result():
        t = logops.LogTransfer(info.log_id, info.size_bytes)
        op = pair.run_op(logops.LogDownload(pair.ground, t))
        assert op.done, op.error
        out[info.log_id] = t.data()
    return out


def test_download_after_a_dive_is_byte_identical_despite_lost_frames():
    seen = {"n": 0}

    def drop_every_fifth_log_data(direction, data, now_s):
        if direction != "down":
            return data
        frames, out, i = [], bytearray(), 0
        while i < len(data):  # cut the clean stream into frames (unsigned MAVLink 2)
            n = data[i + 1] + 12
            frames.append(data[i:i + n])
            i += n
        for f in frames:
            is_log_data = f[7] == 120 and f[8] == 0 and f[9] == 0
            seen["n"] += is_log_data
            if not (is_log_data and seen["n"] % 5 == 0):
                out += f
        return bytes(out)

    pair = make_pair(fault=drop_every_fifth_log_data)
    dive(pair)
    assert surfaced(pair)
    got = download_all(pair)
    assert got == pair.agent.agent.logs() and set(got) == {1, 2}
    assert pair.ground.stats.frames_lost > 0


def test_download_refused_while_diving_and_erase_empties_the_list():
    pair = make_pair()
    dive(pair)
    pair.ground.request_log_data(1, 0, 2048)
    events = pair.run(0.5)
    assert any(isinstance(e, StatusTextReceived) and "refused while diving" in e.text
               for e in events)
    assert surfaced(pair)
    assert len(download_all(pair)) == 2
    pair.ground.log_erase()
    pair.run(0.2)
    pair.ground.request_log_list()
    entries = [e for e in pair.run(0.2) if isinstance(e, LogEntryReceived)]
    assert entries == [LogEntryReceived(0, 0, 0, 0, 0)]


def test_params_survive_reboot_and_a_new_responder_from_the_same_flash(tmp_path):
    flash = FileFlash(tmp_path / "flash.json")
    pair = make_pair(flash=flash)
    assert pair.run_op(ops.ParamWrite(pair.ground, "PROF_DEPTH", 0.4)).done
    assert pair.run_op(ops.CommandOp(pair.ground, Command.REBOOT, 1)).done
    pair.run(0.2)
    assert pair.agent.agent.params["PROF_DEPTH"] == pytest.approx(0.4)
    fresh = Responder(SimAgent(seed=2), flash=FileFlash(tmp_path / "flash.json"))
    assert fresh.agent.params["PROF_DEPTH"] == pytest.approx(0.4)
    assert fresh.agent.params["CTRL_LAMBDA"] == defaults()["CTRL_LAMBDA"]


def test_crc_errors_on_the_wire_are_counted_not_fatal():
    flips = {"n": 0}

    def flip(direction, data, now_s):
        if direction == "down" and data and flips["n"] < 5:
            flips["n"] += 1
            b = bytearray(data)
            b[len(b) // 2] ^= 0x01
            return bytes(b)
        return data

    pair = make_pair(fault=flip)
    op = pair.run_op(ops.ParamFetch(pair.ground))
    assert op.done
    assert pair.ground.stats.crc_errors >= 1


def test_junk_from_other_systems_is_not_an_event():
    s = Session()
    s.receive_data(Codec(42, 1).pack(profile.agent_heartbeat(DiveState.DIVING)))
    assert s.events() == [] and s.stats.frames_received == 1


def test_a_log_claiming_four_gigabytes_is_refused_without_allocating():
    from ada_ground.link.errors import RemoteProtocolError

    s = Session()
    listing = logops.LogList(s)
    listing.start(0.0)
    agent = Codec(1, 1)
    s.receive_data(agent.pack(mavlink.MAVLink_log_entry_message(1, 1, 1, 0, 2**32 - 1)))
    for ev in s.events():
        listing.handle(ev)
    assert listing.error is not None and "claims 4294967295 bytes" in listing.error
    with pytest.raises(RemoteProtocolError, match="at most"):
        logops.LogTransfer(1, 2**32 - 1)
    t = logops.LogTransfer(2, logops.MAX_LOG_BYTES)
    t.slots = {i: bytes(90) for i in range(0, t.n_slots, 2)}
    assert t.missing_runs(3) == [(1, 1), (3, 1), (5, 1)]


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_an_int32_param_of_nan_is_a_rejected_frame_not_an_event(value):
    s = Session()
    agent = Codec(1, 1)
    bad = mavlink.MAVLink_param_value_message(b"CTRL_KIND", value, mavlink.MAV_PARAM_TYPE_INT32,
                                              len(PARAMS), 0)
    good = profile.agent_heartbeat(DiveState.IDLE)
    s.receive_data(agent.pack(bad) + agent.pack(good))  # the frame after it still counts
    events = s.events()
    assert [type(e).__name__ for e in events] == ["HeartbeatReceived"]
    assert s.stats.bad_values == 1 and s.stats.frames_received == 2
