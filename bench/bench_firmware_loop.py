"""Cost of the firmware's 40 Hz loop on the ARM build, as a ratio to the Teensy's budget.

The emulated Cortex-M4 (QEMU mps2-an386, ``-icount shift=0``: one executed instruction
= 1 ns of the board's clock, 40 per tick of its 25 MHz timer; checked by
tests/test_firmware_qemu.py) runs the real ARM firmware asleep between events, and
reports per 40 loops the worst 25 ms period: the control loop plus every service() call
in it (RX parsing, replies, telemetry, LOG_DATA, step pulses). Busy-waiting inside
delay_us (the step pulses' 2 + 2 us) is counted apart: on the Teensy it is time, not
instructions. Scenario: AFFL on (CTRL_KIND = 1), a 10 s dive with telemetry, then a
download of both logs through the real CLI (``download-logs``), which puts LOG_DATA in
flight. SPEC.md sends no telemetry during a transfer and refuses transfers while diving,
so the worst case is the worse of the two phases.

Budget: 25 ms x 72 MHz = 1.8 M cycles. The ratio printed is instructions / cycles: a
Cortex-M4 needs >= 1 cycle per instruction (more for loads, branches and flash wait
states at 72 MHz), so a ratio of r means at least r of the budget.

Run: .venv/bin/python bench/bench_firmware_loop.py   (exit 1 if the ratio exceeds 0.5)
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ada_ground.sitl.armbuild import build_elf, qemu_firmware_build
from ada_ground.sitl.qemu import INSNS_PER_TICK_ICOUNT, QemuBoard

BUDGET_CYCLES = 0.025 * 72e6
TICKS_PER_US = 25
TARGET_RATIO = 0.5
STATE_NAMES = {0: "idle", 1: "armed", 2: "diving", 3: "surfacing", 4: "surfaced"}


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    exe = Path(sys.executable).parent / "ada-ground"
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=300)


def main() -> int:
    elf = build_elf(qemu_firmware_build())
    work = Path(tempfile.mkdtemp(prefix="ada-loopcost-"))
    with QemuBoard(elf, work / "console.txt", icount=True) as board:
        url = board.url
        for args in (("params", "set", "CTRL_KIND", "1", "--port", url),
                     ("params", "set", "DIVE_DURATION", "10", "--port", url),
                     ("dive", "start", "--port", url, "--wait", "60")):
            done = cli(*args)
            if done.returncode != 0:
                print(f"bench: {' '.join(args[:2])}: {done.stderr.strip()}")
                return 2
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            if "surfaced" in cli("dive", "status", "--port", url).stdout.lower():
                break
            time.sleep(0.5)
        done = cli("download-logs", url, "--out", str(work / "logs"))
        if done.returncode != 0:
            print(f"bench: download-logs: {done.stderr.strip()}")
            return 2
        time.sleep(1.0)
        console = board.console()
    rows = [tuple(map(int, m)) for m in re.findall(
        r"state=(\d+) max_ticks=(\d+) sum_ticks=(\d+) delay_us=(\d+) stack=(\d+)", console)]
    if not rows:
        print("bench: the board reported no loop figures:\n" + console[-2000:])
        return 2
    worst: dict[int, tuple[int, int]] = {}
    for state, max_ticks, _sum, delay_us, _stack in rows:
        insns = (max_ticks - delay_us * TICKS_PER_US) * INSNS_PER_TICK_ICOUNT
        if insns > worst.get(state, (0, 0))[0]:
            worst[state] = (insns, delay_us)
    print(f"instructions per 25 ms period, worst of {40 * len(rows)} periods "
          f"(budget {BUDGET_CYCLES / 1e6:.1f} M cycles at 72 MHz):")
    for state in sorted(worst):
        insns, delay_us = worst[state]
        print(f"  {STATE_NAMES.get(state, state):>9}: {insns:>9,} instructions = "
              f"{insns / BUDGET_CYCLES:.3f} of the budget (+ {delay_us} us of step-pulse waits)")
    ratio = max(i for i, _ in worst.values()) / BUDGET_CYCLES
    stack = max(r[4] for r in rows)
    print(f"worst period / budget: {ratio:.3f} (target <= {TARGET_RATIO}); "
          f"stack high-water {stack} bytes")
    return 0 if ratio <= TARGET_RATIO else 1


if __name__ == "__main__":
    raise SystemExit(main())
