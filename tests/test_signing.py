"""MAVLink 2 signing (SPEC.md "Signing"): a keyed agent takes only signed writes and
commands, refuses replays and other keys, keeps its key across reboots; the key file
and `key install` from the CLI; the key never shows up in any output."""

from __future__ import annotations

import json
import os
import re
import stat

import pytest
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link import ops
from ada_ground.link.codec import Codec
from ada_ground.link.events import ParamReceived
from ada_ground.link.flash import AgentStore, MemoryFlash, SigningState
from ada_ground.link.session import Session
from ada_ground.ports.endpoints import SimOptions, make_endpoint
from ada_ground.ports.flash import FileFlash
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.station import keys
from ada_ground.testing.pair import SessionPair
from firmware_protocol import mavlink as profile
from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import Command
from tests._ground import cli, endpoint, held

KEY = bytes(range(1, 33))
OTHER_KEY = bytes(range(101, 133))
T0 = 400_000_000_000  # a signing clock value (10 us units), as the ground would send


def keyed_pair(flash: FileFlash | MemoryFlash | None = None, fault=None,
               firmware: str = "python") -> SessionPair:
    """Ground and agent cores, the key installed by SETUP_SIGNING and the ground signing."""
    agent = endpoint(firmware, {"DIVE_DURATION": 6.0}, seed=1, flash=flash)
    pair = SessionPair(Session(), agent, fault)
    pair.run(0.1)
    pair.ground.setup_signing(KEY, T0)
    pair.ground.setup_agent_signing(KEY, T0)
    pair.run(0.2)
    assert pair.agent.signing
    return pair


def lam(pair: SessionPair) -> float:
    return held(pair.agent).params["CTRL_LAMBDA"]


def rejected(agent) -> int:  # noqa: ANN001
    """Frames the agent refused for signing (unsigned, wrongly signed or replayed)."""
    if hasattr(agent, "stats"):
        return agent.stats.unsigned_rejected + agent.stats.bad_signatures
    return agent.io.bad_signatures  # the SITL firmware counts all three as one


def echoes(events) -> list[ParamReceived]:
    return [e for e in events if isinstance(e, ParamReceived)]


def stranger(key: bytes | None = None, timestamp_10us: int = T0 + 10**9) -> Codec:
    """Another ground station (same system and component ids), with or without a key."""
    c = Codec(profile.GROUND_SYSID, profile.GROUND_COMPID)
    if key is not None:
        c.setup_signing(key, timestamp_10us=timestamp_10us)
    return c


def test_a_correctly_signed_param_set_works_and_the_agent_signs_its_answers(firmware):
    pair = keyed_pair(firmware=firmware)
    op = pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.5))
    assert op.done, op.error
    assert lam(pair) == pytest.approx(1.5)
    down = b""
    while not down:  # the next heartbeat
        pair.agent.step()
        pair.agent.tick(pair.now_s + 2.0)
        down = pair.agent.data_to_send()
    assert down[2] & mavlink.MAVLINK_IFLAG_SIGNED  # the agent's frames are signed too


def test_an_unsigned_param_set_is_ignored_but_unsigned_reads_are_answered(firmware):
    pair = keyed_pair(firmware=firmware)
    pair.agent.receive_data(stranger().pack(profile.param_set("CTRL_LAMBDA", 2.0)))
    assert echoes(pair.run(0.3)) == [] and lam(pair) == pytest.approx(0.8)
    assert rejected(pair.agent) == 1
    pair.agent.receive_data(stranger().pack(
        mavlink.MAVLink_param_request_read_message(1, 1, b"CTRL_LAMBDA", -1)))
    assert [e.name for e in echoes(pair.run(0.3))] == ["CTRL_LAMBDA"]


@pytest.mark.parametrize("msg", [
    mavlink.MAVLink_command_long_message(1, 1, Command.ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
    mavlink.MAVLink_command_long_message(1, 1, Command.REBOOT, 0, 1, 0, 0, 0, 0, 0, 0),
    mavlink.MAVLink_log_erase_message(1, 1),
    mavlink.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), T0 + 10**9),
    mavlink.MAVLink_setup_signing_message(1, 1, [0] * 32, T0 + 10**9),
], ids=["arm", "reboot", "log-erase", "re-key", "un-key"])
def test_unsigned_commands_erase_and_key_changes_are_ignored(msg, firmware):
    pair = keyed_pair(firmware=firmware)
    boots = held(pair.agent).state
    pair.agent.receive_data(stranger().pack(msg))
    pair.run(0.3)
    assert held(pair.agent).state == boots == DiveState.IDLE
    assert pair.agent.signing and rejected(pair.agent) == 1
    assert pair.run_op(ops.ParamRead(pair.ground, "CTRL_LAMBDA")).done  # still our key


def test_a_replayed_signed_param_set_is_ignored(firmware):
    pair = keyed_pair(firmware=firmware)
    pair.ground.set_param("CTRL_LAMBDA", 1.1)
    recorded = pair.ground.data_to_send()  # what an eavesdropper records
    pair.agent.receive_data(recorded)
    assert lam(pair) == pytest.approx(1.1)
    assert pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.9)).done
    pair.agent.receive_data(recorded)  # played back later
    pair.run(0.2)
    assert lam(pair) == pytest.approx(1.9)
    assert rejected(pair.agent) >= 1


@pytest.mark.parametrize("key", [OTHER_KEY, KEY[:31] + b"\x00"], ids=["other", "one-byte-off"])
def test_a_param_set_signed_with_another_key_is_ignored(key, firmware):
    pair = keyed_pair(firmware=firmware)
    pair.agent.receive_data(stranger(key).pack(profile.param_set("CTRL_LAMBDA", 2.0)))
    assert echoes(pair.run(0.3)) == [] and lam(pair) == pytest.approx(0.8)
    assert rejected(pair.agent) == 1


def test_a_corrupted_signature_timestamp_does_not_lock_the_stream_out(firmware):
    """The CRC does not cover the signature block; a bit flip in its timestamp must not
    make later (lower) timestamps look like replays."""
    pair = keyed_pair(firmware=firmware)
    pair.ground.set_param("CTRL_LAMBDA", 1.3)
    frame = bytearray(pair.ground.data_to_send())
    frame[-7] ^= 0x80  # the top byte of the 48-bit timestamp
    pair.agent.receive_data(bytes(frame))
    assert lam(pair) == pytest.approx(0.8)
    assert pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.4)).done


def test_the_ground_ignores_unsigned_frames_from_a_spoofed_agent():
    pair = keyed_pair()
    fake = Codec(profile.AGENT_SYSID, profile.AGENT_COMPID)
    op = ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 3.0, attempts=1)
    op.start(pair.now_s)
    pair.ground.data_to_send()  # the real agent never hears it
    pair.ground.receive_data(fake.pack(profile.param_value("CTRL_LAMBDA", 3.0)))
    for ev in pair.ground.events():
        op.handle(ev)
    assert not op.done and pair.ground.stats.unsigned_rejected == 1


def test_the_key_and_the_replay_guard_survive_a_reboot_and_a_new_process(tmp_path, firmware):
    flash = FileFlash(tmp_path / "flash.json")
    pair = keyed_pair(flash=flash, firmware=firmware)
    pair.ground.set_param("CTRL_LAMBDA", 1.2)
    recorded = pair.ground.data_to_send()
    pair.agent.receive_data(recorded)
    assert pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", 1.7)).done
    assert pair.run_op(ops.CommandOp(pair.ground, Command.REBOOT, 1)).done
    pair.run(0.5)
    assert pair.agent.signing and lam(pair) == pytest.approx(1.7)
    pair.agent.receive_data(recorded)  # replay after the reboot
    assert lam(pair) == pytest.approx(1.7)
    assert stat.S_IMODE(os.stat(tmp_path / "flash.json").st_mode) == 0o600
    if firmware == "python":  # the Python agent's flash is a JSON document
        saved = AgentStore(flash).load_signing()
        assert saved is not None and saved.key == KEY and saved.timestamp_10us > T0
        assert repr(KEY) not in repr(saved) and "key=" not in repr(saved)  # no key in repr
    fresh = endpoint(firmware, seed=2, flash=FileFlash(tmp_path / "flash.json"))
    assert fresh.signing
    fresh.receive_data(recorded)  # and after a power cycle
    assert held(fresh).params["CTRL_LAMBDA"] == pytest.approx(1.7)
    fresh.receive_data(stranger().pack(profile.param_set("CTRL_LAMBDA", 2.5)))
    assert held(fresh).params["CTRL_LAMBDA"] == pytest.approx(1.7)
    pair2 = SessionPair(Session(), fresh)
    pair2.ground.setup_signing(KEY, keys.signing_timestamp_now())
    assert pair2.run_op(ops.ParamWrite(pair2.ground, "CTRL_LAMBDA", 0.9)).done


def test_a_signed_all_zero_key_removes_signing(tmp_path, firmware):
    flash = FileFlash(tmp_path / "flash.json")
    pair = keyed_pair(flash=flash, firmware=firmware)
    pair.ground.setup_agent_signing(bytes(32), 0)
    pair.run(0.2)
    assert not pair.agent.signing
    if firmware == "python":
        assert AgentStore(flash).load_signing() is None
    else:  # a fresh board on the same store starts without a key
        assert not endpoint(firmware, flash=flash).signing
    pair.agent.receive_data(stranger().pack(profile.param_set("CTRL_LAMBDA", 2.0)))
    assert lam(pair) == pytest.approx(2.0)


def test_key_set_up_is_refused_while_armed(firmware):
    pair = SessionPair(Session(), endpoint(firmware, seed=1))
    assert pair.run_op(ops.CommandOp(pair.ground, Command.ARM_DISARM, 1)).done
    pair.ground.setup_agent_signing(KEY, T0)
    pair.run(0.2)
    assert not pair.agent.signing


# --- key files ------------------------------------------------------------------------
def test_generate_writes_32_random_bytes_mode_0600_whatever_the_umask(tmp_path):
    old = os.umask(0)
    try:
        path = keys.generate_key_file(tmp_path / "sub" / "k.key")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600 and len(path.read_bytes()) == 32
    assert keys.load_key(path) == path.read_bytes()
    assert keys.generate_key_file(tmp_path / "k2.key").read_bytes() != path.read_bytes()
    assert sorted(p.name for p in path.parent.iterdir()) == ["k.key"]  # no temporary left
    before = path.read_bytes()
    with pytest.raises(keys.KeyFileError, match="already exists; not overwritten"):
        keys.generate_key_file(path)
    assert path.read_bytes() == before


def test_a_key_file_others_can_read_or_of_the_wrong_size_is_refused(tmp_path):
    p = tmp_path / "k.key"
    p.write_bytes(KEY)
    p.chmod(0o644)
    with pytest.raises(keys.KeyFileError, match="too open") as exc:
        keys.load_key(p)
    assert KEY.hex() not in str(exc.value)
    p.chmod(0o600)
    p.write_bytes(KEY[:20])
    with pytest.raises(keys.KeyFileError, match="holds 20 bytes"):
        keys.load_key(p)


# --- the CLI over a real port -----------------------------------------------------------
@pytest.fixture()
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.delenv("ADA_KEY", raising=False)
    return tmp_path


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals are POSIX")
def test_key_generate_and_install_over_a_pty_then_only_signed_writes_work(capsys, home):
    flash = home / "agent-flash.json"
    code, out, err = cli(capsys, "key", "generate")
    key_path = keys.default_key_path()
    assert code == 0 and str(key_path) in out, err
    assert stat.S_IMODE(key_path.stat().st_mode) == 0o600
    assert cli(capsys, "key", "generate")[0] == 2  # never overwritten
    secret = key_path.read_bytes()
    runner = AgentRunner(make_endpoint(SimOptions(seed=3, flash=str(flash))), speed=20,
                         baud=0)
    server = Server(runner, pty=True).start()
    outputs = []
    try:
        pty = server.pty_path
        code, out, err = cli(capsys, "key", "install", "--port", pty)
        outputs += [out, err]
        assert code == 0 and "installed" in out, err
        assert runner.responder.signing
        # the default key file is used from now on
        code, out, err = cli(capsys, "params", "set", "PROF_DEPTH", "0.3", "--port", pty)
        outputs += [out, err]
        assert code == 0 and out == "PROF_DEPTH 0.3\n", err
        code, out, err = cli(capsys, "params", "set", "PROF_DEPTH", "0.4", "--port", pty,
                             "--key", "none")
        outputs += [out, err]
        assert code == 2 and "not confirmed" in err
        assert runner.responder.agent.params["PROF_DEPTH"] == pytest.approx(0.3)
        wrong = home / "wrong.key"
        keys.generate_key_file(wrong)
        code, out, err = cli(capsys, "params", "get", "PROF_DEPTH", "--port", pty,
                             "--key", str(wrong), "--timeout", "1.5")
        outputs += [out, err]
        assert code == 2 and "another key" in err
        tlog = home / "live.tlog"
        code, out, err = cli(capsys, "connect", pty, "--duration", "1", "--record", str(tlog))
        outputs += [out, err]
        assert code == 0 and "signing" in out
        blobs = [tlog.read_bytes()]
    finally:
        server.stop()
    text = "\n".join(outputs)
    for form in (secret.hex(), secret.hex().upper(), repr(secret)):
        assert form not in text
    assert all(secret not in b and secret.hex().encode() not in b for b in blobs)
    assert json.loads(flash.read_text())["signing"]["key"] == secret.hex()  # the agent's own


def test_key_install_over_sim_serve_tcp_and_a_download_keeps_the_key_out_of_meta(
        capsys, home, firmware):
    key_path = home / "ada.key"
    assert cli(capsys, "key", "generate", "--out", str(key_path))[0] == 0
    secret = key_path.read_bytes()
    runner = AgentRunner(make_endpoint(SimOptions(seed=5, firmware=firmware)), speed=40,
                         baud=0)
    server = Server(runner, tcp=("127.0.0.1", 0)).start()
    host, port = server.tcp_address
    url = f"socket://{host}:{port}"
    try:
        code, out, err = cli(capsys, "key", "install", "--port", url, "--key", str(key_path))
        assert code == 0, err
        code, out, err = cli(capsys, "dive", "upload", "plans/hold.toml", "--port", url,
                             "--key", str(key_path))
        assert code == 0, err
        from ada_ground.station.link import Link
        from tests._ground import dive_and_surface

        with Link.open(url, key=secret) as link:
            link.connect()
            dive_and_surface(link, 3.0)
        out_dir = home / "dive"
        code, out2, err2 = cli(capsys, "download-logs", url, "--out", str(out_dir),
                               "--key", str(key_path))
        assert code == 0, err2
    finally:
        server.stop()
    for f in out_dir.iterdir():
        data = f.read_bytes()
        assert secret not in data and secret.hex().encode() not in data, f.name
    for text in (out, err, out2, err2):
        assert secret.hex() not in text


def test_sim_serve_from_the_cli_listens_on_loopback_unless_told_otherwise(capsys):
    code, out, err = cli(capsys, "sim", "serve", "--tcp", "0", "--duration", "0.3",
                         "--flash", "")
    assert code == 0, err
    assert re.search(r"^tcp: 127\.0\.0\.1:\d+ ", out, re.M), out


def test_a_keyed_ground_on_an_agent_without_a_key_says_how_to_fix_it():
    from ada_ground.station.errors import AgentNotAnsweringError
    from ada_ground.station.link import Link

    with Link.open("sim://?speed=20&baud=0", key=KEY) as link, \
            pytest.raises(AgentNotAnsweringError, match="not signed .*key install"):
        link.connect(timeout_s=1.5)


def test_key_install_replaces_a_key_only_when_signed_with_the_current_one(tmp_path):
    from ada_ground.station.errors import LinkError
    from ada_ground.station.link import Link

    runner = AgentRunner(make_endpoint(SimOptions(seed=4)), speed=20, baud=0)
    server = Server(runner, tcp=("127.0.0.1", 0)).start()
    host, port = server.tcp_address
    url = f"socket://{host}:{port}"
    try:
        with Link.open(url) as link:
            link.connect()
            keys.install_key(link, KEY)
        assert runner.responder.codec.mav.signing.secret_key == KEY
        with Link.open(url) as link:  # a stranger without the current key
            link.connect()
            with pytest.raises(LinkError, match="--current-key"):
                keys.install_key(link, OTHER_KEY, timeout_s=0.3)
        assert runner.responder.codec.mav.signing.secret_key == KEY
        with Link.open(url, key=KEY) as link:
            link.connect()
            keys.install_key(link, OTHER_KEY, current_key=KEY)
            assert params_get(link) == pytest.approx(0.8)  # signed with the new key now
        assert runner.responder.codec.mav.signing.secret_key == OTHER_KEY
    finally:
        server.stop()


def params_get(link) -> float:
    from ada_ground.station import params

    return params.get(link, "CTRL_LAMBDA")


@pytest.mark.timeout(60)
def test_a_peer_without_the_key_can_watch_and_read_but_not_write(tmp_path):
    """pymavlink's own mavutil over TCP (an independent peer, as MAVProxy is) against a
    keyed agent: heartbeats and PARAM_VALUE arrive (signed frames parse without the key);
    its unsigned PARAM_SET changes nothing."""
    from pymavlink import mavutil

    flash = FileFlash(tmp_path / "flash.json")
    AgentStore(flash).save_signing(SigningState(KEY, keys.signing_timestamp_now()))
    responder = make_endpoint(SimOptions(seed=6, flash=str(tmp_path / "flash.json")))
    assert responder.signing
    server = Server(AgentRunner(responder, speed=20, baud=0), tcp=("127.0.0.1", 0)).start()
    host, port = server.tcp_address
    peer = mavutil.mavlink_connection(f"tcp:{host}:{port}", source_system=255,
                                      source_component=190)
    try:
        assert peer.wait_heartbeat(timeout=5) is not None
        peer.mav.param_request_read_send(1, 1, b"CTRL_LAMBDA", -1)
        got = peer.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
        assert got is not None and got.param_value == pytest.approx(0.8)
        assert got.get_signed() is False  # it cannot check the signature, only read
        peer.mav.param_set_send(1, 1, b"CTRL_LAMBDA", 2.0, 9)
        assert peer.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.5) is None
        assert responder.agent.params["CTRL_LAMBDA"] == pytest.approx(0.8)
    finally:
        peer.close()
        server.stop()
