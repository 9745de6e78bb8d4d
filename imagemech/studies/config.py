"""The ``studies`` section of a workflow config: validation, defaults, and the objects it names.

The main schema (``workflow/schemas/config.schema.yaml``) only requires the section to be a
mapping; :func:`validate` checks it against ``workflow/schemas/studies.schema.yaml`` (filling in
the defaults; ``workflow/rules/studies.smk`` calls it while the workflow is parsed, before any job
runs), then checks what a schema cannot say: the scenes named exist and are lattice scenes, cadences are
multiples of the thermo interval, the hard cases are known. Errors name the key as
``studies.accuracy.scenes[1]: ...``.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from imagemech.pipeline.config import REPO_ROOT, ConfigError
from imagemech.pipeline.config import validate as validate_schema
from imagemech.studies.accuracy import Settings
from imagemech.studies.stability import StabilityScene

SCHEMA = REPO_ROOT / "workflow" / "schemas" / "studies.schema.yaml"


def validate(section: Mapping[str, Any] | None, scenes: Mapping[str, Mapping[str, Any]],
             schema: Path | str = SCHEMA) -> dict[str, Any]:
    """The studies section with defaults filled in; ``scenes`` are the run's (expanded) scenes."""
    cfg = copy.deepcopy(dict(section or {}))
    try:
        validate_schema(cfg, schema)
    except ConfigError as exc:
        text = str(exc)
        raise ConfigError("studies" + ("" if text.startswith("<config>") else ".") + text.replace("<config>", "", 1)) from None
    for study in ("accuracy", "fig7"):
        if study not in cfg["run"]:
            continue
        names = cfg[study]["scenes"]
        if not names:
            raise ConfigError(f"studies.{study}.scenes: the study is in studies.run but names no scene")
        for k, name in enumerate(names):
            if name not in scenes:
                raise ConfigError(f"studies.{study}.scenes[{k}]: no scene {name!r} in the scenes section")
            if scenes[name]["kind"] != "lattice":
                raise ConfigError(f"studies.{study}.scenes[{k}]: {name!r} is not a lattice scene")
    acc = cfg["accuracy"]
    try:
        accuracy_settings(acc)
    except ValueError as exc:
        raise ConfigError(f"studies.{exc}") from None
    if "stability" in cfg["run"] and not cfg["stability"]["scenes"]:
        raise ConfigError("studies.stability.scenes: the study is in studies.run but defines no scene")
    lo, hi = cfg["rate"]["fit_window"]
    if not lo < hi:
        raise ConfigError(f"studies.rate.fit_window: needs lo < hi, got [{lo}, {hi}]")
    pairs = cfg["rate"]["springs"]
    missing = [p for p in ("1-1", "1-2", "2-2") if p not in pairs and p[::-1] not in pairs]
    if missing:
        raise ConfigError(f"studies.rate.springs: every phase pair needs a spring, missing {missing}")
    for name, s in cfg["stability"]["scenes"].items():
        if "2" in "".join(s["stiffness"]) and s["inclusion_radius"] <= 0:
            raise ConfigError(f"studies.stability.scenes.{name}.stiffness: phase 2 needs inclusion_radius > 0")
        if s["inclusion_radius"] > 0:
            missing = [p for p in ("1-1", "1-2", "2-2") if p not in s["stiffness"] and p[::-1] not in s["stiffness"]]
            if missing:
                raise ConfigError(f"studies.stability.scenes.{name}.stiffness: a two-phase scene needs {missing}")
    return cfg


def accuracy_settings(acc: Mapping[str, Any]) -> Settings:
    """The :class:`~imagemech.studies.accuracy.Settings` of a validated accuracy section."""
    return Settings(thermo_time=float(acc["thermo_time"]), dt_fractions=tuple(float(f) for f in acc["dt_fractions"]),
                    refinement=int(acc["refinement"]), position_fraction=float(acc["position_fraction"]),
                    precisions=tuple(acc["precisions"]), backends=tuple(acc["backends"]),
                    threads=tuple(int(t) for t in acc["threads"]),
                    cadences={str(k): (None if v is None else float(v)) for k, v in acc["cadences"].items()},
                    repeats=int(acc["repeats"]), asymptotic_limit=float(acc["asymptotic_limit"]))


def stability_scene(name: str, s: Mapping[str, Any]) -> StabilityScene:
    stiffness = {(int(k[0]), int(k[2])): float(v) for k, v in s["stiffness"].items()}
    return StabilityScene(name=name, nx=int(s["nx"]), ny=int(s["ny"]), stiffness=stiffness,
                          masses={int(p): float(m) for p, m in s["masses"].items()},
                          inclusion_radius=float(s["inclusion_radius"]), velocity=float(s["velocity"]),
                          seed=int(s["seed"]), description=str(s["description"]))


def report_inputs(cfg: Mapping[str, Any], results: str) -> dict[str, Any]:
    """The files of the studies in ``cfg['run']`` that the report reads, by report argument."""
    out: dict[str, Any] = {}
    run = cfg["run"]
    if "accuracy" in run:
        out.update(accuracy=f"{results}/accuracy/table.csv", recommended=f"{results}/accuracy/recommended.csv",
                   orders=f"{results}/accuracy/orders.csv", pareto=f"{results}/accuracy/pareto.png",
                   convergence=f"{results}/accuracy/convergence.png",
                   accuracy_meta=[f"{results}/accuracy/{s}/meta.json" for s in cfg["accuracy"]["scenes"]])
    if "stability" in run:
        out["stability"] = f"{results}/stability/thresholds.csv"
    if "drift" in run:
        out.update(drift=f"{results}/drift/drift.csv", drift_plot=f"{results}/drift/energy_error.png")
    if "hardcases" in run:
        out["hardcases"] = f"{results}/hardcases/table.csv"
    if "griffith" in run:
        out.update(griffith=f"{results}/griffith/table.csv", griffith_fits=f"{results}/griffith/fits.csv",
                   griffith_sizes=f"{results}/griffith/sizes.csv", griffith_checks=f"{results}/griffith/checks.csv",
                   griffith_plot=f"{results}/griffith/griffith.png")
    if "rate" in run:
        out.update(rate=f"{results}/rate/table.csv", rate_checks=f"{results}/rate/checks.csv",
                   rate_plot=f"{results}/rate/rate.png")
    if "fig7" in run:
        out.update(fig7=f"{results}/fig7/walltime.csv", speedups=f"{results}/fig7/speedups.csv",
                   fig7_plot=f"{results}/fig7/fig7_walltime.png")
    return out


def griffith_plates(cfg: Mapping[str, Any]) -> list[str]:
    """Names of the Griffith study's engine runs (``<2c/W>-<policy>``; 0: the uncracked plate)."""
    from imagemech.studies.griffith import plate_name, plates

    return [plate_name(r, p) for r, p in plates(cfg["griffith"])]


def rate_protocols(cfg: Mapping[str, Any]) -> list[str]:
    """Names of the rate study's runs: ``quasistatic`` and ``rate<r>`` per strain rate."""
    from imagemech.studies.rate import protocols

    return protocols(cfg["rate"])


def fig7_threads(cfg: Mapping[str, Any]) -> int:
    """Cores a Fig. 7 job reserves: the most threads or MPI ranks any of its variants uses."""
    from imagemech.studies.fig7 import parse_variant

    return max(parse_variant(v).threads for v in cfg["fig7"]["variants"])


def records_path(cfg: Mapping[str, Any], repo: Path | str, study: str = "fig7") -> str | None:
    """The GPU-record file of ``study`` (fig7 or accuracy), resolved against the repository; None
    when not configured or absent (a study without GPU records is still complete: its CUDA rows
    say "no GPU here")."""
    rel = cfg[study]["records"]
    if not rel:
        return None
    path = Path(rel) if Path(rel).is_absolute() else Path(repo) / rel
    return str(path) if path.is_file() else None
