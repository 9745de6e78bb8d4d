"""Helpers of the workflow tests: paths, a Snakemake runner, config overrides."""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SNAKEFILE = REPO / "Snakefile"
CONFIGS = {name: REPO / "config" / f"{name}.yaml" for name in ("config", "paper", "sweep")}
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


@dataclass
class SmkResult:
    returncode: int
    output: str
    seconds: float


def snakemake(args: list[str], cwd: Path, timeout: float = 900) -> SmkResult:
    """Run the workflow's Snakefile with ``args`` in ``cwd``; stdout and stderr together."""
    exe = str(SNAKEMAKE) if SNAKEMAKE.exists() else "snakemake"
    start = time.perf_counter()
    proc = subprocess.run([exe, "-s", str(SNAKEFILE), *args], cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout, check=False)
    return SmkResult(proc.returncode, proc.stdout, time.perf_counter() - start)


def write_config(path: Path, base: Path, **overrides) -> Path:
    """``base`` YAML with top-level sections updated by ``overrides`` (dicts merged one level)."""
    cfg = yaml.safe_load(base.read_text(encoding="utf-8"))
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(cfg.get(key), dict):
            cfg[key].update(value)
        else:
            cfg[key] = value
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    return path
