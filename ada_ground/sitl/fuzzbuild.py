"""Host builds of firmware code under AddressSanitizer and UndefinedBehaviorSanitizer
(Debian's clang): libFuzzer targets (``firmware/fuzz/``) and host checks of board code
(``firmware/tools/*_check.cpp``). Cached like the ARM builds."""

from __future__ import annotations

import hashlib
import subprocess
from dataclasses import dataclass
from pathlib import Path

from ada_ground.sitl.armbuild import FirmwareBuildError, cache_dir, compile_into, fw, require_tool

CLANG = "clang++"
CLANG_APT_PACKAGES = ("clang", "libclang-rt-14-dev")

SANITIZE = "-fsanitize=address,undefined"
HOST_FLAGS = (
    "-std=c++17", "-O1", "-g", "-fno-omit-frame-pointer", "-fno-exceptions", "-fno-rtti",
    "-fno-sanitize-recover=all", "-Wall", "-Wextra",
)


def build_host(
    name: str,
    sources: tuple[Path, ...],
    include_dirs: tuple[Path, ...],
    *,
    fuzzer: bool = False,
    defines: tuple[str, ...] = (),
    link_flags: tuple[str, ...] = (),
) -> Path:
    """Compile ``sources`` with clang++ under ASan + UBSan (and libFuzzer's main when
    ``fuzzer``); return the executable, cached by a hash of every input."""
    cxx = require_tool(CLANG, CLANG_APT_PACKAGES)
    sanitize = SANITIZE + (",fuzzer" if fuzzer else "")
    flags = (*HOST_FLAGS, sanitize, *(f"-D{d}" for d in defines))
    h = hashlib.sha256("\0".join((name, *flags, *link_flags, *map(str, include_dirs))).encode())
    files = list(sources)
    for d in include_dirs:
        if d.is_dir():
            files.extend(sorted(p for p in d.rglob("*.h")))
    for f in files:
        h.update(str(f).encode() + b"\0" + f.read_bytes())
    out_dir = cache_dir() / f"host-{name}-{h.hexdigest()[:20]}"
    return compile_into(out_dir, name, f"host build {name}", lambda tmp: [
        cxx, *flags, *(f"-I{d}" for d in include_dirs), *map(str, sources),
        "-o", str(tmp / name), *link_flags])


# --- the firmware's libFuzzer targets -----------------------------------------------------

#: Each target is firmware/fuzz/<name>.cpp over the whole core and the fuzz HAL.
FUZZ_TARGETS = ("fuzz_link", "fuzz_memory")


def build_fuzzer(name: str) -> Path:
    from ada_ground.sitl import armbuild as ab

    gen = ab.generated_dir()
    sources = (*ab.core_sources(), fw("fuzz") / f"{name}.cpp", ab.fw("qemu") / "ms5803_stub.cpp",
               ab.fw("qemu") / "rack_stub.cpp")
    includes = (fw("fuzz"), ab.fw("qemu"), ab.fw("core"), ab.fw("hal"), gen, gen / "mavlink")
    return build_host(name, sources, includes, fuzzer=True, link_flags=("-lz",))


def _frames() -> list[bytes]:
    """Ground-station frames of every kind the firmware handles (pymavlink as the codec)."""
    from pymavlink.dialects.v20 import common as m

    mav = m.MAVLink(None, srcSystem=255, srcComponent=190)
    msgs = [
        m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3),
        m.MAVLink_param_request_list_message(1, 1),
        m.MAVLink_param_request_read_message(1, 1, b"CTRL_LAMBDA", -1),
        m.MAVLink_param_request_read_message(1, 1, b"", 20),
        m.MAVLink_param_set_message(1, 1, b"DIVE_DURATION", 1.0, 9),
        m.MAVLink_param_set_message(1, 1, b"SENS_OSR", 1024.0, 9),
        m.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, 300, 0, 0, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, 20, 0, 0, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, 520, 0, 1, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, 246, 0, 1, 0, 0, 0, 0, 0, 0),
        m.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF),
        m.MAVLink_log_request_data_message(1, 1, 1, 0, 0xFFFFFFFF),
        m.MAVLink_log_request_data_message(1, 1, 2, 90, 900),
        m.MAVLink_log_request_data_message(1, 1, 1, 4000, 90),
        m.MAVLink_log_request_end_message(1, 1),
        m.MAVLink_log_erase_message(1, 1),
        m.MAVLink_setup_signing_message(1, 1, bytes(range(32)), 10**12),
    ]
    return [msg.pack(mav) for msg in msgs]


def _signed_frames() -> bytes:
    """A key installed, then signed PARAM_SET and ARM (link id 0)."""
    from pymavlink.dialects.v20 import common as m

    key = bytes(range(32))
    mav = m.MAVLink(None, srcSystem=255, srcComponent=190)
    out = m.MAVLink_setup_signing_message(1, 1, key, 10**12).pack(mav)
    mav.signing.secret_key = key
    mav.signing.link_id = 0
    mav.signing.timestamp = 10**12 + 1000
    mav.signing.sign_outgoing = True
    out += m.MAVLink_param_set_message(1, 1, b"CTRL_LAMBDA", 0.9, 9).pack(mav)
    out += m.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav)
    return out


def _eeprom_images() -> list[bytes]:
    """Erased EEPROM, and the EEPROM images (v2 and v1) of a 2 s dive of the simulated
    agent in both personalities: what the ground station downloads from a real dive."""
    from ada_ground.sim.agent import SimAgent
    from firmware_protocol import DiveState

    images = [b"\xff" * 2048]
    for personality in ("paper", "ada-affl-2017"):
        agent = SimAgent(personality=personality, seed=1)
        agent.set_param("DIVE_DURATION", 2.0)
        agent.arm()
        agent.start_dive()
        for _ in range(40 * 30):
            if agent.step().state == DiveState.SURFACED:
                break
        images.append(bytes(agent.logs()[1]))
    return images


def _store_images() -> list[bytes]:
    """The persistent area (2 x 512 bytes) as the SITL firmware saved it: after
    parameter writes, and with a signing key installed too."""
    from pymavlink.dialects.v20 import common as m

    from ada_ground.sitl.agent import SitlAgent

    mav = m.MAVLink(None, srcSystem=255, srcComponent=190)
    writes = [m.MAVLink_param_set_message(1, 1, name, value, 9).pack(mav)
              for name, value in ((b"CTRL_LAMBDA", 0.9), (b"SENS_OSR", 1024.0),
                                  (b"DIVE_DURATION", 5.0))]
    images = []
    for frames in (writes, writes + [_signed_frames()]):
        agent = SitlAgent()
        for f in frames:
            agent.receive_data(f)
            for _ in range(4):
                agent.step()
                agent.data_to_send()
        images.append(agent.store_image())
    return images


def write_seeds(name: str, corpus: Path) -> int:
    """The seed corpus of ``name``: every frame alone, all in a row, a signed session,
    the log listing and downloads after a dive; (fuzz_memory) each EEPROM image with
    erased slots and with the slots of a real store, before the listing and downloads."""
    corpus.mkdir(parents=True, exist_ok=True)
    frames = _frames()
    listing = b"".join(frames[1:2] + frames[12:15] + frames[16:17])
    seeds: list[bytes] = []
    if name == "fuzz_link":
        for flags in (0x00, 0x01, 0x0E, 0x10):
            seeds += [bytes([flags]) + f for f in frames]
            seeds.append(bytes([flags]) + b"".join(frames))
        seeds.append(b"\x00" + _signed_frames() + listing)
        for flags in (0x20, 0x21, 0x2E):  # a dive, then the downloads
            seeds.append(bytes([flags]) + listing)
            seeds.append(bytes([flags]) + b"".join(frames[4:6]) + listing)
    else:
        stores = [b"\xff" * 1024, *_store_images()]
        for image in _eeprom_images():
            for store in stores:
                for flags in (0, 1, 2, 4, 5):
                    seeds.append(bytes([flags]) + image + store + listing)
    for i, s in enumerate(seeds):
        (corpus / f"seed-{i:03d}").write_bytes(s)
    return len(seeds)


@dataclass(frozen=True)
class FuzzRun:
    """One libFuzzer run: how many inputs it executed and whether it found a crash."""

    target: str
    runs: int
    seconds: float
    crashed: bool
    artifact: Path | None  # the crashing input, for a reproducer
    tail: str  # the last lines libFuzzer printed


def run_fuzzer(name: str, work: Path, *, runs: int = 0, max_time_s: int = 0,
               jobs: int = 1) -> FuzzRun:
    """Run target ``name`` from its seed corpus in ``work``; ``runs`` inputs (0: no limit)
    or ``max_time_s`` seconds. Crash inputs are written to ``work/crash-*``."""
    import re
    import time

    exe = build_fuzzer(name)
    corpus = work / f"{name}-corpus"
    if not corpus.is_dir() or not any(corpus.iterdir()):
        write_seeds(name, corpus)
    args = [str(exe), str(corpus), f"-artifact_prefix={work}/{name}-", "-max_len=8192",
            "-rss_limit_mb=1024", "-timeout=10", "-print_final_stats=1"]
    if runs:
        args.append(f"-runs={runs}")
    if max_time_s:
        args.append(f"-max_total_time={max_time_s}")
    if jobs > 1:
        args += [f"-fork={jobs}"]
    t0 = time.monotonic()
    proc = subprocess.run(args, capture_output=True, text=True, cwd=work)
    seconds = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    done = re.findall(r"stat::number_of_executed_units:\s*(\d+)", out)
    n = int(done[-1]) if done else 0
    artifacts = sorted(work.glob(f"{name}-crash-*")) + sorted(work.glob(f"{name}-leak-*")) + \
        sorted(work.glob(f"{name}-timeout-*")) + sorted(work.glob(f"{name}-oom-*"))
    return FuzzRun(name, n, seconds, proc.returncode != 0, artifacts[0] if artifacts else None,
                   "\n".join(out.strip().splitlines()[-25:]))


def main(argv: list[str]) -> int:
    """``python -m ada_ground.sitl.fuzzbuild [--runs N] [--jobs J] [TARGET ...]``: the
    targets side by side, up to J at a time, each its own libFuzzer process."""
    import argparse
    import tempfile
    from concurrent.futures import ThreadPoolExecutor

    ap = argparse.ArgumentParser(prog="python -m ada_ground.sitl.fuzzbuild")
    ap.add_argument("--runs", type=int, default=1_000_000, help="inputs per target")
    ap.add_argument("--jobs", type=int, default=1, help="targets run at once")
    ap.add_argument("--work", type=Path, default=None, help="corpus and crash folder")
    ap.add_argument("targets", nargs="*", default=list(FUZZ_TARGETS))
    a = ap.parse_args(argv)
    work = a.work or Path(tempfile.mkdtemp(prefix="ada-fuzz-"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        for t in a.targets:
            build_fuzzer(t)  # built one after the other, before the runs
        with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            runs = list(pool.map(lambda t: run_fuzzer(t, work, runs=a.runs), a.targets))
    except FirmwareBuildError as e:
        print(f"ada-ground: {e}")
        return 2
    for r in runs:
        print(f"{r.target}: {r.runs} inputs in {r.seconds:.0f} s, "
              f"{'CRASH ' + str(r.artifact) if r.crashed else 'no finding'}")
        if r.crashed:
            print(r.tail)
    print(f"corpus and artifacts: {work}")
    return 1 if any(r.crashed for r in runs) else 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
