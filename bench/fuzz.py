"""Long bad-input runs (``make fuzz``): >= 10**5 inputs per decoder, bounded time and memory.

    .venv/bin/python bench/fuzz.py                       # every decoder, 10**5 inputs each
    .venv/bin/python bench/fuzz.py --inputs 2000 ram-log  # one decoder, a quick look
    .venv/bin/python bench/fuzz.py --engine atheris --inputs 100000 text-dump

Engines: ``mutate`` (default) draws mutations of the valid seeds (tests/fuzz_targets.py)
and plain random bytes from a seeded ``random.Random``, so a run is replayable with
``--seed``; ``atheris`` runs libFuzzer's coverage-guided mutator over the same seeds,
one decoder per subprocess. Every input goes through ``fuzz_targets.check``: only our
exceptions, CPU time per input, traced allocation peak. Each new failure (by exception
type and place) is shrunk and printed as hex; the exit code is 1 if any was found.
Known findings (``fuzz_targets.FINDINGS``) are skipped, as in the tests.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fuzz_targets as ft  # noqa: E402


def signature(exc: BaseException) -> str:
    """Exception type and the innermost frame of our code: one line per distinct bug."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if "fuzz_targets" not in f.filename]
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else "?"
    return f"{type(exc).__name__} at {where}"


def failure(target: ft.Target, data: bytes, max_s: float, trace: bool = True) -> str | None:
    """The failure signature of ``data``, or None if it is handled."""
    try:
        ft.check(target, data, max_s=max_s, trace=trace)
    except Exception as exc:  # noqa: BLE001 - that is what we are looking for
        return signature(exc)
    return None


def shrink(target: ft.Target, data: bytes, sig: str, max_s: float, budget: int = 3000) -> bytes:
    """Delete chunks (halving sizes) and zero bytes while the same failure remains."""
    tries = 0
    chunk = max(1, len(data) // 2)
    while chunk >= 1 and tries < budget:
        i, changed = 0, False
        while i < len(data) and tries < budget:
            cand = data[:i] + data[i + chunk:]
            tries += 1
            if failure(target, cand, max_s) == sig:
                data, changed = cand, True
            else:
                i += chunk
        if not changed:
            chunk //= 2
    return data


def run_mutate(name: str, n: int, seed: int, max_s: float, trace_every: int
               ) -> dict[str, object]:
    """``n`` inputs: 80 % mutated seeds, 20 % random bytes; every ``trace_every``-th one
    has its allocations traced (tracing costs 2-10x); returns the run's figures."""
    target = ft.load(name)
    assert isinstance(target, ft.Target), target
    rnd = random.Random(seed)
    found: dict[str, bytes] = {}
    t0 = time.perf_counter()
    for i in range(n):
        if rnd.random() < 0.8:
            data = ft.mutate(rnd.choice(target.seeds), ft.random_ops(rnd))
        else:
            data = rnd.randbytes(rnd.randint(0, 4096))
        sig = failure(target, data, max_s, trace=i % trace_every == 0)
        if sig is not None and sig not in found:
            found[sig] = shrink(target, data, sig, max_s)
            print(f"  {target.name}: NEW {sig}: {found[sig].hex()}", flush=True)
    return {"inputs": n, "seconds": round(time.perf_counter() - t0, 1),
            "traced": -(-n // trace_every), "findings": {k: v.hex() for k, v in found.items()}}


def atheris_worker(name: str, n: int, max_s: float, out: Path) -> None:
    """Run inside a subprocess: libFuzzer over one target; failures go to ``out`` (JSONL)."""
    import atheris

    with atheris.instrument_imports(include=["firmware_protocol", "ada_ground", "analysis"]):
        target = ft.load(name)
    assert isinstance(target, ft.Target), target
    corpus = out.parent / f"corpus-{name}"
    corpus.mkdir(parents=True, exist_ok=True)
    for i, s in enumerate(target.seeds):
        (corpus / f"seed{i}").write_bytes(s)
    seen: set[str] = set()

    def one(data: bytes) -> None:
        sig = failure(target, data, max_s)
        if sig is not None and sig not in seen:
            seen.add(sig)
            small = shrink(target, data, sig, max_s, budget=500)
            with out.open("a") as fh:
                fh.write(json.dumps({"sig": sig, "hex": small.hex()}) + "\n")

    atheris.Setup([sys.argv[0], f"-runs={n}", "-max_len=8192", "-rss_limit_mb=4096",
                   str(corpus)], one)
    atheris.Fuzz()


def run_atheris(name: str, n: int, max_s: float, work: Path) -> dict[str, object]:
    """One decoder under libFuzzer in a subprocess; its findings come back as JSONL."""
    out = work / f"{name}.jsonl"
    out.unlink(missing_ok=True)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, __file__, "--worker", name, "--inputs", str(n),
                           "--max-s", str(max_s), "--work", str(work)],
                          capture_output=True, text=True)
    tail = [ln for ln in proc.stderr.splitlines() if ln.startswith(("Done", "#"))][-1:]
    found = {}
    if out.exists():
        for line in out.read_text().splitlines():
            rec = json.loads(line)
            found[rec["sig"]] = rec["hex"]
            print(f"  {name}: NEW {rec['sig']}: {rec['hex']}", flush=True)
    return {"inputs": n, "seconds": round(time.perf_counter() - t0, 1), "findings": found,
            "libfuzzer": tail[0] if tail else f"exit {proc.returncode}"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help="decoders (default: all available)")
    ap.add_argument("--inputs", type=int, default=100_000, help="inputs per decoder")
    ap.add_argument("--engine", choices=("mutate", "atheris"), default="mutate")
    ap.add_argument("--seed", type=int, default=0, help="seed of the mutate engine")
    ap.add_argument("--max-s", type=float, default=ft.MAX_S, help="CPU seconds per input")
    ap.add_argument("--work", type=Path, default=Path("/tmp/ada-fuzz"),
                    help="atheris corpus and findings")
    ap.add_argument("--trace-every", type=int, default=10,
                    help="trace allocations of every N-th input (mutate engine)")
    ap.add_argument("--jobs", type=int, default=1, help="decoders run in parallel")
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        atheris_worker(args.worker, args.inputs, args.max_s, args.work / f"{args.worker}.jsonl")
        return 0
    args.work.mkdir(parents=True, exist_ok=True)
    names = []
    for name in args.names or sorted(ft.BUILDERS):
        got = ft.load(name)
        if isinstance(got, str):
            print(f"{name}: skipped: {got}")
        else:
            names.append(name)
    figures: dict[str, dict[str, object]] = {}
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        if args.engine == "atheris":
            futures = {n: pool.submit(run_atheris, n, args.inputs, args.max_s, args.work)
                       for n in names}
        else:
            futures = {n: pool.submit(run_mutate, n, args.inputs, args.seed, args.max_s,
                                      args.trace_every) for n in names}
        for name, fut in futures.items():
            fig = figures[name] = fut.result()
            extra = f" ({fig['libfuzzer']})" if "libfuzzer" in fig else ""
            print(f"{name}: {fig['inputs']} inputs in {fig['seconds']} s, "
                  f"{len(fig['findings'])} new findings{extra}", flush=True)  # type: ignore[arg-type]
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 1 if any(f["findings"] for f in figures.values()) else 0  # type: ignore[index]


if __name__ == "__main__":
    sys.exit(main())
