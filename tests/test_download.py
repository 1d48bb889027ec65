"""download-logs over sim://: verified, byte-identical, resumable, erase only after disk."""

from __future__ import annotations

import json

import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.station import download
from ada_ground.station.errors import DownloadError
from ada_ground.station.link import Link
from firmware_protocol import eeprom_v2, ramlog
from tests._ground import FIRMWARES, agent_of, dive_and_surface, fast_url


@pytest.fixture(scope="module", params=FIRMWARES)
def dived(request):
    link = Link.open(fast_url(request.param))
    link.connect()
    dive_and_surface(link)
    yield link
    link.close()


def test_download_writes_a_verified_log_folder(dived, tmp_path):
    out = tmp_path / "dive"
    seen = []
    result = download.download_logs(dived, out, on_progress=seen.append)
    logs = agent_of(dived).logs()
    assert result.images == logs
    folder = read_log_folder(out)
    assert folder.images["eeprom.bin"] == logs[1] and folder.images["ram.bin"] == logs[2]
    eeprom_v2.decode(logs[1])
    ramlog.decode(logs[2])
    meta = json.loads((out / "meta.json").read_text())
    assert meta["params"]["DIVE_DURATION"] == 6.0
    assert meta["download"]["bytes"] == len(logs[1]) + len(logs[2])
    assert meta["source"] == "device" and meta["firmware"].startswith("0.1.0")
    assert seen[-1].received_bytes == seen[-1].size_bytes
    assert not (out / download.PARTIAL).exists()
    with pytest.raises(DownloadError, match="already holds a complete log folder"):
        download.download_logs(dived, out)


def test_resume_continues_a_broken_download(dived, tmp_path):
    out = tmp_path / "dive"

    class CablePulled(Exception):
        pass

    def pull_after_1000_bytes(p):
        if p.log_id == 2 and p.received_bytes >= 1000:
            raise CablePulled

    with pytest.raises(CablePulled):
        download.download_logs(dived, out, on_progress=pull_after_1000_bytes)
    assert (out / download.PARTIAL).exists() and not (out / "meta.json").exists()
    result = download.download_logs(dived, out, resume=True)
    assert result.images == agent_of(dived).logs()
    assert result.stats["resumed_bytes"] >= 2048 + 1000


def test_erase_only_after_the_folder_is_on_disk(tmp_path, firmware):
    with Link.open(fast_url(firmware)) as link:
        link.connect()
        dive_and_surface(link)
        logs = agent_of(link).logs()
        result = download.download_logs(link, tmp_path / "d", erase=True)
        assert result.erased and result.images == logs
        assert read_log_folder(tmp_path / "d").images["ram.bin"] == logs[2]
        assert agent_of(link).logs()[1] == b"\xff" * 2048
        with pytest.raises(DownloadError, match="holds no logs"):
            download.download_logs(link, tmp_path / "again")


def test_resume_after_a_new_dive_does_not_splice_two_dives(tmp_path, firmware):
    out = tmp_path / "dive"

    class CablePulled(Exception):
        pass

    def pull(p):
        if p.log_id == 1 and p.received_bytes >= 900:
            raise CablePulled

    with Link.open(fast_url(firmware)) as link:
        link.connect()
        dive_and_surface(link, duration_s=4.0)
        first = agent_of(link).logs()
        with pytest.raises(CablePulled):
            download.download_logs(link, out, on_progress=pull)
        dive_and_surface(link, duration_s=4.0)  # the same sizes, other samples
        second = agent_of(link).logs()
        assert second[1] != first[1] and len(second[1]) == len(first[1])
        result = download.download_logs(link, out, resume=True)
        assert result.images == second
