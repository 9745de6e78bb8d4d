"""Host set-up time of culsm binaries on the GPU benchmark's specimen, compared in one run.

Set-up is everything before the first step: reading the data file, the 15 create_bonds commands
of throughput_lattice.py, the spring types, the clamps and the backend's load; the script ends in
`run 0.1 0`. It is timed as the wall time of the whole process (that is what the paper cadence's
end-to-end time pays), REPEAT times per binary and size, the binaries alternating so that drifts of
the machine fall on all of them alike; the median is reported.

    python bench/bench_setup.py [--sizes 47000 1000000] [--repeat 5] [--backend cpu]
                                [--out bench/results/setup.json] BINARY [BINARY ...]

With two binaries (a baseline tree's and this one's) it prints each size's ratio to the first.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from imagemech.culsm import culsm_version

HERE = Path(__file__).resolve().parent


def time_once(binary: Path, script: Path, backend: str) -> float:
    start = time.perf_counter()
    subprocess.run([str(binary), "--quiet", "--backend", backend, str(script)], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binaries", nargs="+", type=Path, help="culsm executables; the first is the baseline")
    ap.add_argument("--sizes", type=int, nargs="+", default=[47_000, 1_000_000])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--backend", default="cpu", choices=["cpu", "cuda", "auto"])
    ap.add_argument("--out", type=Path, default=None, help="JSON with every timing")
    args = ap.parse_args()
    for b in args.binaries:
        if not b.is_file():
            sys.exit(f"bench_setup: {b}: no such executable")

    record: dict = {"date": time.strftime("%Y-%m-%d"), "machine": platform.node(), "cpu": platform.processor() or platform.machine(),
                    "backend": args.backend, "repeat": args.repeat,
                    "binaries": [{"path": str(b), "version": culsm_version(b)} for b in args.binaries],
                    "sizes": []}
    with tempfile.TemporaryDirectory(prefix="bench_setup_") as tmp:
        for n in args.sizes:
            data = Path(tmp) / f"lat{n}.data"
            subprocess.run([sys.executable, str(HERE / "throughput_lattice.py"), str(n), str(data)], check=True,
                           stdout=subprocess.DEVNULL)
            script = Path(tmp) / f"in.setup{n}"
            script.write_text(Path(f"{data}.setup").read_text() + "run 0.1 0\n")
            times: list[list[float]] = [[] for _ in args.binaries]
            for _ in range(args.repeat):
                for k, b in enumerate(args.binaries):
                    times[k].append(time_once(b, script, args.backend))
            medians = [statistics.median(t) for t in times]
            record["sizes"].append({"particles_requested": n, "seconds": times, "median_s": medians})
            for k, b in enumerate(args.binaries):
                ratio = f"  {medians[0] / medians[k]:.2f}x the first" if k else ""
                print(f"{n:>9} {record['binaries'][k]['version'] or b}: median {medians[k]:.3f} s "
                      f"(min {min(times[k]):.3f}, max {max(times[k]):.3f}){ratio}")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
