"""The reliability figures of issue 6, each measured here (docs/reliability.md, "Figures").

Seeded and bounded in time. Where the wire timing is not the point, the cores are
joined by SessionPair with the FaultInjector between them (simulated time); the CLI
figures run the real `ada-ground` over TCP to a served simulated agent, the kill -9
figure a real subprocess. Each test prints one ``FIGURE`` line (``pytest -s``).
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link import logops, ops
from ada_ground.link.codec import Codec
from ada_ground.link.faults import WireFaults
from ada_ground.link.flash import AgentStore, MemoryFlash, SigningState
from ada_ground.link.responder import Responder
from ada_ground.link.session import Session
from ada_ground.logfolder import read_log_folder
from ada_ground.station import download
from ada_ground.testing.pair import SessionPair
from firmware_protocol import logfolder as lf
from firmware_protocol.mavlink import float32_equal
from tests._ground import FIRMWARES, cli, dived_agent, endpoint, held, served_dived_agent
from tests.test_signing import KEY, T0

RATES = "corrupt=0.01,frame_drop=0.05"  # 1 % of bytes corrupted, 5 % of frames lost
ROOT = Path(__file__).parents[1]


def figure(text: str) -> None:
    """One measured figure, for docs/reliability.md."""
    print(f"\nFIGURE {text}")


# --- cores over the faulty in-memory wire ------------------------------------------------
# The SITL runs a reduced count of each figure (the same seeds, fewer of them).
RUNS = {"python": 1.0, "sitl": 0.2}


def runs_of(n: int, firmware: str) -> int:
    return max(1, round(n * RUNS[firmware]))


def faulty_pair(personality: str, seed: int, duration_s: float = 20.0,
                firmware: str = "python") -> SessionPair:
    """A dived agent (a copy, so every run starts alike) behind the faulty wire."""
    agent = dived_agent(personality, duration_s, firmware)
    ep = agent if firmware == "sitl" else Responder(agent, build="paper", uid=7)
    return SessionPair(Session(), ep, WireFaults(f"{RATES},seed={seed}"))


def download_all(pair: SessionPair) -> dict[int, bytes] | str:
    """Every log through the ops, or the reason it failed."""
    listing = pair.run_op(logops.LogList(pair.ground), 60.0)
    if not listing.done:
        return f"list: {listing.error}"
    out: dict[int, bytes] = {}
    for info in listing.result():
        t = logops.LogTransfer(info.log_id, info.size_bytes)
        op = pair.run_op(logops.LogDownload(pair.ground, t), 300.0)
        if not op.done:
            return f"log {info.log_id}: {op.error}"
        out[info.log_id] = t.data()
    return out


@pytest.mark.timeout(120)
@pytest.mark.parametrize("personality", ["paper", "ada-affl-2017"])
def test_download_at_1pc_corruption_and_5pc_frame_loss_is_bit_exact(personality, firmware):
    runs = runs_of(50, firmware)
    seeds = range(1000, 1000 + runs)
    started = time.monotonic()
    failures, crc, lost, retries = [], 0, 0, 0
    for seed in seeds:
        pair = faulty_pair(personality, seed, firmware=firmware)
        got = download_all(pair)
        if got != held(pair.agent).logs():
            failures.append((seed, got if isinstance(got, str) else "bytes differ"))
        crc += pair.ground.stats.crc_errors
        lost += pair.ground.stats.frames_lost
        retries += pair.ground.retries
    elapsed = time.monotonic() - started
    figure(f"download {personality} ({firmware}) {RATES}: {runs - len(failures)}/{runs} "
           "bit-exact, "
           f"{crc / runs:.0f} CRC errors, {lost / runs:.0f} frames lost, "
           f"{retries / runs:.1f} re-requests per run, {elapsed:.1f} s")
    assert failures == []
    assert crc > 0 and lost > 0


@pytest.mark.timeout(60)
def test_signed_download_at_the_same_rates_is_bit_exact(firmware):
    """Signing adds 13 bytes the CRC does not cover: a flipped bit there loses the frame
    (bad signature), and must not lock the stream out (codec's timestamp guard)."""
    runs, failures, bad_sigs = runs_of(30, firmware), [], 0
    started = time.monotonic()
    for seed in range(2000, 2000 + runs):
        if firmware == "sitl":  # keyed by its own SETUP_SIGNING, before the faulty wire
            ep = agent = dived_agent("paper", 20.0, firmware)
            ep.receive_data(Codec(255, 190).pack(
                mavlink.MAVLink_setup_signing_message(1, 1, list(KEY), T0)))
            assert ep.signing
        else:
            flash = MemoryFlash()
            AgentStore(flash).save_signing(SigningState(KEY, T0))
            agent = dived_agent("paper", 20.0)
            ep = Responder(agent, flash=flash, build="paper", uid=7)
        pair = SessionPair(Session(), ep, WireFaults(f"{RATES},seed={seed}"))
        pair.ground.setup_signing(KEY, T0 + 1)
        got = download_all(pair)
        if got != agent.logs():
            failures.append((seed, got if isinstance(got, str) else "bytes differ"))
        agent_bad = (pair.agent.stats.bad_signatures if firmware == "python"
                     else pair.agent.io.bad_signatures)
        bad_sigs += pair.ground.stats.bad_signatures + agent_bad
    figure(f"signed download ({firmware}) {RATES}: {runs - len(failures)}/{runs} bit-exact, "
           f"{bad_sigs / runs:.0f} frames with a damaged signature per run, "
           f"{time.monotonic() - started:.1f} s")
    assert failures == [] and bad_sigs > 0


@pytest.mark.timeout(60)
def test_param_set_at_the_same_rates_is_done_only_when_the_agent_holds_the_value(firmware):
    done = failed = 0
    rng = random.Random(7)
    started = time.monotonic()
    runs = runs_of(200, firmware)
    for seed in range(runs):
        ep = endpoint(firmware, seed=1)
        agent = held(ep)
        pair = SessionPair(Session(), ep, WireFaults(f"{RATES},seed={seed}"))
        value = round(rng.uniform(0.1, 4.0), 3)
        op = pair.run_op(ops.ParamWrite(pair.ground, "CTRL_LAMBDA", value), 10.0)
        holds = float32_equal(agent.params["CTRL_LAMBDA"], value)
        if op.done:
            done += 1
            assert holds, f"seed {seed}: reported done but the agent holds " \
                          f"{agent.params['CTRL_LAMBDA']}"
        else:
            failed += 1
            assert op.error and "not confirmed" in op.error
    figure(f"param set core ({firmware}) {RATES}: {runs} runs, {done} confirmed (all held "
           f"by the agent), {failed} reported failed, 0 wrong, "
           f"{time.monotonic() - started:.1f} s")
    assert done > runs // 2 and failed > 0


# --- the real CLI over TCP to a served agent -----------------------------------------------
@pytest.fixture(scope="module", params=FIRMWARES)
def served(request):
    """A dived simulated agent on 127.0.0.1 (speed 40, no pacing); its logs."""
    with served_dived_agent(seed=11, baud=0, dive_s=30.0, timeout_s=40.0,
                            firmware=request.param) as agent:
        yield agent


@pytest.fixture()
def clean_env(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))  # no default key
    monkeypatch.delenv("ADA_KEY", raising=False)


def snapshot(root: Path) -> dict[str, tuple[str, int, int]]:
    """sha256, mtime (ns) and inode of every file under ``root``."""
    return {str(p.relative_to(root)): (hashlib.sha256(p.read_bytes()).hexdigest(),
                                       p.stat().st_mtime_ns, p.stat().st_ino)
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.timeout(120)
@pytest.mark.parametrize("cut_after", [1_500, 6_000, 11_000])
def test_cable_pulled_mid_download_then_resume_is_bit_exact_and_touches_nothing_else(
        served, clean_env, capsys, tmp_path, cut_after):
    url, responder = served
    logs = held(responder).logs()
    earlier = tmp_path / "earlier-dive"  # a download from before, and a user's note
    assert cli(capsys, "download-logs", url, "--out", str(earlier))[0] == 0
    out = tmp_path / "dive"
    out.mkdir()
    (out / "notes.txt").write_text("dive 2, harbour\n")
    before = snapshot(tmp_path)
    code, _, err = cli(capsys, "download-logs", f"{url}?faults=disconnect_after={cut_after}",
                       "--out", str(out))
    assert code == 2 and "disconnected" in err, err
    assert not (out / lf.META).exists()
    code, stdout, err = cli(capsys, "download-logs", url, "--out", str(out), "--resume")
    assert code == 0, err
    folder = read_log_folder(out)
    assert folder.images[lf.EEPROM_BIN] == logs[1] and folder.images[lf.RAM_BIN] == logs[2]
    after = snapshot(tmp_path)
    assert {k: after[k] for k in before} == before  # no earlier file touched
    assert not (out / download.PARTIAL).exists()
    resumed = json.loads((out / lf.META).read_text())["download"]["resumed_bytes"]
    figure(f"cable pulled after {cut_after} bytes: resume bit-exact, {resumed} bytes "
           f"resumed, {len(before)} earlier files unchanged")


@pytest.mark.timeout(150)
def test_param_set_cli_at_the_same_rates_never_claims_what_the_agent_does_not_hold(
        served, clean_env, capsys):
    url, responder = served
    rng = random.Random(3)
    done = failed = 0
    started = time.monotonic()
    for seed in range(6):
        value = round(rng.uniform(0.1, 4.0), 2)
        code, out, err = cli(capsys, "params", "set", "CTRL_LAMBDA", str(value), "--port",
                             f"{url}?faults={RATES},seed={seed}", "--timeout", "10")
        holds = float32_equal(held(responder).params["CTRL_LAMBDA"], value)
        if code == 0:
            done += 1
            assert holds and out == f"CTRL_LAMBDA {value:g}\n"
        else:
            failed += 1
            assert code == 2 and err.startswith("ada-ground: ") and out == ""
    figure(f"params set CLI {RATES}: 6 runs, {done} exit 0 (read back equal), {failed} "
           f"exit 2, 0 wrong, {time.monotonic() - started:.1f} s")
    # both outcomes are shown deterministically by the core figure above; here a run of
    # six failures (p ~ 2 % at these rates) would be slow luck, not a wrong result


@pytest.mark.timeout(120)
def test_link_statistics_under_faults_are_in_meta_json_and_shown_by_connect(
        served, clean_env, capsys, tmp_path):
    url, _ = served
    faulty = f"{url}?faults={RATES},seed=5"
    code, out, err = cli(capsys, "download-logs", faulty, "--out", str(tmp_path / "d"),
                         "--timeout", "10")
    assert code == 0, err
    stats = json.loads((tmp_path / "d" / lf.META).read_text())["download"]
    link = stats["link"]
    assert link["crc_errors"] > 0 and link["seq_gaps"] > 0 and stats["retries"] > 0
    assert link["retries"] >= stats["retries"]
    code, out, err = cli(capsys, "connect", faulty, "--duration", "3", "--timeout", "10")
    assert code == 0, err
    shown = re.findall(r"errors\s+(\d+) CRC, (\d+) gaps", out)
    assert shown and int(shown[-1][0]) > 0 and int(shown[-1][1]) > 0
    assert re.search(r"retries\s+\d+", out)
    figure(f"link stats {RATES}: meta.json crc_errors={link['crc_errors']} "
           f"seq_gaps={link['seq_gaps']} frames_lost={link['frames_lost']} "
           f"retries={stats['retries']}; connect (3 s) shows {shown[-1][0]} CRC, "
           f"{shown[-1][1]} gaps")


# --- kill -9 of a real ground-station process --------------------------------------------
@pytest.fixture(scope="module")
def paced():
    """A dived agent on 127.0.0.1 paced at 57600 baud, so a download lasts seconds."""
    with served_dived_agent(seed=12, baud=57600, dive_s=40.0, timeout_s=60.0) as agent:
        yield agent


def _ground(url: str, out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "XDG_CONFIG_HOME": str(out.parent / "config")}
    env.pop("ADA_KEY", None)
    return subprocess.Popen([sys.executable, "-m", "ada_ground.cli.main", "download-logs",
                             url, "--out", str(out), "--timeout", "20", *extra],
                            cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _no_partial_file_under_a_final_name(out: Path, logs: dict[int, bytes]) -> str:
    """What the killed run left: 'nothing', 'partial state', 'some files' or 'complete'."""
    if (out / lf.META).exists():
        folder = read_log_folder(out)  # checks every sha256
        assert folder.images[lf.EEPROM_BIN] == logs[1]
        return "complete"
    finals = [out / n for n in (lf.EEPROM_BIN, lf.RAM_BIN) if (out / n).exists()]
    for p in finals:
        assert p.read_bytes() == logs[1 if p.name == lf.EEPROM_BIN else 2], p.name
    for name in (lf.RECORDS_2HZ, lf.SAMPLES_40HZ):
        if (out / name).exists():
            pq.read_table(out / name)  # whole, or it would not be there
            finals.append(out / name)
    if (out / download.PARTIAL).exists():
        json.loads((out / download.PARTIAL).read_text())
        return "partial state" if not finals else "some files"
    return "some files" if finals else "nothing"


def _watch(proc: subprocess.Popen, out: Path, until: str, timeout_s: float = 60.0) -> float:
    """Seconds until ``out/until`` exists (or the process ended)."""
    t0 = time.monotonic()
    while not (out / until).exists() and proc.poll() is None:
        assert time.monotonic() - t0 < timeout_s
        time.sleep(0.01)
    return time.monotonic() - t0


@pytest.mark.timeout(170)
def test_kill_9_of_the_ground_station_leaves_no_partial_file_and_the_next_run_finishes(
        paced, tmp_path, clean_env, capsys):
    url, responder = paced
    logs = responder.agent.logs()
    full = _ground(url, tmp_path / "full")  # when does the transfer start, how long is it
    first_save_s = _watch(full, tmp_path / "full", download.PARTIAL)
    transfer_s = _watch(full, tmp_path / "full", lf.META)
    assert full.wait(60) == 0
    rng = random.Random(2026)
    moments = [0.0] + sorted(round(rng.uniform(lo, hi) * transfer_s, 2)  # 3 near the end,
                             for lo, hi in [(0.0, 0.8)] * 3 + [(0.85, 1.1)] * 3)  # as it writes
    left = []
    for i, at_s in enumerate(moments):
        out = tmp_path / f"kill{i}"
        proc = _ground(url, out)
        if i:  # the first one is killed while it starts; the others once saving began
            _watch(proc, out, download.PARTIAL)
        time.sleep(at_s)
        ended = proc.poll()  # a run that ended by itself must have succeeded
        assert ended in (None, 0), proc.stderr.read().decode() if proc.stderr else ended
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        state = _no_partial_file_under_a_final_name(out, logs) if out.exists() else "nothing"
        left.append(f"{at_s:g}s:{state}")
        code, _, err = cli(capsys, "download-logs", url, "--out", str(out), "--resume")
        if state == "complete":
            assert code == 2 and "already holds a complete log folder" in err
        else:
            assert code == 0, err
        folder = read_log_folder(out)
        assert folder.images[lf.EEPROM_BIN] == logs[1] and folder.images[lf.RAM_BIN] == logs[2]
    figure(f"kill -9 at {len(moments)} seeded moments (s after the first partial save of a "
           f"{transfer_s:.1f} s transfer, which starts {first_save_s:.1f} s after launch): "
           f"{', '.join(left)}; every next run finished bit-exact")
