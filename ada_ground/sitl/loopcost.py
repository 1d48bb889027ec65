"""Instructions per 40 Hz period of the firmware, counted on two builds of it playing the
same recorded session (:mod:`ada_ground.sitl.looptrace`):

- the host build (the SITL library, g++ -O2, x86-64) under ``valgrind --tool=callgrind``,
  which counts only inside the firmware's calls (``--toggle-collect=sitl_*``) and dumps
  the count at the end of every period;
- the ARM build (arm-none-eabi-gcc for the Teensy's Cortex-M4, soft float) on QEMU's
  mps2-an386 under ``-icount shift=0``, where one executed instruction is 1 ns of the
  board's clock, so its 25 MHz timer counts 40 instructions a tick (checked by
  tests/test_firmware_qemu.py).

Both players (``firmware/tools/replay_host.cpp``, ``replay_qemu.cpp``) check that the
firmware sent the recorded bytes and ended in the recorded state.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from ada_ground.sitl import armbuild as ab
from ada_ground.sitl.build import FLAGS, LIBS, library_path
from ada_ground.sitl.errors import SitlError
from ada_ground.sitl.looptrace import Trace
from ada_ground.sitl.qemu import INSNS_PER_TICK_ICOUNT, QemuBoard

VALGRIND = "valgrind"
_FIRMWARE_CALLS = ("sitl_step", "sitl_write", "sitl_read")
_REPLAY = re.compile(r"REPLAY ok=(\d) periods=(\d+) loops=(\d+) bytes=(\d+) crc=(\d+) "
                     r"state=(\d+)(?: error=(.*))?")


class ReplayError(SitlError):
    """A player did not reproduce the recorded session (or could not run)."""


@dataclass(frozen=True)
class Counts:
    """Instructions of each period of a trace on one build."""

    build: str
    per_period: tuple[int, ...]


def _check_replay(text: str, trace: Trace, build: str) -> None:
    m = _REPLAY.search(text)
    if m is None:
        raise ReplayError(f"{build} replay printed no result:\n{text[-1500:]}")
    if m.group(1) != "1":
        raise ReplayError(f"{build} replay: {m.group(7)} ({m.group(0)}; recorded "
                          f"loops={trace.loops} crc={trace.crc_out})")


# --- host ---------------------------------------------------------------------------------
def host_player() -> Path:
    """``replay_host`` linked against the SITL library (built on first use, cached)."""
    lib = library_path()
    tools = ab.fw("tools")
    src = [tools / "replay.cpp", tools / "replay_host.cpp"]
    h = hashlib.sha256(str(lib).encode())
    for f in (*src, tools / "replay.h", ab.fw("sitl") / "sitl.h"):
        h.update(f.read_bytes())
    out = ab.cache_dir() / f"replay-host-{h.hexdigest()[:20]}" / "replay_host"
    if out.is_file():
        return out
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        raise ReplayError("no host C++ compiler (g++) for the loop-cost player")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f"replay_host.tmp-{os.getpid()}")
    flags = [f for f in FLAGS if f not in ("-shared", "-fPIC")]
    cmd = [cxx, *flags, f"-I{ab.fw('sitl')}", f"-I{tools}", *map(str, src),
           str(lib), f"-Wl,-rpath,{lib.parent}", *LIBS, "-o", str(tmp)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise ReplayError(f"building the host loop-cost player failed: {done.stderr[-500:]}")
    os.replace(tmp, out)
    return out


def count_host(trace: Trace, work: Path) -> Counts:
    """Per-period instructions of the host build, by callgrind."""
    valgrind = ab.require_tool(VALGRIND, ("valgrind",))
    work.mkdir(parents=True, exist_ok=True)
    path = work / f"{trace.scenario.name}.trace"
    path.write_bytes(trace.data)
    dumps = work / f"callgrind-{trace.scenario.name}"
    shutil.rmtree(dumps, ignore_errors=True)
    dumps.mkdir()
    cmd = [valgrind, "--tool=callgrind", "--collect-atstart=no",
           *(f"--toggle-collect={f}" for f in _FIRMWARE_CALLS), "--dump-instr=no",
           "--dump-line=no", f"--callgrind-out-file={dumps / 'cg.out'}",
           str(host_player()), str(path)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    _check_replay(done.stdout, trace, "host")
    per: dict[int, int] = {}
    for f in dumps.glob("cg.out.*"):
        text = f.read_text()
        m = re.search(r"Trigger: Client Request: period (\d+) state", text)
        s = re.search(r"^summary: (\d+)", text, re.M)
        if m:
            per[int(m.group(1))] = int(s.group(1)) if s else 0
    if len(per) != len(trace.states):
        raise ReplayError(f"callgrind dumped {len(per)} periods of {len(trace.states)}")
    return Counts("host x86-64 (g++ -O2, callgrind)", tuple(per[k] for k in range(len(per))))


# --- ARM ----------------------------------------------------------------------------------
def _trace_source(trace_file: Path) -> Path:
    """A source that links the trace into flash as ``ada_trace`` .. ``ada_trace_end``."""
    src = trace_file.with_suffix(".cpp")
    text = (
        "// Generated by ada_ground/sitl/loopcost.py: the loop-cost trace in flash.\n"
        'asm(".section .rodata.ada_trace,\\"a\\"\\n.balign 4\\n.global ada_trace\\n'
        f'ada_trace:\\n.incbin \\"{trace_file}\\"\\n.global ada_trace_end\\n'
        'ada_trace_end:\\n.previous\\n");\n'
    )
    src.write_text(text)
    return src


#: The replay's code generation: Teensyduino's without -fsingle-precision-constant. With
#: it the core's double literals become float and the ARM build computes other values
#: than the host build (the sine profile's within seconds: see
#: tests/test_firmware_loopcost.py), so the replay would leave the recorded path.
#: Double constants cost more soft-float work, not less.
REPLAY_CPU_FLAGS = tuple(f for f in ab.CPU_FLAGS if f != "-fsingle-precision-constant")


def qemu_replay_build(trace_file: Path,
                      cpu_flags: tuple[str, ...] = REPLAY_CPU_FLAGS) -> ab.ArmBuild:
    """Core + the SITL's HAL + the player, for the emulated board, with the trace."""
    gen = ab.generated_dir()
    tools = ab.fw("tools")
    sitl = ab.fw("sitl")
    board = ("startup.cpp", "console.cpp", "board.cpp")
    return ab.ArmBuild(
        name="qemu-replay",
        sources=(*ab.core_sources(), sitl / "sitl.cpp", tools / "replay.cpp",
                 tools / "replay_qemu.cpp", *(ab.fw("qemu") / s for s in board),
                 _trace_source(trace_file)),
        include_dirs=(tools / "arm_shim", *map(ab.fw, ("qemu", "teensy", "core", "hal")), sitl,
                      tools, gen, gen / "mavlink"),
        headers=(trace_file,),
        linker_script=ab.fw("qemu") / "mps2_an386.ld",
        cpu_flags=cpu_flags,
    )


def count_arm(trace: Trace, work: Path, timeout_s: float = 300.0,
              cpu_flags: tuple[str, ...] = REPLAY_CPU_FLAGS) -> Counts:
    """Per-period instructions of the ARM build on the emulated Cortex-M4 (icount)."""
    work.mkdir(parents=True, exist_ok=True)
    path = ab.cache_dir() / "traces" / f"{hashlib.sha256(trace.data).hexdigest()[:20]}.trace"
    if not path.is_file():  # by content: the same session is built once
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(trace.data)
    elf = ab.build_elf(qemu_replay_build(path, cpu_flags))
    console = work / f"qemu-{trace.scenario.name}.txt"
    with QemuBoard(elf, console, icount=True) as board:
        deadline = time.monotonic() + timeout_s
        while not re.search(r"^REPLAY .*\n", board.console(), re.M) \
                and time.monotonic() < deadline:
            if board.proc is not None and board.proc.poll() is not None:
                break
            time.sleep(0.2)
        text = board.console()
    if "FAULT" in text:
        raise ReplayError("ARM replay faulted: " + text[text.index("FAULT"):][:300])
    _check_replay(text, trace, "ARM")
    rows = [tuple(map(int, r)) for r in re.findall(r"^P (\d+) (\d+) (\d+)$", text, re.M)]
    if len(rows) != len(trace.states):
        raise ReplayError(f"the ARM replay reported {len(rows)} periods of "
                          f"{len(trace.states)}")
    return Counts("ARM Cortex-M4 (arm-none-eabi-gcc -O2, soft float, QEMU icount)",
                  tuple(t * INSNS_PER_TICK_ICOUNT for _, _, t in rows))
