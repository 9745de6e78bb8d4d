"""CuLSM runs and their LAMMPS twins, with what each run leaves in ``run.json``.

The CuLSM backend comes from the config: ``auto`` (the engine uses CUDA when it was built with
it and a GPU is present), ``cpu`` or ``cuda``. The backend the engine actually used is read back
from its thermo provenance line (``# culsm V commit C backend B threads N precision P``), so the
report says what ran, not what was asked.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import re
import subprocess
from pathlib import Path
from typing import Any

from imagemech.pipeline.scenes import load_scene

log = logging.getLogger(__name__)

# "backend" is the engine's own description: "cpu threads 2 [fused]" or
# "cuda device 0 (NVIDIA H100 80GB HBM3) fused|fused persistent|fused persistent resident|
# fused persistent cluster|two-pass" (step: fused, persistent, resident, cluster or two-pass).
_PROVENANCE = re.compile(r"culsm (?P<version>\S+) commit (?P<commit>\S+) backend (?P<describe>.+?) "
                         r"precision (?P<precision>\S+)")
_CPU = re.compile(r"^cpu threads (?P<threads>\d+)(?: (?P<step>fused))?$")
_CUDA = re.compile(r"^cuda device (?P<device>\d+) \((?P<gpu>.*)\) (?:fused (?=persistent))?"
                   r"(?:persistent (?=resident|cluster))?(?P<step>resident|cluster|persistent|fused|two-pass)$")


def parse_provenance(line: str) -> dict[str, str]:
    """Fields of CuLSM's thermo provenance line (empty if it does not match): version, commit,
    backend (cpu or cuda), precision, step, and threads (CPU) or device and gpu (CUDA)."""
    m = _PROVENANCE.search(line)
    if not m:
        return {}
    fields = {k: v for k, v in m.groupdict().items() if k != "describe"}
    describe = m["describe"]
    if cpu := _CPU.match(describe):
        return {**fields, "backend": "cpu", "threads": cpu["threads"], "step": cpu["step"] or "two-pass"}
    if cuda := _CUDA.match(describe):
        return {**fields, "backend": "cuda", **cuda.groupdict()}
    return {**fields, "backend": describe}


def engine_supports_precision(binary: str) -> bool:
    """Whether this culsm build takes ``--precision`` (the mixed-precision mode of issue 3)."""
    out = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=30, check=False)
    return "--precision" in out.stdout + out.stderr


def precision_args(binary: str, precision: str) -> list[str]:
    """The engine arguments for ``precision`` (float64 needs none, so any build runs it)."""
    if precision == "float64":
        return []
    if not engine_supports_precision(binary):
        raise RuntimeError(f"precision {precision!r}: this culsm build computes in float64 only "
                           "(it has no --precision option); use precision: float64")
    return ["--precision", precision]


def gpu_name() -> str | None:
    """Name of the first GPU nvidia-smi lists, or None."""
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                             capture_output=True, text=True, timeout=20, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    names = [ln.strip() for ln in out.stdout.splitlines() if ln.strip()]
    return names[0] if out.returncode == 0 and names else None


def _write_json(path: str | Path, doc: dict[str, Any]) -> None:
    Path(path).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")


def run_engine(scene, workdir: Path, *, binary: str, backend: str, threads: int | None, name: str,
               extra_args: tuple[str, ...] | list[str] = ()):
    """One CuLSM run of ``scene`` in ``workdir``; returns (CulsmRun, provenance fields, thermo)."""
    from imagemech.culsm import run_culsm
    from imagemech.io.thermo import read_culsm_thermo
    from imagemech.scene import to_culsm_script

    workdir.mkdir(parents=True, exist_ok=True)
    for d in scene.dumps:
        (workdir / d.pattern).parent.mkdir(parents=True, exist_ok=True)
    res = run_culsm(to_culsm_script(scene, header=name), workdir, backend=backend, threads=threads,
                    binary=Path(binary), extra_args=extra_args)
    thermo = read_culsm_thermo(workdir / scene.thermo_file) if scene.thermo_every else None
    prov = parse_provenance(thermo.attrs.get("provenance", "")) if thermo is not None else {}
    return res, prov, thermo


def culsm_step(scene_json: str, binary: str, thermo: str, final: str, dumps: str, run: str,
               backend: str, precision: str, threads_requested: int | None = None, threads: int = 1) -> None:
    """Rule ``culsm``: run the scene with CuLSM; thermo.csv, final.data, dumps/, run.json.

    ``threads_requested`` None lets the engine pick its thread count by scene size, capped at the
    job's ``threads`` (through OMP_NUM_THREADS, which the engine's child process inherits).
    """
    from imagemech.culsm import culsm_version

    args = precision_args(binary, precision)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    scene = load_scene(scene_json)
    workdir = Path(thermo).parent
    Path(dumps).mkdir(parents=True, exist_ok=True)
    res, prov, th = run_engine(scene, workdir, binary=binary, backend=backend, threads=threads_requested,
                               name=Path(scene_json).parent.name, extra_args=args)
    if res.stderr.strip():
        log.info("culsm stderr:\n%s", res.stderr.strip())
    last = int(th["step"].iloc[-1]) if th is not None else scene.steps
    used = prov.get("backend", "")
    doc = {
        "engine": "culsm", "version": culsm_version(Path(binary)), "provenance": th.attrs.get("provenance", "") if th is not None else "",
        "backend_requested": backend, "backend": used, "threads": int(prov.get("threads", threads_requested or 0)),
        "precision": prov.get("precision", precision), "wall_s": res.wall_s, "steps": scene.steps,
        "steps_run": last, "halted": last < scene.steps, "binary": str(Path(binary).resolve()),
        "gpu": gpu_name() if used.startswith("cuda") else None, "machine": platform.node(),
        "warnings": [ln for ln in res.stderr.splitlines() if "warning" in ln.lower()],
        "loading": loading_of(scene), **relaxation_of(th),
    }
    _write_json(run, doc)
    log.info("culsm %s: %d of %d %s in %.2f s", used, last, scene.steps,
             "increments" if scene.quasistatic else "steps", res.wall_s)


def loading_of(scene) -> str:
    """``quasistatic`` for a scene run by load increments, else ``dynamic``."""
    return "dynamic" if scene.quasistatic is None else "quasistatic"


def relaxation_of(thermo) -> dict[str, Any]:
    """FIRE iterations and increments not relaxed to FTOL of a quasi-static run's thermo ({} else)."""
    if thermo is None or "converged" not in thermo:
        return {}
    rows = thermo.iloc[1:]
    return {"fire_iterations": int(rows["iterations"].sum()), "unconverged_increments": int((rows["converged"] == 0).sum())}


def lammps_step(scene_json: str, thermo: str, final: str, dumps: str, run: str, ranks: int,
                method: str, neighbor: str) -> None:
    """Rule ``lammps``: the matched LAMMPS twin of the scene (same outputs as the CuLSM run)."""
    from imagemech.lammps import run_lammps_scene

    scene = load_scene(scene_json)
    workdir = Path(thermo).parent
    Path(dumps).mkdir(parents=True, exist_ok=True)
    res = run_lammps_scene(scene, workdir, nranks=ranks, method=method, neighbor=neighbor)
    last = int(res.thermo["step"].iloc[-1])
    doc = {"engine": "lammps", "version": res.run.version, "provenance": res.thermo.attrs.get("provenance", ""),
           "ranks": ranks, "method": method, "neighbor": neighbor, "wall_s": res.run.wall_s,
           "steps": scene.steps, "steps_run": last, "halted": last < scene.steps,
           "log": str(res.run.log_path), "machine": platform.node()}
    _write_json(run, doc)
    log.info("lammps %d rank(s): %d of %d steps in %.2f s", ranks, last, scene.steps, res.run.wall_s)
