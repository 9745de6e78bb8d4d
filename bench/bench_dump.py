"""What a text dump costs: CuLSM's CPU backend on the throughput specimen, with and without dumps.

The specimen is bench/throughput_lattice.py's notched three-phase lattice (47k particles by
default, the paper cadence's size). Each binary runs STEPS steps on one thread twice per repeat,
once with `dump ... EVERY id type x y vx vy` and once without; the dump's cost is the difference
of the two runs' CPU time (user + system, all threads) over the number of dumps, the median over
the repeats: the work of copying, formatting and writing one dump, which the writer threads hide
behind the steps only while the cores have room for it (the wall, which depends on that, is
reported beside it). Several binaries (an earlier build as the baseline, then this one) run
interleaved in the same call, so their ratio is measured, not assumed.

    python bench/bench_dump.py BIN [BIN ...] [--particles 47000] [--steps 200] [--every 2]
        [--repeat 3] [--out bench/results/dump.json]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput_lattice import write_lattice  # noqa: E402


def run(binary: str, script: Path) -> tuple[float, float]:
    """CPU seconds (user + system) and wall seconds of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([binary, "--backend", "cpu", "--threads", "1", "--quiet", str(script)], check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binaries", nargs="+", help="culsm executables; the first is the baseline")
    ap.add_argument("--particles", type=int, default=47000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--every", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    if args.steps < args.every or args.every < 1:
        sys.exit("bench_dump.py: --every must be at least 1 and at most --steps")
    with tempfile.TemporaryDirectory(prefix="bench_dump_") as tmp:
        work = Path(tmp)
        data = work / "lat.data"
        n = write_lattice(args.particles, str(data))
        setup = Path(f"{data}.setup").read_text()
        plain = work / "in.plain"
        plain.write_text(f"{setup}run 0.1 {args.steps}\n")
        dumped = work / "in.dump"
        dumped.write_text(f"{setup}dump {work}/d.%d {args.every} id type x y vx vy\nrun 0.1 {args.steps}\n")
        ndumps = args.steps // args.every + 1
        # Per binary, by position (the same binary may be given twice, as a noise check).
        cpu: list[list[float]] = [[] for _ in args.binaries]
        wall: list[list[float]] = [[] for _ in args.binaries]
        for _ in range(args.repeat):
            for k, b in enumerate(args.binaries):
                cpu_plain, wall_plain = run(b, plain)
                cpu_dump, wall_dump = run(b, dumped)
                cpu[k].append((cpu_dump - cpu_plain) / ndumps)
                wall[k].append((wall_dump - wall_plain) / ndumps)
                for f in work.glob("d.*"):
                    f.unlink()
    if min(statistics.median(c) for c in cpu) <= 0:
        sys.exit("bench_dump.py: a dump cost no measurable CPU time against the noise; "
                 "raise --particles or --steps")
    base = statistics.median(cpu[0])
    rows = []
    for b, c, w in zip(args.binaries, cpu, wall):
        med = statistics.median(c)
        version = subprocess.run([b, "--version"], check=True, capture_output=True, text=True).stdout.splitlines()[0]
        rows.append({"binary": b, "version": version,
                     "cpu_ms_per_dump": [1e3 * t for t in c], "median_cpu_ms": 1e3 * med,
                     "wall_ms_per_dump": [1e3 * t for t in w], "median_wall_ms": 1e3 * statistics.median(w),
                     "speedup_vs_first": base / med})
        print(f"{b}: {1e3 * med:.2f} CPU ms per dump of {n} particles (median of {args.repeat}; wall "
              f"{1e3 * statistics.median(w):.2f} ms), {base / med:.2f}x the first")
    result = {"bench": "dump", "particles": n, "steps": args.steps, "every": args.every, "dumps": ndumps,
              "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores", "rows": rows}
    if args.out:
        args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
