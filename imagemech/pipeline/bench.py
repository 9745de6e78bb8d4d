"""Wall time against particle number: CuLSM (CPU, GPU where present) and LAMMPS on N ranks (Fig. 7).

A timing run is the scene without dumps and final data file (thermo kept), run in a scratch
folder that is removed afterwards, so only the time loop, the input and the thermo output are
timed, as the paper's "total wall time". Variants: ``culsm-cpu``, ``culsm-cuda``, ``lammps-N``.
The machine shares its cores with whatever else runs: compare numbers of one run only.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import shutil
import tempfile
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from imagemech.pipeline.runs import gpu_name, run_engine
from imagemech.pipeline.scenes import load_analysis, load_scene


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def parse_variant(variant: str) -> tuple[str, str | int]:
    engine, _, arg = variant.partition("-")
    if engine == "culsm" and arg in ("cpu", "cuda"):
        return engine, arg
    if engine == "lammps" and arg.isdigit() and int(arg) >= 1:
        return engine, int(arg)
    raise ValueError(f"unknown benchmark variant {variant!r} (culsm-cpu, culsm-cuda, lammps-N)")


def timing_scene(scene, steps: int | None, dynamic_steps: int | None = None):
    """The scene without outputs, as ``steps`` time steps (None: its own, or for a quasi-static
    scene ``dynamic_steps``): a quasi-static scene is timed as the dynamic time loop of its clamps'
    velocities and dt, the paper's Fig. 7 measure."""
    own = scene.steps if scene.quasistatic is None else (dynamic_steps or scene.steps)
    return dataclasses.replace(scene, dumps=(), write_data=None, halt_failure=None, quasistatic=None,
                               steps=int(steps) if steps else int(own))


def cores_needed(variant: str, culsm_threads: int) -> int:
    engine, arg = parse_variant(variant)
    return int(arg) if engine == "lammps" else (1 if arg == "cuda" else int(culsm_threads))


def bench_step(scene_json: str, variant: str, result: str, binary: str | None = None, steps: Any = None,
               culsm_threads: int = 1, method: str = "shiftcut+break", neighbor: str = "paper4",
               threads: int | None = None) -> None:
    """Rule ``bench``: one timing run; result JSON with wall time, size and device. A variant
    that needs more cores than the job was given (Snakemake caps a job's threads at --cores) is
    not timed: 4 MPI ranks on 2 cores would time the oversubscription. Its JSON says why."""
    from imagemech.io.thermo import read_loop_times
    from imagemech.lammps import run_lammps_scene

    analysis = load_analysis(scene_json)
    scene = timing_scene(load_scene(scene_json), steps, analysis.get("dynamic_steps"))
    engine, arg = parse_variant(variant)
    Path(result).parent.mkdir(parents=True, exist_ok=True)
    need = cores_needed(variant, culsm_threads)
    if threads is not None and threads < need:
        doc = {"scene": analysis["name"], "variant": variant, "engine": engine, "natoms": analysis["natoms"],
               "nbonds": analysis["nbonds"], "steps": scene.steps, "status": f"not timed: needs {need} cores, "
               f"the job had {threads} (--cores)", "machine": platform.node()}
        Path(result).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        return
    scratch = Path(tempfile.mkdtemp(prefix=f"bench-{variant}-", dir=Path(result).parent))
    try:
        doc: dict[str, Any] = {"scene": analysis["name"], "variant": variant, "engine": engine,
                               "natoms": analysis["natoms"], "nbonds": analysis["nbonds"], "steps": scene.steps}
        if engine == "culsm":
            if not binary:
                raise ValueError(f"bench {variant}: no engine binary given (rule input 'binary')")
            res, prov, _ = run_engine(scene, scratch, binary=binary, backend=str(arg), threads=culsm_threads,
                                      name=f"bench {variant}")
            doc.update({"wall_s": res.wall_s, "backend": prov.get("backend", arg), "threads": culsm_threads,
                        "device": gpu_name() if arg == "cuda" else cpu_model(), "version": prov.get("version", "")})
        else:
            res = run_lammps_scene(scene, scratch, nranks=int(arg), method=method, neighbor=neighbor)
            loops = read_loop_times(res.run.log_path)
            doc.update({"wall_s": res.run.wall_s, "loop_s": float(loops["loop_s"].sum()), "ranks": int(arg),
                        "device": cpu_model(), "version": res.run.version})
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    doc["machine"] = platform.node()
    doc["status"] = "ok"
    Path(result).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def bench_table(results: Sequence[str]) -> pd.DataFrame:
    """Every timing (status "ok") and every variant left untimed (its status says why)."""
    rows = [json.loads(Path(p).read_text(encoding="utf-8")) for p in results]
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    if "status" not in df:
        df["status"] = "ok"
    df["status"] = df["status"].fillna("ok")
    if "wall_s" not in df:
        df["wall_s"] = np.nan
    df["particle_steps_per_s"] = df["natoms"] * df["steps"] / df["wall_s"]
    return df.sort_values(["variant", "natoms"]).reset_index(drop=True)


def variant_label(variant: str) -> str:
    engine, arg = parse_variant(variant)
    if engine == "culsm":
        return "CuLSM 1 CPU" if arg == "cpu" else "CuLSM 1 CPU + 1 GPU"
    return f"LAMMPS {arg} rank" + ("s" if int(arg) > 1 else "")


def bench_figure(df: pd.DataFrame, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True, height_ratios=(2, 1))
    for variant, g in df.groupby("variant", sort=True):
        g = g.sort_values("natoms")
        label = variant_label(variant)
        ax1.loglog(g["natoms"], g["wall_s"], "o-", label=label)
    ax1.set_ylabel("wall time (s)")
    ax1.legend(fontsize=8)
    base = df[df["variant"] == "lammps-1"].set_index("scene")["wall_s"]
    for variant, g in df[df["variant"].str.startswith("culsm")].groupby("variant"):
        g = g[g["scene"].isin(base.index)].sort_values("natoms")
        if not g.empty:
            ax2.semilogx(g["natoms"], base[g["scene"]].to_numpy() / g["wall_s"].to_numpy(), "s-",
                         label=f"{variant_label(variant)} vs LAMMPS 1 rank")
    ax2.axhline(1.0, color="0.5", lw=0.8)
    ax2.set_ylabel("speedup")
    ax2.set_xlabel("particles")
    if ax2.lines[1:]:
        ax2.legend(fontsize=8)
    steps = sorted(set(df["steps"]))
    fig.suptitle(f"Wall time against particle number ({', '.join(map(str, steps))} steps; cf. paper Fig. 7)",
                 fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def bench_table_step(results: Sequence[str], table: str, plot: str) -> None:
    """Rule ``bench_table``: all timings in one table and Fig. 7."""
    from imagemech.analysis.tables import write_table

    df = bench_table([str(p) for p in results])
    timed = df[df["status"] == "ok"]
    if not np.isfinite(timed["wall_s"]).all():
        raise ValueError("a timing run reported no wall time")
    write_table(df, table)
    bench_figure(timed, plot)
