"""Benchmark of the report's writers for campaigns (issue 13). Prints ratios, not bare
timings.

Synthetic 64 s dives (half AFFL, half FL, one experiment) are analysed once per size;
then report.rrd (``rerun_writer``) and report.html (``html_writer``) are written for
10, 100 and 1000 dives. Printed: the growth of the time per dive from 10× to 100× more
dives (≤ 1 means no worse than linear), and how much faster than real time the writers
are for 1000 dives (1000 × 64 s of diving). The analysis itself is not timed here.

Run: ``.venv/bin/python bench/bench_views.py [--quick]`` (quick: 10 and 100 dives)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from analysis import html_writer, rerun_writer
from analysis.pipeline import analyse
from analysis.synthetic import dive

DIVE_S = 64.0


def campaign(n: int):
    return analyse([dive("AFFL" if i % 2 else "FL", seed=i, name=f"dive-{i:04d}")
                    for i in range(n)])


def time_writers(n: int, tmp: Path) -> tuple[float, float, int]:
    report = campaign(n)
    t0 = time.perf_counter()
    rrd = rerun_writer.write_recording(report, tmp / f"r{n}.rrd")
    t1 = time.perf_counter()
    html_writer.write(report, tmp / f"r{n}.html")
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, rrd.stat().st_size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    sizes = (10, 100) if ap.parse_args().quick else (10, 100, 1000)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        time_writers(4, tmp)  # warm up imports, numba, matplotlib fonts
        res = {n: time_writers(n, tmp) for n in sizes}
    for name, k in (("report.rrd ", 0), ("report.html", 1)):
        for a, b in zip(sizes, sizes[1:], strict=False):
            per = (res[b][k] / b) / (res[a][k] / a)
            print(f"{name}: {b // a}x dives ({a} -> {b}) -> time per dive x{per:.2f} "
                  "(<= 1: no worse than linear)")
        n = sizes[-1]
        print(f"{name}: {n} dives written {n * DIVE_S / res[n][k]:.0f}x faster than real time "
              f"({n} x {DIVE_S:g} s of diving)")
    n = sizes[-1]
    print(f"report.rrd holds every trial: {res[n][2] / n / 1e3:.0f} kB per dive")


if __name__ == "__main__":
    main()
