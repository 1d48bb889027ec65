"""Capturing the published firmware's dump: ratios against the wire, and the vote's cost.

1. USB serial (``sim://?build=published``, baud 0: flow-controlled at USB 1.1 full
   speed's bulk limit, 19 x 64 bytes a 1 ms frame): dump bytes captured per second /
   that limit, for a capture of 10 blocks. The capture (our reader and the vote) is the
   bottleneck, not the bus.
2. A 9600-baud UART (``&baud=9600``): dump bytes per second / (9600 / 10), and how long
   a default capture (two agreeing copies) takes when it joins at the dump's start.
3. The incremental vote (``textdump.DumpVoter``, asked every 512 lines) against the
   naive way (``textdump.parse`` of everything so far, as often), over a 10-block
   capture: CPU time ratio.
4. Line noise (``noise=1e-4``, joining mid-block): the vote statistics of a default
   capture over several seeds.

Run: .venv/bin/python bench/bench_capture.py [--skip-9600]
Exit code 1 if a target is missed (USB >= 0.25 of the bus; 9600 baud >= 0.95 of the
wire; the incremental vote >= 3x cheaper than re-parsing).
"""

from __future__ import annotations

import argparse
import sys
import time

from ada_ground.ports.runner import USB_BYTES_S
from ada_ground.station.capture import record, stats
from ada_ground.station.link import open_port
from firmware_protocol import textdump
from firmware_protocol.wire import BITS_PER_BYTE

USB_TARGET = 0.25
UART_TARGET = 0.95
VOTE_TARGET = 3.0


def capture(url: str, blocks: int = 2, timeout_s: float = 600.0) -> dict[str, object]:
    """Capture from ``url`` (the simulated published ADA) and return its statistics."""
    port = open_port(url)
    try:
        rec = record(port, url, blocks=blocks, timeout_s=timeout_s)
    finally:
        port.close()
    if not rec.kept:
        raise SystemExit(f"{url}: capture not kept ({rec.stopped})")
    return stats(rec)


def vote_cost(block: bytes, n_blocks: int = 10, every: int = 512) -> tuple[float, float]:
    """CPU seconds: (DumpVoter asked every ``every`` lines, parse of all so far as often)."""
    data = block * n_blocks
    step = len(block) * every // textdump.BLOCK_LINES  # about `every` lines of bytes
    t0 = time.process_time()
    voter = textdump.DumpVoter()
    for i in range(0, len(data), step):
        voter.feed(data[i:i + step])
        if voter.separators:
            voter.result()
    incremental = time.process_time() - t0
    t0 = time.process_time()
    for i in range(0, len(data), step):
        try:
            textdump.parse(data[:i + step])
        except textdump.DecodeError:
            pass
    return incremental, time.process_time() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-9600", action="store_true", help="skip the ~2 min UART run")
    args = ap.parse_args()
    ok = True
    usb = capture("sim://?build=published&speed=200&seed=1&join=0", blocks=10)
    ratio = usb["dump_bytes_per_s"] / USB_BYTES_S
    ok &= ratio >= USB_TARGET
    print(f"USB serial, 10 blocks: {usb['dump_bytes_per_s'] / 1000:.0f} kB/s = {ratio:.2f} of "
          f"USB full speed's bulk limit ({USB_BYTES_S / 1000:.0f} kB/s); "
          f"{usb['dump_bytes']} bytes in {usb['dump_seconds']:.2f} s (target >= {USB_TARGET})")
    if not args.skip_9600:
        wire = 9600 / BITS_PER_BYTE
        uart = capture("sim://?build=published&speed=200&seed=1&join=0&baud=9600")
        ratio = uart["dump_bytes_per_s"] / wire
        ok &= ratio >= UART_TARGET
        print(f"9600 baud, default capture: {uart['dump_bytes_per_s']:.0f} B/s = {ratio:.3f} of "
              f"the wire; {uart['separators']} blocks, {uart['dump_seconds']:.0f} s "
              f"(target >= {UART_TARGET})")
    block = textdump.encode([0.123456 + 1e-6 * i for i in range(textdump.BLOCK_LINES)],
                            [-57.5 + 0.01171875 * i for i in range(textdump.BLOCK_LINES)])
    inc, naive = vote_cost(block)
    ok &= naive / inc >= VOTE_TARGET
    print(f"vote every 512 lines over 10 blocks: incremental {inc:.2f} s CPU, re-parsing "
          f"{naive:.2f} s: {naive / inc:.1f}x cheaper (target >= {VOTE_TARGET})")
    for seed in (1, 2, 3, 4):
        st = capture(f"sim://?build=published&speed=200&seed={seed}&join=30000&noise=1e-4")
        print(f"noise 1e-4, seed {seed}: {st['separators']} blocks, {st['bytes']} bytes, "
              f"{st['lines_repaired']} lines repaired, {st['bad_lines']} bad lines, "
              f"fewest copies {st['copies_min']}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
