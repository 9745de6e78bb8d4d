"""What produced a run: package versions, engine build, commit, machine, GPU, seeds, config."""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping, Sequence

from imagemech.pipeline.bench import cpu_model
from imagemech.pipeline.config import REPO_ROOT

PACKAGES = ("imagemech", "numpy", "scipy", "pandas", "matplotlib", "opencv-python-headless", "lammps", "mpich",
            "ase", "ovito", "snakemake", "pyyaml", "jsonschema")


def package_versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _run(cmd: Sequence[str], cwd: Path | None = None) -> str | None:
    try:
        res = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def git_state(root: Path = REPO_ROOT) -> dict[str, Any]:
    commit = _run(["git", "rev-parse", "HEAD"], root)
    status = _run(["git", "status", "--porcelain", "--untracked-files=no"], root)
    return {"commit": commit, "modified_files": None if status is None else len(status.splitlines()),
            "describe": _run(["git", "describe", "--always", "--dirty"], root)}


def memory_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    return None


def gpus() -> list[dict[str, str]]:
    out = _run(["nvidia-smi", "--query-gpu=name,driver_version,memory.total", "--format=csv,noheader"])
    if not out:
        return []
    rows = []
    for line in out.splitlines():
        parts = [p.strip() for p in line.split(",")]
        rows.append(dict(zip(("name", "driver", "memory"), parts)))
    return rows


def machine() -> dict[str, Any]:
    return {"hostname": platform.node(), "platform": platform.platform(), "cpu": cpu_model(),
            "cpus": os.cpu_count(), "memory_gb": memory_gb(), "gpus": gpus(), "python": platform.python_version()}


def collect(binary: str, runs: Sequence[str], scene_docs: Sequence[str], config: Mapping[str, Any]) -> dict[str, Any]:
    engine = _run([binary, "--version"])
    seeds, engines = {}, {}
    for path in scene_docs:
        analysis = json.loads(Path(path).read_text(encoding="utf-8"))["analysis"]
        seeds[analysis["name"]] = analysis.get("seeds", {})
    for path in runs:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        scene = Path(path).parent.parent.name
        engines[f"{scene}/{doc['engine']}"] = {k: doc.get(k) for k in ("version", "provenance", "backend", "threads",
                                                                       "precision", "ranks", "method", "neighbor",
                                                                       "gpu", "wall_s")}
    text = json.dumps(config, sort_keys=True, default=str)
    return {
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "git": git_state(), "packages": package_versions(),
        "culsm": {"binary": str(Path(binary).resolve()), "version": engine},
        "machine": machine(), "runs": engines, "seeds": seeds,
        "config": config, "config_sha256": hashlib.sha256(text.encode()).hexdigest(),
    }


def provenance_step(binary: str, runs: Sequence[str], scene_docs: Sequence[str], out: str,
                    config: Mapping[str, Any]) -> None:
    """Rule ``provenance``: RESULTS/provenance.json."""
    doc = collect(binary, [str(r) for r in runs], [str(s) for s in scene_docs], config)
    Path(out).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
