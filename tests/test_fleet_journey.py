"""A lab's fleet from one laptop, as a user runs it: `sim serve --agents` on real ptys in
another process, then `ada-ground fleet` status -> params set -> dive upload -> start ->
download-logs (one agent's link killed mid-download, then resumed) -> `analyse report`.

Parametrised over the kinds of agent in the fleet: 8 simulated agents, and 6 simulated
with 2 running ADA's firmware built for the host (SITL, ``sim serve --firmware sitl``).
"""

from __future__ import annotations

import json
import os
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ada_ground.logfolder import read_log_folder
from ada_ground.station import dive as dive_ops
from ada_ground.station.download import PARTIAL
from ada_ground.station.fleet.members import FleetSpec, load_fleet_file
from ada_ground.station.fleet.pool import Options, open_fleet
from firmware_protocol import fleetfolder
from firmware_protocol.dive import DiveState
from tests._ground import cli

KINDS = {  # kind -> sim serve calls: (extra options, number of agents)
    "sim": [((), 8)],
    "sim+sitl": [((), 6), (("--firmware", "sitl", "--seed", "100"), 2)],
}
PLAN = """name = "fleet-hold"
description = "the fleet test's short hold"
duration_s = 16.0

[profile]
kind = "hold"
depth_m = 0.2

[controller]
kind = "affl"
"""
LINE = re.compile(r"^agent (\d+)\s+serial (0x[0-9a-f]+)\s+\S+\s+pty (\S+)$")
KILL_AFTER_BYTES = 11_000  # connect, clock, parameters ~6.3 kB; the logs ~8 kB more


def _serve(extra: tuple[str, ...], n: int, env: dict[str, str]) -> tuple[subprocess.Popen,
                                                                          list[tuple]]:
    proc = subprocess.Popen([sys.executable, "-m", "ada_ground.cli.main", "sim", "serve",
                             "--agents", str(n), "--pty", "--flash", "", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    agents: list[tuple[int, str]] = []
    end = time.monotonic() + 120.0
    while len(agents) < n:
        if time.monotonic() > end or proc.poll() is not None:
            proc.kill()
            raise AssertionError(f"sim serve did not start: {proc.stderr.read()}")
        try:
            m = LINE.match(lines.get(timeout=1.0).strip())
        except queue.Empty:
            continue
        if m:
            agents.append((int(m.group(2), 16), m.group(3)))
    return proc, agents


@pytest.fixture(params=list(KINDS))
def fleet_served(request, tmp_path):
    env = {**os.environ, "XDG_STATE_HOME": str(tmp_path / "state")}
    procs, agents = [], []
    try:
        for extra, n in KINDS[request.param]:
            proc, found = _serve(extra, n, env)
            procs.append(proc)
            agents += found
        yield agents
    finally:
        for proc in procs:
            proc.terminate()
            proc.wait(timeout=10)


def _fleet_file(path: Path, agents: list[tuple[int, str]], *, override: int,
                killed: int | None = None) -> Path:
    """Agents a0.. by serial; the ports listed in reverse (names follow the serials);
    ``killed``'s port goes through a fault wire that dies mid-download."""
    ports = [p for i, (_, p) in enumerate(agents) if i != killed][::-1]
    lines = ["ports = [" + ", ".join(f'"{p}"' for p in ports) + "]"]
    for i, (serial, port) in enumerate(agents):
        lines += ["", f"[agents.a{i}]", f"serial = {serial:#x}"]
        if i == override:
            lines.append("params = { CTRL_LAMBDA = 1.2 }")
        if i == killed:
            lines.append(f'port = "{port}?faults=disconnect_after={KILL_AFTER_BYTES}"')
    path.write_text("\n".join(lines) + "\n")
    return path


def _wait_surfaced(agents: list[tuple[int, str]], timeout_s: float) -> None:
    with open_fleet([p for _, p in agents], FleetSpec(), Options()) as fleet:
        out = fleet.each(lambda a: dive_ops.wait_for_state(a.link, DiveState.SURFACED,
                                                           timeout_s))
    assert all(o.ok for o in out), [o.error for o in out]


def test_a_fleet_dives_together_and_its_logs_survive_a_dead_link(fleet_served, tmp_path,
                                                                  capsys):
    agents = fleet_served
    n = len(agents)
    f1 = _fleet_file(tmp_path / "lab.toml", agents, override=3)
    plan = tmp_path / "fleet-hold.toml"
    plan.write_text(PLAN)

    written = tmp_path / "found.toml"  # a first look, by PORT: a fleet file of who is there
    code, out, err = cli(capsys, "fleet", "status", *[p for _, p in agents], "--write-fleet",
                         str(written))
    assert code == 0, err
    found = load_fleet_file(written)
    assert sorted(m.serial for m in found.members) == sorted(s for s, _ in agents)
    assert sorted(found.ports) == sorted(p for _, p in agents)

    code, out, err = cli(capsys, "fleet", "status", "--fleet", str(f1))
    assert code == 0, err
    for i, (serial, _) in enumerate(agents):  # each name follows its serial number
        row = next(line for line in out.splitlines() if line.startswith(f"a{i} "))
        assert f"{serial:#010x}" in row and " idle " in row and "ok:" in row

    code, out, err = cli(capsys, "fleet", "params", "set", "ACT_STEP_RATE", "20000",
                         "--fleet", str(f1))
    assert code == 0, err
    assert f"params set ACT_STEP_RATE: {n} agents read back equal" in out
    assert "CTRL_LAMBDA 0.8 -> 1.2" in next(x for x in out.splitlines() if x.startswith("a3 "))

    code, out, err = cli(capsys, "fleet", "dive", "upload", str(plan), "--fleet", str(f1))
    assert code == 0, err
    assert f"{n} agents read back equal" in out
    code, out, err = cli(capsys, "fleet", "params", "diff", "--fleet", str(f1))
    assert code == 0, err
    lam = next(x for x in out.splitlines() if x.startswith("CTRL_LAMBDA"))
    assert "a3=1.2" in lam and "a0=0.8" in lam  # the override survived the plan
    assert "1 parameters differ" in out

    code, out, err = cli(capsys, "fleet", "dive", "start", "--fleet", str(f1))
    assert code == 0, err
    m = re.search(r"START sent to (\d+) agents within ([\d.]+) ms; their DIVING heartbeats "
                  r"arrived within ([\d.]+) ms", out)
    assert m and int(m.group(1)) == n, out
    assert float(m.group(2)) < 5.0 and float(m.group(3)) <= 100.0
    _wait_surfaced(agents, 40.0)

    # one agent's link dies mid-download: the others finish, its partial state stays
    killed = 5
    f2 = _fleet_file(tmp_path / "lab-cable-pulled.toml", agents, override=3, killed=killed)
    dive_dir = tmp_path / "dive1"
    code, out, err = cli(capsys, "fleet", "download-logs", "--out", str(dive_dir),
                         "--fleet", str(f2))
    assert code == 2 and "download-logs: 1 of 8 agents failed (a5)" in err, (out, err)
    assert "--resume" in err
    for i in range(n):
        folder = dive_dir / f"a{i}"
        if i == killed:
            assert not (folder / "meta.json").exists()
            partial = json.loads((folder / PARTIAL).read_text())
            got = sum(len(t["slots"]) for t in partial["logs"].values())
            assert got > 0, "the link died before the download began"
        else:
            assert read_log_folder(folder).meta["source"] == "device"

    code, out, err = cli(capsys, "fleet", "download-logs", "--out", str(dive_dir),
                         "--resume", "--fleet", str(f1))
    assert code == 0, err
    assert sum("already complete" in x for x in out.splitlines()) == n - 1
    resumed = read_log_folder(dive_dir / f"a{killed}")
    assert resumed.meta["download"]["resumed_bytes"] > 0
    doc = fleetfolder.load((dive_dir / fleetfolder.FLEET_JSON).read_bytes())
    assert sorted(doc["agents"]) == sorted(f"a{i}" for i in range(n))
    assert all(e["dive_start_ms"] and e["clock_samples"] >= 2 for e in doc["agents"].values())
    spread_ms = doc["dive_start_spread_ms"]
    assert spread_ms is not None and 0.0 <= spread_ms <= 100.0
    assert f"dive start spread by the agents' own clocks: {spread_ms:.1f} ms" in out

    report = tmp_path / "report"
    code, out, err = cli(capsys, "analyse", "report", str(dive_dir), "--out", str(report))
    assert code == 0, err
    metrics = json.loads((report / "metrics.json").read_text())
    assert len(metrics["trials"]) == n
    (fleet,) = metrics["fleets"]
    assert fleet["aligned_by"] == "agent clocks" and len(fleet["per_agent"]) == n
    assert fleet["start_spread_ms"] == pytest.approx(spread_ms, abs=1e-6)
    assert 0.0 < fleet["steady_spread_m"] < 0.1  # built differently, they hold apart a little
    assert 'id="fleet-dive1"' in (report / "report.html").read_text()
