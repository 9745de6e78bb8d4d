"""The Fig. 7 composites as plain CuLSM scripts, for timing them on the GPU machine.

The studies' Fig. 7 tool (``python -m imagemech.studies.fig7``) needs the project's Python
packages, which the GPU machine lacks; this writes what ``bench/gpu_check.sh`` (``FIG7=DIR``)
needs instead: per scene ``DIR/NAME/in.culsm`` (the timing scene of ``imagemech.studies.fig7``:
``steps`` steps with the paper's outputs, no final data, no halt), ``model.data`` beside it, and
``meta`` (natoms, nbonds, steps, the output folders to create). Its rows go into
``bench/results/fig7_gpu.csv`` in the studies' record format.

usage: .venv/bin/python bench/fig7_scenes.py DIR [--steps N] RESULTS/scenes/poisson_rho*/scene.json
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from imagemech.scene import to_culsm_script
from imagemech.studies.fig7 import load_scene_json, timing_scene


def write_scene(scene_json: Path, out: Path, steps: int) -> Path:
    scene, analysis = load_scene_json(scene_json)
    scene = timing_scene(scene, steps)
    folder = out / str(analysis["name"])
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(scene.data_file, folder / "model.data")
    script = to_culsm_script(scene, header=f"fig7 {analysis['name']}")
    script = script.replace(str(scene.data_file.resolve()), "model.data")
    (folder / "in.culsm").write_text(script, encoding="utf-8")
    dirs = sorted({str(Path(d.pattern).parent) for d in scene.dumps} - {"."})
    (folder / "meta").write_text(f"{analysis['natoms']} {analysis['nbonds']} {steps} {' '.join(dirs)}\n",
                                 encoding="utf-8")
    return folder


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("scene_json", nargs="+", type=Path)
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args(argv)
    for p in args.scene_json:
        print(write_scene(p, args.out, args.steps))
    return 0


if __name__ == "__main__":
    sys.exit(main())
