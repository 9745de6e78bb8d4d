"""Paper Fig. 7, measured: wall time against particle number for the paper's seven composites.

Variants (``VARIANTS``): CuLSM's CPU backend on 1 and 2 threads, LAMMPS (the matched input of
``imagemech.lammps``) on 1 and 2 MPI ranks with both neighbour settings of the paper (``paper4``:
communication cutoff 4 r0, neighbour list never rebuilt; ``paper100``: 100 r0, rebuilt every 10
steps), and CuLSM's CUDA backend where this machine has a GPU. The paper's run is 100k steps with
dumps every 1000 and thermo every 100; a timing run keeps the scene's outputs (the paper's cadence)
and runs ``steps`` steps, so both the measured wall time and, per step, the time loop are reported;
``projected_100k_s`` = (wall - loop) + loop x 1e5 / steps is labelled as a projection.

GPU numbers come from GPU machines: ``bench/results/fig7_gpu.csv`` holds rows in the same layout
as the measured table (:data:`RECORD_COLUMNS`), written by ``python -m imagemech.studies.fig7``
on that machine (it times ``culsm-cuda`` and, for a same-machine speed-up, ``culsm-cpu-t1``).
A record is shown with its device and machine; speed-ups are only formed between rows of the
same machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import platform
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.pipeline.bench import cpu_model
from imagemech.pipeline.runs import gpu_name
from imagemech.scene import Scene, scene_from_mapping
from imagemech.studies.engine import OK, Capabilities, child_cpu_seconds, probe, run_scene, self_cpu_seconds
from imagemech.studies.timing import interleaved, load_average, median_of

VARIANTS = ("culsm-cpu-t1", "culsm-cpu-t2", "culsm-cuda", "lammps-r1-paper4", "lammps-r2-paper4",
            "lammps-r1-paper100", "lammps-r2-paper100")
RECORD_COLUMNS = ("scene", "natoms", "nbonds", "steps", "variant", "wall_s", "loop_s", "repeats", "device",
                  "machine", "version", "date", "source")
PAPER_STEPS = 100_000


@dataclasses.dataclass(frozen=True)
class Variant:
    engine: str            # culsm or lammps
    backend: str = "cpu"   # culsm
    threads: int = 1       # culsm cpu threads, or LAMMPS ranks
    neighbor: str = ""     # lammps

    @property
    def label(self) -> str:
        if self.engine == "culsm":
            return "culsm-cuda" if self.backend == "cuda" else f"culsm-cpu-t{self.threads}"
        return f"lammps-r{self.threads}-{self.neighbor}"


def parse_variant(label: str) -> Variant:
    parts = label.split("-")
    if label == "culsm-cuda":
        return Variant("culsm", "cuda", 1)
    if len(parts) == 3 and parts[0] == "culsm" and parts[1] == "cpu" and parts[2][:1] == "t" and parts[2][1:].isdigit():
        return Variant("culsm", "cpu", int(parts[2][1:]))
    if len(parts) == 3 and parts[0] == "lammps" and parts[1][:1] == "r" and parts[1][1:].isdigit() \
            and parts[2] in ("paper4", "paper100"):
        return Variant("lammps", "cpu", int(parts[1][1:]), parts[2])
    raise ValueError(f"unknown Fig. 7 variant {label!r} (culsm-cpu-tN, culsm-cuda, lammps-rN-paper4|paper100)")


def variant_label(label: str) -> str:
    v = parse_variant(label)
    if v.engine == "culsm":
        return "CuLSM 1 CPU + 1 GPU" if v.backend == "cuda" else f"CuLSM CPU, {v.threads} thread{'s' * (v.threads > 1)}"
    return f"LAMMPS {v.threads} rank{'s' * (v.threads > 1)}, {'4 r0' if v.neighbor == 'paper4' else '100 r0, Tn = 10'}"


def timing_scene(scene: Scene, steps: int) -> Scene:
    """The scene with its outputs (the paper's cadence) for ``steps`` steps; no final data, no halt."""
    return dataclasses.replace(scene, steps=int(steps), write_data=None, halt_failure=None)


def load_scene_json(path: str | Path) -> tuple[Scene, dict[str, Any]]:
    """Scene and analysis of a scene.json; a data file path that does not exist here (a copy of the
    results on another machine) is looked up beside the scene.json (model/model.data)."""
    path = Path(path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    data = Path(doc["scene"]["data_file"])
    if not data.is_file():
        local = path.parent / "model" / data.name
        if not local.is_file():
            raise FileNotFoundError(f"{path}: data file {data} not found (nor {local})")
        doc["scene"]["data_file"] = str(local)
    return scene_from_mapping(doc["scene"]), doc["analysis"]


def time_scene(scene_json: str | Path, variants: Sequence[str], *, steps: int, repeats: int, caps: Capabilities,
               scratch: Path | str) -> pd.DataFrame:
    """Median wall and loop time of every variant on one scene (repeats interleaved)."""
    from imagemech.io.thermo import read_loop_times
    from imagemech.lammps import run_lammps_scene

    scene, analysis = load_scene_json(scene_json)
    scene = timing_scene(scene, steps)
    scratch = Path(scratch)
    parsed = {label: parse_variant(label) for label in variants}
    runnable = [lab for lab, v in parsed.items() if v.engine == "lammps" or caps.unavailable(v.backend, "float64") is None]

    def one(label: str, r: int) -> tuple[float, float, float, str]:
        """(wall, loop, CPU seconds, version) of one run."""
        v = parsed[label]
        folder = Path(tempfile.mkdtemp(prefix=f"{label}-r{r}-", dir=scratch))
        try:
            if v.engine == "culsm":
                out = run_scene(scene, folder, binary=caps.binary, caps=caps, backend=v.backend,
                                threads=v.threads if v.backend == "cpu" else None, header=f"fig7 {label}")
                if out.status != OK:
                    raise RuntimeError(f"{scene_json}: {label}: {out.status} {out.message}")
                return out.wall_s, out.loop_s, out.cpu_s, caps.version
            for d in scene.dumps:
                (folder / d.pattern).parent.mkdir(parents=True, exist_ok=True)
            c0, s0 = child_cpu_seconds(), self_cpu_seconds()  # 1 rank runs in this process, more under mpiexec
            res = run_lammps_scene(scene, folder, nranks=v.threads, neighbor=v.neighbor)  # type: ignore[arg-type]
            cpu = (child_cpu_seconds() - c0) + (self_cpu_seconds() - s0)
            loop = float(read_loop_times(res.run.log_path)["loop_s"].sum())
            return res.run.wall_s, loop, cpu, f"LAMMPS {res.run.version}"
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    load0 = load_average()
    results = interleaved(runnable, one, repeats)
    load1 = load_average()
    rows = []
    for label in variants:
        v = parsed[label]
        row: dict[str, Any] = {"scene": analysis["name"], "natoms": analysis["natoms"], "nbonds": analysis["nbonds"],
                               "steps": steps, "variant": label}
        if label not in results:
            rows.append({**row, "status": caps.unavailable(v.backend, "float64")})
            continue
        walls = median_of([w for w, _, _, _ in results[label]])
        loops = median_of([lp for _, lp, _, _ in results[label]])
        cpus = median_of([c for _, _, c, _ in results[label]])
        device = (gpu_name() or "GPU") if v.backend == "cuda" else cpu_model()
        rows.append({**row, "status": OK, "wall_s": walls.median_s, "loop_s": loops.median_s, "cpu_s": cpus.median_s,
                     "repeats": repeats, "wall_spread": walls.spread, "device": device, "machine": platform.node(),
                     "version": results[label][0][3], "date": _dt.date.today().isoformat(),
                     "source": "measured", "load_average": f"{load0:.2f}..{load1:.2f}"})
    return pd.DataFrame(rows)


def projected(df: pd.DataFrame, steps: int = PAPER_STEPS) -> pd.Series:
    """(wall - loop) + loop x steps / measured steps: set-up plus the time loop scaled linearly."""
    return (df["wall_s"] - df["loop_s"]) + df["loop_s"] * steps / df["steps"]


def read_records(path: str | Path) -> pd.DataFrame:
    """GPU-machine records (``bench/results/fig7_gpu.csv``); an absent file is an empty table."""
    path = Path(path)
    if not path.is_file():
        return pd.DataFrame(columns=list(RECORD_COLUMNS))
    df = pd.read_csv(path, comment="#")
    missing = [c for c in RECORD_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: columns {missing} missing (need {', '.join(RECORD_COLUMNS)})")
    for c in ("natoms", "nbonds", "steps", "repeats"):
        df[c] = df[c].astype(int)
    for c in ("wall_s", "loop_s"):
        if not np.isfinite(df[c].astype(float)).all() or (df[c].astype(float) <= 0).any():
            raise ValueError(f"{path}: {c} must be finite and > 0 in every row")
    for label in df["variant"]:
        parse_variant(str(label))
    df["status"] = OK
    return df


def combine(measured: Sequence[pd.DataFrame], records: pd.DataFrame) -> pd.DataFrame:
    """The measured rows of this machine and the recorded rows of GPU machines, one table."""
    df = pd.concat([*measured, records], ignore_index=True) if len(records) else pd.concat(list(measured), ignore_index=True)
    ok = df["status"] == OK
    df.loc[ok, "per_step_us"] = df.loc[ok, "loop_s"] / df.loc[ok, "steps"] * 1e6
    df.loc[ok, "particle_steps_per_s"] = df.loc[ok, "natoms"] * df.loc[ok, "steps"] / df.loc[ok, "loop_s"]
    df.loc[ok, "projected_100k_s"] = projected(df[ok])
    # One host is one run of the timings: this machine's measured rows, or the rows recorded in
    # one GPU-machine call (same machine, version and date). Host names alone do not tell lent
    # machines apart (they are often all "vm", like this one).
    recorded = df["source"] != "measured"
    df["host"] = df["machine"].astype(str)
    df.loc[recorded, "host"] = (df.loc[recorded, "machine"].astype(str) + " (recorded, " +
                                df.loc[recorded, "version"].astype(str) + ", " + df.loc[recorded, "date"].astype(str) + ")")
    return df.sort_values(["host", "variant", "natoms"], na_position="first").reset_index(drop=True)


def speedups(df: pd.DataFrame) -> pd.DataFrame:
    """Wall-time ratios within one host (see combine) and step count: every LAMMPS variant over
    CuLSM CPU 1 thread, CuLSM 2 threads over LAMMPS 2 ranks (4 r0), and the GPU over CuLSM CPU 1
    thread."""
    ok = df[df["status"] == OK]
    pairs = [(f"lammps-r{r}-{nb}", "culsm-cpu-t1") for r in (1, 2) for nb in ("paper4", "paper100")]
    pairs += [("lammps-r2-paper4", "culsm-cpu-t2"), ("culsm-cpu-t1", "culsm-cuda")]
    rows = []
    for (host, steps), g in ok.groupby(["host", "steps"]):
        w = g.pivot_table(index=["scene", "natoms"], columns="variant", values="wall_s", aggfunc="first")
        for slow, fast in pairs:
            if slow in w and fast in w:
                for (scene, natoms), ratio in (w[slow] / w[fast]).dropna().items():
                    rows.append({"machine": host, "steps": steps, "scene": scene, "natoms": natoms,
                                 "slower": slow, "faster": fast, "speedup": float(ratio)})
    return pd.DataFrame(rows, columns=["machine", "steps", "scene", "natoms", "slower", "faster", "speedup"])


def figure(df: pd.DataFrame, path: str) -> None:
    """Wall time against particle number (top) and speed-ups (bottom), like the paper's Fig. 7."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[df["status"] == OK]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 8), sharex=True, height_ratios=(2, 1.2))
    styles = {"culsm-cpu-t1": "o-", "culsm-cpu-t2": "s-", "culsm-cuda": "*-"}
    for k, ((_host, steps, variant), g) in enumerate(ok.groupby(["host", "steps", "variant"])):
        g = g.sort_values("natoms")
        where = "" if g["source"].iloc[0] == "measured" else f" [{g['device'].iloc[0]}, recorded, {g['version'].iloc[0]}]"
        ax1.loglog(g["natoms"], g["wall_s"], styles.get(variant, "^--"), ms=5,
                   label=f"{variant_label(variant)}{where} ({steps} steps)")
    ax1.set_ylabel("wall time (s)")
    ax1.legend(fontsize=7)
    sp = speedups(df)
    for (slow, fast, machine), g in sp.groupby(["slower", "faster", "machine"]):
        g = g.sort_values("natoms")
        ax2.semilogx(g["natoms"], g["speedup"], "o-", ms=4, label=f"{variant_label(slow)} / {variant_label(fast)}")
    ax2.axhline(1.0, color="0.5", lw=0.8)
    ax2.set_ylabel("speed-up (wall-time ratio)")
    ax2.set_xlabel("particles")
    if len(sp):
        ax2.legend(fontsize=6, loc="best", framealpha=0.6)
    machines = ", ".join(sorted(set(ok["device"].astype(str))))
    fig.suptitle(f"Wall time against particle number (cf. paper Fig. 7); {machines}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def same_bits(scene_json: str | Path, *, steps: int, caps: Capabilities, scratch: Path | str) -> bool:
    """CPU and CUDA backends on one scene: final state and every thermo row bitwise equal (the
    engine's contract: no FMA contraction, fixed gather order and reduction trees)."""
    scene, _ = load_scene_json(scene_json)
    scene = dataclasses.replace(scene, steps=int(steps), dumps=(), write_data="final.data", halt_failure=None)
    outs = {}
    for backend in ("cpu", "cuda"):
        folder = Path(tempfile.mkdtemp(prefix=f"bits-{backend}-", dir=scratch))
        out = run_scene(scene, folder, binary=caps.binary, caps=caps, backend=backend,
                        threads=None, header=f"fig7 bits {backend}")
        if out.status != OK:
            raise RuntimeError(f"{scene_json}: {backend}: {out.status} {out.message}")
        rows = (folder / scene.thermo_file).read_text(encoding="utf-8").split("\n", 1)[1]  # without provenance
        outs[backend] = ((folder / "final.data").read_bytes(), rows)
        shutil.rmtree(folder, ignore_errors=True)
    return outs["cpu"] == outs["cuda"]


def main(argv: Sequence[str] | None = None) -> int:
    """Record Fig. 7 timings on this machine (a GPU machine) as rows for bench/results/fig7_gpu.csv."""
    ap = argparse.ArgumentParser(prog="python -m imagemech.studies.fig7", description=main.__doc__)
    ap.add_argument("scene_json", nargs="+", help="scene.json files of the composites (RESULTS/scenes/*/scene.json)")
    ap.add_argument("--binary", required=True, help="culsm built with CUDA")
    ap.add_argument("--variants", nargs="+", default=["culsm-cuda", "culsm-cpu-t1"])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--check-bits", type=int, default=0, metavar="STEPS",
                    help="first check that CPU and CUDA give the same bits over STEPS steps on every scene")
    ap.add_argument("--out", required=True, help="CSV to append to (created with a header)")
    args = ap.parse_args(argv)
    caps = probe(args.binary)
    with tempfile.TemporaryDirectory() as scratch:
        if args.check_bits:
            for p in args.scene_json:
                ok = same_bits(p, steps=args.check_bits, caps=caps, scratch=scratch)
                print(f"{p}: CPU and CUDA bitwise equal over {args.check_bits} steps: {ok}", flush=True)
                if not ok:
                    return 1
        tables = [time_scene(p, args.variants, steps=args.steps, repeats=args.repeats, caps=caps, scratch=scratch)
                  for p in args.scene_json]
    df = pd.concat(tables, ignore_index=True)
    df = df[df["status"] == OK].copy()
    df["source"] = "recorded"
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df[list(RECORD_COLUMNS)].to_csv(out, mode="a", header=not out.is_file(), index=False, float_format="%.6g")
    print(df[["scene", "natoms", "variant", "wall_s", "loop_s", "device"]].to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
