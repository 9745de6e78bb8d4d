"""CuLSM's CPU backend against the PyPI LAMMPS on the same scene, in one run.

The scene is the paper's kind: a notched Poisson composite (stiff matrix, soft inclusions, three
spring types, clamps left and right) of about 12.7k particles from img2particle, pulled at a strain
rate of 1e-6 for 10^4 steps, no dumps, one thermo row at the end. LAMMPS gets the matched input of
imagemech.lammps (harmonic/shift/cut + fix bond/break, the paper's 4 r0 neighbour setting), which
reproduces CuLSM's trajectory to round-off (docs/lammps-matching.md). Both engines' own loop
timers are used ("Loop time", set-up and file reading excluded); each configuration runs REPEAT
times and the median is reported.

    python bench/bench_cpu.py [--steps 10000] [--repeat 3] [--out bench/results/cpu.json]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from imagemech.culsm import culsm_version, find_culsm
from imagemech.lammps.scene_run import run_lammps_scene
from imagemech.scene import Clamp, Scene, Spring, to_culsm_script

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+)")


def make_scene(workdir: Path, steps: int) -> Scene:
    data = workdir / "composite.data"
    subprocess.run([sys.executable, "-m", "img2particle.cli", "--generator", "poisson-composite",
                    "--gen", "lx=1100", "--gen", "ly=1000", "--gen", "radius=50", "--gen", "area_fraction=0.3",
                    "--seed", "1", "--notch", "edge:bottom,depth=200,width=20", "-q", "-o", str(data)], check=True)
    side = json.loads(data.with_suffix(".springs.json").read_text())
    springs = {b["type"]: Spring("leb", b["K"], b["R0"], b["RC"]) for b in side["bond_types"]}
    roles = {a["role"]: a["type"] for a in side["atom_types"]}
    rate, length = 1e-6, 1100.0
    clamps = (Clamp(roles["clamp_left"], (0.0, 0.0, None)), Clamp(roles["clamp_right"], (rate * length, 0.0, None)))
    return Scene(data_file=data, springs=springs, dt=1.0, steps=steps, clamps=clamps, thermo_every=steps)


def time_culsm(scene: Scene, workdir: Path, threads: int) -> float:
    script = workdir / "in.culsm"
    script.write_text(to_culsm_script(scene))
    out = subprocess.run([str(find_culsm()), "--backend", "cpu", "--threads", str(threads), script.name],
                         cwd=workdir, capture_output=True, text=True, check=True).stdout
    return float(LOOP.findall(out)[-1])


def time_lammps(scene: Scene, workdir: Path, ranks: int) -> float:
    result = run_lammps_scene(scene, workdir, nranks=ranks)
    return float(LOOP.findall(result.run.log_path.read_text())[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None, help="JSON with every timing")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-cpu-") as tmp:
        work = Path(tmp)
        scene = make_scene(work, args.steps)
        n = int(re.search(r"(\d+) atoms", scene.data_file.read_text()[:2000]).group(1))  # type: ignore[union-attr]
        configs = [("culsm cpu 1 thread", lambda: time_culsm(scene, work, 1)),
                   ("culsm cpu 2 threads", lambda: time_culsm(scene, work, 2)),
                   ("lammps 1 rank", lambda: time_lammps(scene, work / "l1", 1)),
                   ("lammps 2 ranks", lambda: time_lammps(scene, work / "l2", 2))]
        times: dict[str, list[float]] = {name: [] for name, _ in configs}
        for _ in range(args.repeat):  # interleaved, so a load change hits every configuration
            for name, fn in configs:
                times[name].append(fn())
    med = {k: statistics.median(v) for k, v in times.items()}
    rate = {k: n * args.steps / t for k, t in med.items()}
    result = {
        "scene": f"notched Poisson composite, {n} particles, {args.steps} steps, no dumps",
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "culsm": culsm_version(), "times_s": times, "median_s": med, "particle_steps_per_s": rate,
        "ratio_1core": med["lammps 1 rank"] / med["culsm cpu 1 thread"],
        "ratio_2core": med["lammps 2 ranks"] / med["culsm cpu 2 threads"],
    }
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
    print(f"{result['scene']}; {result['machine']}; {result['culsm']}")
    print(f"{'configuration':22} {'median s':>10} {'particle-steps/s':>17}")
    for k in med:
        print(f"{k:22} {med[k]:10.3f} {rate[k]:17.3e}")
    print(f"culsm / lammps: {result['ratio_1core']:.2f}x on one core (goal 3x), "
          f"{result['ratio_2core']:.2f}x on two (goal 3x)")


if __name__ == "__main__":
    main()
