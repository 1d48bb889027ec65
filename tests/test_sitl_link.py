"""The SITL firmware's MAVLink responder driven by the ground Session over real bytes."""

from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.events import (
    FrameReceived,
    IdentityReceived,
    StatusTextReceived,
    TelemetryReceived,
)
from ada_ground.link.logops import LogDownload, LogList, LogTransfer
from ada_ground.link.ops import CommandOp, ParamFetch, ParamRead, ParamWrite
from ada_ground.link.responder import Responder
from ada_ground.link.session import Session
from ada_ground.sim.agent import SimAgent
from ada_ground.sitl.agent import SitlAgent
from ada_ground.testing.pair import SessionPair
from firmware_protocol import builds, eeprom_v1, eeprom_v2, ramlog
from firmware_protocol import mavlink as profile
from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import Command
from firmware_protocol.params import PARAMS

KEY = bytes(range(1, 33))
T0 = 3_000_000_000_000  # a signing clock value (10 us units)


def sitl_pair(personality: str = "ada-affl-2017", seed: int = 3, **kw) -> SessionPair:
    return SessionPair(Session(), SitlAgent(personality=personality, seed=seed, **kw))


def python_pair(personality: str = "ada-affl-2017", seed: int = 3) -> SessionPair:
    agent = SimAgent(personality=personality, seed=seed, raw_sensor=True)
    return SessionPair(Session(), Responder(agent, build=builds.build_name(personality)))


def ok(pair: SessionPair, op, max_s: float = 30.0):  # noqa: ANN001, ANN201
    done = pair.run_op(op, max_s)
    assert done.done, done.error
    return done


def whole_dive(pair: SessionPair) -> dict[int, bytes]:
    """Params list and set, arm, start, wait for surfaced, download every log."""
    values = ok(pair, ParamFetch(pair.ground)).result()
    assert list(values) == [p.name for p in PARAMS]
    for name, value in (("DIVE_DURATION", 12.0), ("PROF_DEPTH", 0.3)):
        ok(pair, ParamWrite(pair.ground, name, value))
    ok(pair, CommandOp(pair.ground, Command.ARM_DISARM, 1))
    ok(pair, CommandOp(pair.ground, Command.START_DIVE))
    assert pair.run_until(lambda: pair.ground.state == DiveState.SURFACED, 60.0)
    entries = ok(pair, LogList(pair.ground)).result()
    images = {}
    for info in entries:
        t = LogTransfer(info.log_id, info.size_bytes)
        ok(pair, LogDownload(pair.ground, t), 60.0)
        images[info.log_id] = t.data()
    return images


def test_a_dive_over_mavlink_gives_the_python_agents_bytes():
    sitl, py = sitl_pair(), python_pair()
    got, want = whole_dive(sitl), whole_dive(py)
    assert set(got) == {1, 2}
    assert got == want  # the same EEPROM v1 and RAM images, byte for byte
    assert got == sitl.agent.logs()
    log = eeprom_v1.decode(got[1])
    assert log.n_records == 24  # 12 s at 2 Hz
    z = ramlog.to_frame(ramlog.decode(got[2]))["z_m"]
    assert len(z) == 480 and 0.2 < z.iloc[-40:].mean() < 0.4  # it went to about 0.3 m
    # telemetry flowed while the agent dived, depth as ArduSub shows it (alt = -z)
    depths = [s.value for e in sitl.events if isinstance(e, TelemetryReceived)
              for s in e.samples if s.key == "z_m"]
    assert len(depths) > 100 and max(depths) > 0.2


def test_a_paper_dive_downloads_as_a_checked_eeprom_v2():
    pair = sitl_pair("paper")
    images = whole_dive(pair)
    log = eeprom_v2.decode(images[1])  # the CRC-32 checks
    assert log.n_records == 24 and log.layout == 1 and log.controller == 1
    assert ramlog.decode(images[2]).n_records == 480


def test_identity_and_heartbeat_follow_the_profile():
    pair = sitl_pair("paper")
    pair.ground.request_identity()
    events = pair.run(1.2)
    (ident,) = [e.identity for e in events if isinstance(e, IdentityReceived)]
    assert ident.build == "paper" and ident.mavlink2 and ident.product_id == profile.PRODUCT_ID
    assert ident.capabilities == profile.CAPABILITIES
    assert ident.firmware_version == profile.FIRMWARE_VERSION
    assert pair.ground.state == DiveState.IDLE and pair.ground.heartbeats >= 2


def test_parameters_persist_across_a_reboot_and_are_refused_while_diving():
    pair = sitl_pair()
    ok(pair, ParamWrite(pair.ground, "CTRL_LAMBDA", 1.25))
    ok(pair, CommandOp(pair.ground, Command.REBOOT, 1))
    assert pair.run_until(lambda: pair.agent.io.reboots == 1, 2.0)
    assert ok(pair, ParamRead(pair.ground, "CTRL_LAMBDA")).value == 1.25
    ok(pair, CommandOp(pair.ground, Command.ARM_DISARM, 1))
    ok(pair, CommandOp(pair.ground, Command.START_DIVE))
    assert pair.run_until(lambda: pair.ground.state == DiveState.DIVING, 20.0)
    op = pair.run_op(ParamWrite(pair.ground, "CTRL_LAMBDA", 2.0, attempts=1), 2.0)
    assert not op.done
    texts = [e.text for e in pair.events if isinstance(e, StatusTextReceived)]
    assert "CTRL_LAMBDA: parameter write refused while diving" in texts
    assert pair.agent.params["CTRL_LAMBDA"] == 1.25
    reboot = pair.run_op(CommandOp(pair.ground, Command.REBOOT, 1, attempts=1), 2.0)
    assert reboot.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED


def test_an_out_of_range_value_is_refused_and_echoed_unchanged():
    pair = sitl_pair()
    pair.ground.set_param("OBS_RHO", 0.01)  # float32(0.01) < 0.01: below the table's min
    pair.run(0.2)
    assert pair.agent.params["OBS_RHO"] == 10.0
    texts = [e.text for e in pair.events if isinstance(e, StatusTextReceived)]
    assert any(t.startswith("OBS_RHO: ") and "out of range" in t for t in texts)


def test_signing_is_kept_across_reboots_and_refuses_unsigned_writes():
    pair = sitl_pair()
    pair.run(0.1)
    pair.ground.setup_agent_signing(KEY, T0)
    pair.run(0.1)
    assert pair.agent.params  # still alive
    pair.ground.setup_signing(KEY, T0 + 100)
    ok(pair, ParamWrite(pair.ground, "PROF_DEPTH", 0.4))
    # an unsigned ground is heard for reads but its writes change nothing
    plain = SessionPair(Session(), pair.agent)
    assert ok(plain, ParamRead(plain.ground, "PROF_DEPTH")).value == np.float32(0.4)
    plain.ground.set_param("PROF_DEPTH", 0.1)
    plain.run(0.3)
    assert pair.agent.params["PROF_DEPTH"] == np.float32(0.4)
    # the key, the clock and the streams survive a power cycle: a replay is refused
    recorded = pair.ground.codec.pack(mavlink.MAVLink_param_set_message(
        1, 1, b"PROF_DEPTH", 0.2, mavlink.MAV_PARAM_TYPE_REAL32))
    pair.agent.receive_data(recorded)
    assert pair.agent.params["PROF_DEPTH"] == np.float32(0.2)
    ok(pair, ParamWrite(pair.ground, "PROF_DEPTH", 0.25))
    pair.agent.power_cycle()
    pair.agent.receive_data(recorded)  # the recorded write again, after the reboot
    assert pair.agent.params["PROF_DEPTH"] == np.float32(0.25)
    plain.ground.set_param("PROF_DEPTH", 0.1)  # still keyed: unsigned writes are dropped
    plain.run(0.3)
    assert pair.agent.params["PROF_DEPTH"] == np.float32(0.25)
    ok(pair, ParamWrite(pair.ground, "PROF_DEPTH", 0.3))  # the keyed ground goes on


def test_log_erase_empties_the_listing():
    pair = sitl_pair()
    whole_dive(pair)
    pair.ground.log_erase()
    pair.run(0.2)
    texts = [e.text for e in pair.events if isinstance(e, StatusTextReceived)]
    assert "logs erased" in texts
    listing = pair.run_op(LogList(pair.ground))
    assert listing.num_logs == 0 and pair.agent.logs() == {1: b"\xff" * 2048}


def test_bytes_from_outside_never_stop_the_firmware():
    pair = sitl_pair()
    rng = np.random.default_rng(1)
    for _ in range(50):
        pair.agent.receive_data(rng.integers(0, 256, 500, dtype=np.uint8).tobytes())
        pair.step()
    assert pair.agent.io.crc_errors > 0
    assert len(ok(pair, ParamFetch(pair.ground)).result()) == len(PARAMS)


def test_the_same_plan_seed_and_bytes_give_the_same_bytes():
    runs = []
    for _ in range(2):
        pair = SessionPair(Session(record=True), SitlAgent(personality="paper", seed=8))
        images = whole_dive(pair)
        frames = [e.data for e in pair.events if isinstance(e, FrameReceived)]
        runs.append((images, frames, pair.wire_down, pair.wire_up))
    assert runs[0] == runs[1] and len(runs[0][1]) > 1000
