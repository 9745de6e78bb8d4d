"""img2particle throughput: a 4096 x 4096 picture to about 10 million particles on one core.

The picture is a Poisson composite (the paper's microstructure) drawn by the package's own
generator, blurred so that segmentation has real gray levels to work on, and written as PNG.
The conversion then runs exactly as a user runs it (``img2particle IMAGE -o model.data``, Otsu,
triangular lattice, x clamps, an edge notch, fsync before rename) in a child process pinned to
one CPU core with every thread pool at one thread. Wall time and the child's peak RSS (from
``wait4``) are reported with the stage timings; the goal is <= 60 s.

usage: bench_img2particle.py [--size 4096] [--particles 1e7] [--repeat 1] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_S = 60.0
# Stated memory bound (8-bit picture, triangular lattice): interpreter and libraries, the picture
# and its label arrays, and lattice + springs + text-writer tables per particle.
BOUND_FIXED, BOUND_PER_PIXEL, BOUND_PER_PARTICLE = 0.25 * 2**30, 12, 120
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS", "OPENCV_FOR_THREADS_NUM")

# The child: the CLI's own code path, timed per stage; prints one JSON line.
CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import cv2
cv2.setNumThreads(1)
from img2particle import config_from_mapping, run
t_import = time.perf_counter() - t0
config = config_from_mapping(json.loads(sys.argv[1]))
result = run(config, durable=True)
m = result.model
print(json.dumps({"import_s": t_import, "timings": result.timings, "atoms": m.n_atoms, "bonds": m.n_bonds,
                  "data_bytes": result.metadata["outputs"]["data"]["bytes"],
                  "fractions": result.metadata["fractions"]}))
"""


def make_picture(path: Path, size: int) -> None:
    import cv2
    import numpy as np

    from img2particle import generate

    field = generate(
        "poisson-composite",
        {"lx": float(size), "ly": float(size), "radius": size / 100.0, "area_fraction": 0.3, "seed": 1},
    ).field
    gray = np.where(field.labels == 1, np.uint8(60), np.uint8(200))  # dark stiff matrix = phase 1
    gray = cv2.GaussianBlur(gray, (5, 5), 0)
    if not cv2.imwrite(str(path), gray):
        raise SystemExit(f"cannot write {path}")


def spacing_for(size: int, particles: float) -> float:
    """Triangular lattice spacing giving about ``particles`` sites on size x size (cell s^2 sqrt(3)/2)."""
    return math.sqrt(size * size / (particles * math.sqrt(3.0) / 2.0))


def run_child(config: dict[str, object], core: int) -> tuple[float, int, dict[str, object]]:
    """Run the conversion pinned to ``core``; returns (wall s, peak RSS bytes, child report)."""
    env = dict(os.environ, **{var: "1" for var in THREAD_VARS})

    def pin() -> None:
        os.sched_setaffinity(0, {core})

    with tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-c", CHILD, json.dumps(config)], env=env, preexec_fn=pin, stdout=subprocess.PIPE, stderr=err
        )
        assert proc.stdout is not None
        out = proc.stdout.read()
        _pid, status, usage = os.wait4(proc.pid, 0)  # this child's own rusage, not the session's
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        if proc.returncode != 0:
            raise SystemExit(f"conversion failed ({proc.returncode}): {err.read().decode().strip()}")
    return wall, usage.ru_maxrss * 1024, json.loads(out.decode().strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=4096, help="picture side in pixels (default 4096)")
    ap.add_argument("--particles", type=float, default=1.0e7, help="target particle count (default 1e7)")
    ap.add_argument("--repeat", type=int, default=1, help="conversions to time (default 1)")
    ap.add_argument("--core", type=int, default=0, help="CPU core to pin the conversion to")
    ap.add_argument("--keep", help="keep picture and outputs in this folder (default: a temporary one)")
    args = ap.parse_args()

    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_i2p_"))
    folder.mkdir(parents=True, exist_ok=True)
    picture = folder / f"composite_{args.size}.png"
    t0 = time.perf_counter()
    make_picture(picture, args.size)
    print(f"picture: {picture} ({args.size} x {args.size}, {picture.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s")
    spacing = spacing_for(args.size, args.particles)
    config = {
        "image": str(picture),
        "output": {"data": str(folder / "model.data")},
        "lattice": {"kind": "triangular", "spacing": spacing},
        "notches": [{"kind": "edge", "edge": "bottom", "depth": args.size / 4.0, "width": 4.0 * spacing}],
    }
    print(f"spacing {spacing:.6g} px, target {args.particles:.3g} particles, pinned to core {args.core}")
    rows = []
    try:
        for k in range(args.repeat):
            wall, peak, report = run_child(config, args.core)
            rows.append((wall, peak, report))
            stages = ", ".join(f"{name} {sec:.1f} s" for name, sec in report["timings"].items())  # type: ignore[union-attr]
            print(
                f"run {k + 1}: {wall:.1f} s wall, peak RSS {peak / 2**30:.2f} GiB; "
                f"{report['atoms']:,} particles, {report['bonds']:,} springs, "
                f"data file {report['data_bytes'] / 1e9:.2f} GB; import {report['import_s']:.1f} s, {stages}"
            )
    finally:
        if not args.keep:
            for path in folder.iterdir():
                path.unlink()
            folder.rmdir()
    best = min(rows, key=lambda r: r[0])
    atoms = int(best[2]["atoms"])  # type: ignore[arg-type]
    peak = max(r[1] for r in rows)
    bound = BOUND_FIXED + BOUND_PER_PIXEL * args.size**2 + BOUND_PER_PARTICLE * atoms
    print(
        f"result: {best[0]:.1f} s (goal <= {GOAL_S:.0f} s: {'met' if best[0] <= GOAL_S else 'MISSED'}), "
        f"peak RSS {peak / 2**30:.2f} GiB (bound 0.25 GiB + {BOUND_PER_PIXEL} B/pixel + {BOUND_PER_PARTICLE} B/particle "
        f"= {bound / 2**30:.2f} GiB: {'met' if peak <= bound else 'EXCEEDED'}); "
        f"machine: {platform.machine()}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
