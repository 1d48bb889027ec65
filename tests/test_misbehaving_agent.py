"""A simulated agent that breaks the profile on purpose (ada_ground.testing.misbehave) over a
real TCP port: every case ends in a bit-exact result or a clear error, never in a
silently wrong file or a reported success."""

from __future__ import annotations

import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.ports.runner import AgentRunner
from ada_ground.ports.serve import Server
from ada_ground.station import download, params
from ada_ground.station.errors import DownloadError, ParamSetError
from ada_ground.station.link import Link
from ada_ground.testing.misbehave import MisbehavingResponder, Misbehaviour
from firmware_protocol import logfolder as lf
from firmware_protocol.mavlink import float32_equal
from tests._ground import dived_agent


@pytest.fixture()
def agent_on_tcp():
    """Start a misbehaving dived agent on 127.0.0.1; yields a factory -> (link, responder)."""
    started: list[tuple[Server, Link]] = []

    def start(m: Misbehaviour, personality: str = "paper") -> tuple[Link, MisbehavingResponder]:
        responder = MisbehavingResponder(dived_agent(personality), m, build="paper", uid=9)
        server = Server(AgentRunner(responder, speed=40, baud=0), tcp=("127.0.0.1", 0))
        server.start()
        host, port = server.tcp_address
        link = Link.open(f"socket://{host}:{port}")
        started.append((server, link))
        link.connect()
        return link, responder

    yield start
    for server, link in started:
        link.close()
        server.stop()


def honest(responder: MisbehavingResponder) -> dict[int, bytes]:
    """The logs as the agent really holds them."""
    return {k: bytes(v) for k, v in responder.agent.logs().items()}


@pytest.mark.timeout(60)
@pytest.mark.parametrize("m", [
    Misbehaviour(wrong_length_every=5),
    Misbehaviour(shuffle_offsets=True, seed=4),
    Misbehaviour(out_of_range_every=3, seed=5),
    Misbehaviour(wrong_length_every=7, shuffle_offsets=True, out_of_range_every=4, seed=6),
], ids=["wrong-lengths", "shuffled-offsets", "out-of-range-offsets", "all-three"])
@pytest.mark.parametrize("personality", ["paper", "ada-affl-2017"])
def test_bad_log_data_is_ignored_and_asked_again_so_the_logs_are_bit_exact(
        agent_on_tcp, tmp_path, m, personality):
    link, responder = agent_on_tcp(m, personality)
    result = download.download_logs(link, tmp_path / "d")
    assert responder.tampered > 0
    assert result.images == honest(responder)
    assert read_log_folder(tmp_path / "d").images[lf.EEPROM_BIN] == honest(responder)[1]
    if m.wrong_length_every or m.out_of_range_every:
        assert result.stats["bad_frames"] > 0


@pytest.mark.timeout(60)
@pytest.mark.parametrize("m,message", [
    (Misbehaviour(wrong_length_every=1), "slots missing after 20 re-requests"),
    (Misbehaviour(resize_after=40, resize_by=900), "changed during the download"),
    (Misbehaviour(resize_after=40, resize_by=-900), "changed during the download"),
    (Misbehaviour(resize_after=0, resize_by=-900), "does not verify"),
    (Misbehaviour(entry_size=2**32 - 1), "claims 4294967295 bytes"),
    (Misbehaviour(entry_size=1000), "does not verify"),
    (Misbehaviour(entry_size=25_000), "had a wrong length or offset"),
], ids=["always-wrong-length", "grows-mid-download", "shrinks-mid-download",
        "truncated-from-the-start", "claims-4GB", "claims-too-little", "claims-too-much"])
def test_an_inconsistent_log_is_an_error_and_no_folder_is_written(
        agent_on_tcp, tmp_path, m, message):
    link, responder = agent_on_tcp(m)
    out = tmp_path / "d"
    with pytest.raises(DownloadError, match=message):
        download.download_logs(link, out, erase=True)
    assert not (out / lf.META).exists()
    assert not any((out / n).exists() for n in (lf.EEPROM_BIN, lf.RAM_BIN))
    assert responder.agent.logs()[1] != b"\xff" * 2048  # nothing erased


@pytest.mark.timeout(60)
@pytest.mark.parametrize("echo,message", [
    ("stale", None),  # the 2nd send's echo is the value the 1st one stored: true, so done
    ("other", "not confirmed after 3 sends"),
    ("lie", "echoed 1.5 but reads back"),
])
def test_a_wrong_parameter_echo_is_never_reported_as_done(agent_on_tcp, echo, message):
    link, responder = agent_on_tcp(Misbehaviour(echo=echo))
    if message is None:
        assert params.set_one(link, "CTRL_LAMBDA", 1.5, timeout_s=0.3) == 1.5
    else:
        with pytest.raises(ParamSetError, match=message):
            params.set_one(link, "CTRL_LAMBDA", 1.5, timeout_s=0.3)
    assert responder.tampered > 0
    holds = float32_equal(responder.agent.params["CTRL_LAMBDA"], 1.5)
    assert holds == (echo != "lie")  # 'other' did store it: the error is cautious
    assert message is not None or holds  # done only when the agent holds the value


def test_a_bad_misbehaviour_is_refused():
    with pytest.raises(ValueError, match="echo must be one of"):
        Misbehaviour(echo="sometimes")
