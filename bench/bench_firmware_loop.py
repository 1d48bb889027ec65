"""Cost of the firmware's 40 Hz loop against the Teensy 3.1's budget (25 ms x 72 MHz).

Each scenario is one recorded session of the SITL firmware through the ground's link
core (ada_ground/sitl/looptrace.py): parameters set, arm, a dive with telemetry at 10 Hz
and AFFL adaptation on, surfacing, then the download of both logs (LOG_DATA in flight)
at the wire's 115200 baud. The same trace is played into two builds of the firmware and
every 25 ms period counted (ada_ground/sitl/loopcost.py): the host build under
``valgrind --tool=callgrind``, the ARM build (Cortex-M4, soft float) on QEMU with
``-icount shift=0``. SPEC.md refuses log transfers while diving and sends no telemetry
during one, so "adaptation, telemetry and a transfer in flight" never share a period;
the bound that adds the worst period of each is printed too.

Printed ratios: ARM instructions / 1.8 M cycles (a Cortex-M4 needs >= 1 cycle per
instruction, more for loads, branches and flash wait states: the share of the budget is
at least this), and the period's timeline on the Teensy: instructions at 1 cycle each +
the MS5803's two busy-waited conversions + 4 us per step pulse, / 25 ms.
``--live`` adds the whole emulated board (its HAL, UART interrupts, fixed-pressure sensor
stub) dived through the real CLI over TCP.

Run: .venv/bin/python bench/bench_firmware_loop.py [--live]   (exit 1 over a target)
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ada_ground.sim.ms5803 import conversion_time_s
from ada_ground.sitl.errors import SitlError
from ada_ground.sitl.loopcost import Counts, count_arm, count_host
from ada_ground.sitl.looptrace import Trace, record, scenario
from firmware_protocol.dive import DiveState

CPU_HZ = 72e6
PERIOD_S = 0.025
BUDGET_CYCLES = PERIOD_S * CPU_HZ
STEP_PULSE_WAIT_S = 4e-6  # firmware/teensy/teensy_hal.cpp: 2 us high + 2 us low
TARGET_INSNS = 0.5  # of the cycle budget
TARGET_TIMELINE = 1.0  # the period must not overrun

SCENARIOS = (
    scenario("paper, hold (defaults)", {"DIVE_DURATION": 20.0}),
    scenario("paper, sine, heaviest settings", {
        "DIVE_DURATION": 30.0, "PROF_KIND": 1, "CTRL_FUZZ_N": 15, "ACT_STEP_RATE": 25000.0}),
    scenario("ada-affl-2017 (OSR 256)", {"DIVE_DURATION": 20.0}, personality="ada-affl-2017"),
)


def phases(t: Trace) -> dict[str, np.ndarray]:
    s, x = np.array(t.states), np.array(t.transfer)
    return {"diving": s == DiveState.DIVING, "surfacing": s == DiveState.SURFACING,
            "armed/homing": s == DiveState.ARMED, "log transfer": x,
            "other": ~x & ((s == DiveState.IDLE) | (s == DiveState.SURFACED))}


def timeline_s(t: Trace, insns: np.ndarray) -> np.ndarray:
    """Seconds of each period on the Teensy: instructions at 1 cycle, busy-waits."""
    conv = np.array([2 * conversion_time_s(o) if o else 0.0 for o in t.osr])
    return insns / CPU_HZ + conv + np.array(t.pulses) * STEP_PULSE_WAIT_S


def report(t: Trace, host: Counts, arm: Counts) -> tuple[float, float]:
    h, a = np.array(host.per_period), np.array(arm.per_period)
    tl = timeline_s(t, a)
    print(f"\n{t.scenario.name}: {len(a)} periods")
    print(f"  {'phase':<14} {'n':>5} {'host worst':>11} {'ARM worst':>10} {'ARM median':>10} "
          f"{'ARM/budget':>10} {'timeline/25ms':>13}")
    for name, m in phases(t).items():
        if m.any():
            print(f"  {name:<14} {m.sum():>5} {h[m].max():>11,} {a[m].max():>10,} "
                  f"{int(np.median(a[m])):>10,} {a[m].max() / BUDGET_CYCLES:>10.3f} "
                  f"{tl[m].max() / PERIOD_S:>13.3f}")
    ph = phases(t)
    both = a[ph["diving"]].max() + a[ph["log transfer"]].max()
    print(f"  worst dive period + worst transfer period (never together by SPEC.md): "
          f"{both:,} = {both / BUDGET_CYCLES:.3f} of the budget")
    print(f"  ARM / host instructions, all periods: {a.sum() / h.sum():.2f}")
    return a.max() / BUDGET_CYCLES, tl.max() / PERIOD_S


def live(work: Path) -> float:
    """The whole emulated board dived through the CLI: worst awake period while diving."""
    from ada_ground.sitl.armbuild import build_elf, qemu_firmware_build
    from ada_ground.sitl.qemu import INSNS_PER_TICK_ICOUNT, QemuBoard

    exe = Path(sys.executable).parent / "ada-ground"
    with QemuBoard(build_elf(qemu_firmware_build()), work / "live.txt", icount=True) as b:
        for args in (("params", "set", "DIVE_DURATION", "10"), ("dive", "start")):
            subprocess.run([str(exe), *args, "--port", b.url], check=True,
                           capture_output=True, timeout=120)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "state=4" not in b.console():
            time.sleep(0.5)
        text = b.console()
    rows = re.findall(r"state=(\d+) max_ticks=(\d+) loop_ticks=", text)
    dive = [int(t) * INSNS_PER_TICK_ICOUNT for s, t in rows if s == str(DiveState.DIVING)]
    if not dive:
        raise SystemExit(f"bench: the emulated board reported no diving period:\n{text[-800:]}")
    insns = max(dive)
    print(f"\nwhole emulated board (UART interrupts, board HAL, fixed-pressure stub), "
          f"diving, worst of {40 * len(rows)} periods: {insns:,} instructions = "
          f"{insns / BUDGET_CYCLES:.3f} of the budget")
    return insns / BUDGET_CYCLES


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--live", action="store_true", help="also the emulated board over TCP")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="ada-loopcost-"))
    print(f"budget: {PERIOD_S * 1e3:.0f} ms x {CPU_HZ / 1e6:.0f} MHz = "
          f"{BUDGET_CYCLES / 1e6:.1f} M cycles per period")
    worst_i = worst_t = 0.0
    try:
        for sc in SCENARIOS:
            t = record(sc)
            ratio_i, ratio_t = report(t, count_host(t, work), count_arm(t, work))
            worst_i, worst_t = max(worst_i, ratio_i), max(worst_t, ratio_t)
        if args.live:
            worst_i = max(worst_i, live(work))
    except SitlError as exc:  # a missing valgrind, compiler or QEMU: one line
        print(f"bench_firmware_loop: {exc}")
        return 2
    print(f"\nworst period: ARM instructions / budget = {worst_i:.3f} (target <= "
          f"{TARGET_INSNS}); Teensy timeline / 25 ms = {worst_t:.3f} (target < "
          f"{TARGET_TIMELINE})")
    return 0 if worst_i <= TARGET_INSNS and worst_t < TARGET_TIMELINE else 1


if __name__ == "__main__":
    raise SystemExit(main())
