"""Link benchmarks over sim:// at 115200 baud: ratios against the wire, not bare timings.

1. Log download: payload bytes per second of LOG_DATA transfers / (baud / 10).
   Target >= 0.75; MAVLink 2 framing caps it at 90 / 109 = 0.826.
2. Parameter list: time to read the whole table / time its PARAM_VALUE frames take on
   the wire. Target <= 2.

Run: .venv/bin/python bench/bench_link.py [--baud 115200] [--repeat 3]
Exit code 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.logops import LogDownload, LogList, LogTransfer
from ada_ground.link.ops import ParamFetch
from ada_ground.station import dive, params
from ada_ground.station.link import Link
from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import LOG_DATA_LEN, param_values_wire_bytes
from firmware_protocol.params import defaults
from firmware_protocol.wire import BITS_PER_BYTE

DOWNLOAD_TARGET = 0.75
FRAMING_CAP = LOG_DATA_LEN / (LOG_DATA_LEN + 19)  # 10-byte header + 7 + 2-byte CRC
PARAM_TARGET = 2.0


def _framing_cap(link: Link, listing: LogList) -> float:
    """Payload / wire bytes of exactly these logs' LOG_DATA frames: above 90/109 when
    MAVLink 2 trims trailing zero bytes (the v2 image ends in zero padding)."""
    from ada_ground.link.codec import Codec

    logs = link.port.runner.responder.agent.logs()
    codec = Codec(1, 1)
    payload = wire = 0
    for info in listing.result():
        image = logs[info.log_id]
        for ofs in range(0, len(image), LOG_DATA_LEN):
            chunk = image[ofs:ofs + LOG_DATA_LEN]
            wire += len(codec.pack(mavlink.MAVLink_log_data_message(
                info.log_id, ofs, len(chunk), list(chunk.ljust(LOG_DATA_LEN, b"\0")))))
            payload += len(chunk)
    return payload / wire


def bench(baud: int, repeat: int) -> dict[str, float]:
    wire_bytes_s = baud / BITS_PER_BYTE
    with Link.open(f"sim://?speed=40&baud={baud}&seed=1") as link:
        link.connect(timeout_s=15)
        link.wait(0.5)
        # parameter list
        wire_s = param_values_wire_bytes(defaults()) / wire_bytes_s
        param_ratios = []
        for _ in range(repeat):
            t0 = time.monotonic()
            link.run(ParamFetch(link.session), 15)
            param_ratios.append((time.monotonic() - t0) / wire_s)
        # a full 64 s dive, then the logs
        params.set_one(link, "DIVE_DURATION", 64.0)
        dive.start(link)
        dive.wait_for_state(link, DiveState.SURFACED, 60.0)
        listing = link.run(LogList(link.session), 10)
        assert isinstance(listing, LogList)
        dl_ratios = []
        sizes = []
        cap = _framing_cap(link, listing)
        for _ in range(repeat):
            total, seconds = 0, 0.0
            for info in listing.result():
                t = LogTransfer(info.log_id, info.size_bytes)
                t0 = time.monotonic()
                link.run(LogDownload(link.session, t), 60)
                seconds += time.monotonic() - t0
                total += len(t.data())
            sizes.append(total)
            dl_ratios.append(total / seconds / wire_bytes_s)
            link.wait(0.3)
    return {"download_ratio": statistics.median(dl_ratios), "data_cap": cap,
            "download_ratio_min": min(dl_ratios), "download_bytes": sizes[0],
            "param_list_ratio": statistics.median(param_ratios),
            "param_list_ratio_max": max(param_ratios), "param_wire_s": wire_s}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baud", type=int, default=115200)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    r = bench(args.baud, args.repeat)
    ok_dl = r["download_ratio"] >= DOWNLOAD_TARGET
    ok_p = r["param_list_ratio"] <= PARAM_TARGET
    print(f"log download   {r['download_bytes']} B: payload / wire limit = "
          f"{r['download_ratio']:.3f} (median of runs; worst {r['download_ratio_min']:.3f}; "
          f"target >= {DOWNLOAD_TARGET}; framing cap {FRAMING_CAP:.3f}, "
          f"{r['data_cap']:.3f} for this data)  "
          f"{'ok' if ok_dl else 'MISSED'}")
    print(f"parameter list {len(defaults())} params: time / wire time "
          f"({r['param_wire_s'] * 1000:.1f} ms) = {r['param_list_ratio']:.2f} "
          f"(median; worst {r['param_list_ratio_max']:.2f}; target <= {PARAM_TARGET})  "
          f"{'ok' if ok_p else 'MISSED'}")
    return 0 if ok_dl and ok_p else 1


if __name__ == "__main__":
    sys.exit(main())
