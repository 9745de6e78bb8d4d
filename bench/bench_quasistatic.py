"""Quasi-static loading's cost: a FIRE iteration against a dynamic step, and a tensile test to failure.

For each size, on the notched three-phase lattice of bench/throughput_lattice.py (the GPU
benchmark's specimen), in the same process kind and backend:
  step       `run 0.05 STEPS` (no output): the engine's Loop time per step;
  iteration  `quasistatic 1 1 1e-300 ITER`: one increment relaxed for exactly ITER FIRE iterations
             (an unreachable FTOL; the MAXITER warning is expected), time per iteration;
and the ratio iteration / step (goal: at most 1.3 at 1M-4M particles on an H100).
`--failure N` adds quasi-static tensile tests of that specimen to failure (`halt failure 0.2`,
grip strain steps of 2e-4, FTOL 1e-6 against breaking forces of 0.03-0.2), with each breaking
policy: wall time, increments, FIRE iterations per increment and springs broken (goal: at most
60 s at 1M on an H100); one that outlasts --failure-limit is reported with how far it got.

Writes OUT/quasistatic.csv (one row per measurement, with the engine version and the machine)
and prints it.

usage: bench_quasistatic.py CULSM [--backend cuda|cpu] [--sizes 1000000,4000000] [--steps 500]
                            [--iterations 500] [--failure 1000000] [--failure-limit S] [--out DIR]
"""
from __future__ import annotations

import argparse
import csv
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import throughput_lattice  # noqa: E402

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) s .* for (\d+) steps")
QS = re.compile(r"quasistatic: (\d+) increments in ([0-9.eE+-]+) s on .*?, (\d+) FIRE iterations, (\d+) springs broken")
STRAIN_STEP = 2e-4


def run(culsm: str, backend: str, script: str, workdir: Path, timeout: float | None = None) -> str:
    path = workdir / "in.bench"
    path.write_text(script, encoding="utf-8")
    res = subprocess.run([culsm, "--backend", backend, str(path)], cwd=workdir, capture_output=True, text=True,
                         timeout=timeout)
    if res.returncode != 0:
        raise SystemExit(f"{path}: culsm exited {res.returncode}: {res.stderr.strip()[-400:]}")
    return res.stdout


def card() -> str:
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name,driver_version", "--format=csv,noheader"],
                             capture_output=True, text=True, check=True).stdout.strip()
        return out.splitlines()[0] if out else "none"
    except (OSError, subprocess.CalledProcessError):
        return "none"


def partial_rows(csv_tmp: Path) -> list[list[str]]:
    """The rows a killed run's thermo CSV had written (under its temporary name)."""
    found = sorted(csv_tmp.parent.glob(csv_tmp.name + ".tmp-*"))
    if not found:
        return []
    lines = [ln.split(",") for ln in found[-1].read_text(encoding="utf-8").splitlines()[2:] if ln]
    return lines


def tensile_to_failure(culsm: str, backend: str, setup: str, nx: int, n: int, policy: str, limit: float,
                       tmp: Path) -> dict:
    dload = STRAIN_STEP * (nx - 3) / throughput_lattice.PULL_VELOCITY  # grip strain per increment
    csv_path = tmp / f"failure-{policy}.csv"
    t0 = time.perf_counter()
    row = {"measure": f"tensile_to_failure_{policy}", "particles": n, "limit_s": limit}
    try:
        out = run(culsm, backend, setup + f"thermo 1 {csv_path}\nhalt failure 0.2\nmin_modify break {policy}\n"
                  f"quasistatic {dload!r} 1000 1e-6 20000\n", tmp, timeout=limit)
    except subprocess.TimeoutExpired:
        rows = partial_rows(csv_path)  # columns: ..., iterations, breaks, fmax, converged
        row.update(wall_s=f">{limit:g}", reached="no", increments=len(rows) - 1 if rows else 0,
                   broken=rows[-1][6] if rows else 0,
                   iterations_per_increment=f"{sum(int(r[-4]) for r in rows) / max(len(rows) - 1, 1):.4g}")
        return row
    wall = time.perf_counter() - t0
    m = QS.search(out)
    if not m:
        raise SystemExit("no quasistatic summary in the failure run's output")
    inc, secs, iters, broken = int(m.group(1)), float(m.group(2)), int(m.group(3)), int(m.group(4))
    row.update(increments=inc, loop_s=f"{secs:.4g}", wall_s=f"{wall:.4g}", broken=broken,
               iterations_per_increment=f"{iters / max(inc, 1):.4g}", reached="yes" if "halt:" in out else "no halt")
    return row


def measure(culsm: str, backend: str, n: int, steps: int, iterations: int, failure: float, tmp: Path) -> list[dict]:
    data = tmp / f"lat{n}.data"
    n_real = throughput_lattice.write_lattice(n, str(data))
    setup = Path(str(data) + ".setup").read_text(encoding="utf-8")
    rows: list[dict] = []
    m = LOOP.search(run(culsm, backend, setup + f"run 0.05 {steps}\n", tmp))
    if not m:
        raise SystemExit("no Loop time line in the step run's output")
    step_us = 1e6 * float(m.group(1)) / int(m.group(2))
    m = QS.search(run(culsm, backend, setup + f"quasistatic 1 1 1e-300 {iterations}\n", tmp))
    if not m:
        raise SystemExit("no quasistatic summary in the iteration run's output")
    iter_us = 1e6 * float(m.group(2)) / int(m.group(3))
    rows.append({"measure": "iteration_vs_step", "particles": n_real, "step_us": f"{step_us:.4g}",
                 "iteration_us": f"{iter_us:.4g}", "ratio": f"{iter_us / step_us:.3g}"})
    if failure:
        nx = int(re.search(r"lattice (\d+) x", data.read_text(encoding="utf-8")[:200]).group(1))
        for policy in ("one", "all"):
            rows.append(tensile_to_failure(culsm, backend, setup, nx, n_real, policy, failure, tmp))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("culsm")
    ap.add_argument("--backend", default="cuda", choices=("cuda", "cpu"))
    ap.add_argument("--sizes", default="1000000,4000000")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--iterations", type=int, default=500)
    ap.add_argument("--failure", type=int, default=0, help="particles of the tensile test to failure (0: none)")
    ap.add_argument("--failure-limit", type=float, default=300.0,
                    help="seconds each tensile test may take; a longer one is reported as not reached")
    ap.add_argument("--out", type=Path, default=Path("."))
    a = ap.parse_args()
    a.culsm = str(Path(a.culsm).resolve())
    version = subprocess.run([a.culsm, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as d:
        for n in (int(s) for s in a.sizes.split(",") if s):
            rows += measure(a.culsm, a.backend, n, a.steps, a.iterations, 0, Path(d))
        if a.failure:
            rows += [r for r in measure(a.culsm, a.backend, a.failure, a.steps, a.iterations, a.failure_limit, Path(d))
                     if r["measure"].startswith("tensile")]
    for r in rows:
        r.update(backend=a.backend, engine=version, card=card(), host=platform.node())
    a.out.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r})
    with open(a.out / "quasistatic.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    print((a.out / "quasistatic.csv").read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
