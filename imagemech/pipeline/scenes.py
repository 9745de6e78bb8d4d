"""The imagemech :class:`~imagemech.scene.Scene` of a scene config, stored as ``scene.json``.

``scene.json`` holds two mappings: ``scene``, in the layout of
:func:`imagemech.scene.scene_from_mapping` (what both engines run: CuLSM directly, LAMMPS through
the matched input), and ``analysis``, what the later stages need to read the run (clamp types,
gauge length, cross-section, strain per step, the dump steps of the requested fields and crack
pattern, the stiff spring constant for the modulus check).

Loading: the two clamp types move apart along the axis, each at strain_rate x gauge / 2, where
the gauge length is the free length between the clamps (innermost clamp rows); the grip strain
(d_upper - d_lower) / gauge then equals strain_rate x time exactly. Quasi-static loading keeps
these velocities: each load increment moves the clamps by DLOAD = strain_step / strain_rate
time units' worth of them (one increment is strain_step of grip strain), and scene.json's
``scene.quasistatic`` mapping (:class:`imagemech.scene.QuasiStatic`) is what both engines run;
the step counter then counts increments, so every "step" below (dumps, fields, the crack
figure) is an increment.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from imagemech.analysis.properties import gauge_length, lattice_cross_section, longitudinal_wave_speed
from imagemech.pipeline.config import dynamic_steps, is_quasistatic, steps_of, strain_label, strain_per_step
from imagemech.pipeline.units import calibration

if TYPE_CHECKING:
    from imagemech.io.datafile import LatticeData

DUMP_PATTERN = "dumps/dump.%d"
THERMO_FILE = "thermo.csv"
FINAL_DATA = "final.data"
BASE_COLUMNS = ("id", "type", "x", "y")
STRESS_COLUMNS = ("sxx", "syy", "sxy")
ALL_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "sxx", "syy", "szz", "sxy", "sxz", "syz")
MAX_DUMPS = 200  # beyond this many dumps the requested steps are rounded to a coarser grid
# Default FTOL of a quasi-static run: the residual force whose slowest mode could change the first
# increment's stress by this fraction (default_ftol).
FTOL_STRESS_FRACTION = 0.01


def step_at(strain: float, per_step: float, steps: int) -> int:
    """Nearest step to a grip strain, within [0, steps]."""
    return int(min(max(round(strain / per_step), 0), steps))


def dump_interval(needed: list[int], steps: int, every: int | None) -> int | None:
    """Steps between dumps: ``every`` if given, else the gcd of the needed steps (not too fine)."""
    if every is not None:
        return int(every)
    needed = [s for s in needed if s > 0]
    if not needed:
        return None
    g = 0
    for s in needed:
        g = math.gcd(g, s)
    return max(g, steps // MAX_DUMPS, 1)


def nearest_dump(step: int, every: int, steps: int) -> int:
    return int(min(round(step / every) * every, (steps // every) * every))


def dump_columns(extra: list[str], fields: bool) -> tuple[str, ...]:
    wanted = set(BASE_COLUMNS) | set(extra) | (set(STRESS_COLUMNS) if fields else set())
    return tuple(c for c in ALL_COLUMNS if c in wanted)


def _spring_style(cfg_springs: list[Mapping[str, Any]], phases: list[int], shell: int) -> str:
    for sp in cfg_springs:
        if sorted(sp["phases"]) == sorted(phases) and sp["shell"] == shell:
            return str(sp["style"])
    return "leb"


def gauge_stiffness(data: LatticeData, stiffness: Mapping[int, float],
                    clamp_types: tuple[int, int]) -> dict[str, float]:
    """Mean, smallest and largest spring constant over the springs of the gauge (those with at
    least one end outside the clamps): K_mean sets the affine (Voigt-like) bound of a
    triangular lattice's modulus, 2 K_mean / sqrt(3), and K_min its softest phase's, 2 K_min / sqrt(3)."""
    import numpy as np

    bi = data.bond_indices()
    clamped = np.isin(data.types, np.asarray(clamp_types, dtype=np.int64))
    gauge = ~(clamped[bi[:, 0]] & clamped[bi[:, 1]])
    if not gauge.any():
        raise ValueError(f"{data.source}: no spring outside the clamps")
    k = np.array([float(stiffness[int(t)]) for t in data.bond_types[gauge]])
    return {"k_mean": float(k.mean()), "k_min": float(k.min()), "k_max": float(k.max())}


def default_ftol(k_mean: float, spacing: float, strain_step: float, gauge: float) -> float:
    """FTOL = 0.01 pi K_mean a^2 strain_step / L0 (docs/validation.md, "Quasi-static protocol").

    FIRE leaves the slowest error for last: a half wave over the gauge, u = d sin(pi x / L0),
    whose largest force on a particle is K d (pi a / L0)^2 and whose change of the clamp
    reaction, relative to the first increment's (K a strain_step per spring), is
    d pi / (L0 strain_step). A relaxation stopped at FTOL therefore misstates the first
    increment's stress by at most FTOL L0 / (pi K a^2 strain_step): this FTOL makes that 1%
    (measured: 0.1-0.5%, and later increments, whose stress is larger, proportionally less).
    """
    return FTOL_STRESS_FRACTION * math.pi * k_mean * spacing**2 * strain_step / gauge


def quasistatic_mapping(cfg: Mapping[str, Any], steps: int, ftol: float) -> dict[str, Any]:
    """scene.json's ``scene.quasistatic``: the arguments of :class:`imagemech.scene.QuasiStatic`."""
    load = cfg["loading"]
    return {"dload": float(load["strain_step"]) / float(load["strain_rate"]), "increments": int(steps),
            "ftol": float(ftol), "maxiter": int(load["maxiter"]), "etol": 0.0, "policy": str(load["break_policy"])}


def poisson_step(cfg: Mapping[str, Any], per_step: float, steps: int) -> int:
    """Increment of the dump Poisson's ratio is read on: analysis.poisson_strain, else the first."""
    strain = cfg["analysis"].get("poisson_strain")
    return max(1, step_at(float(strain), per_step, steps)) if strain is not None else 1


def _seeds(cfg: Mapping[str, Any], images: Mapping[str, Any]) -> dict[str, int]:
    seeds: dict[str, int] = {}
    if "generator" in cfg:
        seeds["generator"] = int(cfg["generator"]["params"].get("seed", 0))
    if "image" in cfg:
        name = cfg["image"]["generated"]
        if name is not None:
            seeds["image"] = int(images[name]["seed"])
        if cfg["segment"]["method"] == "kmeans":
            seeds["kmeans"] = int(cfg["segment"]["seed"])
    return seeds


def lattice_scene(name: str, cfg: Mapping[str, Any], data: str, springs: str,
                  images: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """scene.json content of a lattice scene, from its model files."""
    from imagemech.io.datafile import read_data

    side = json.loads(Path(springs).read_text(encoding="utf-8"))
    if not side.get("clamps"):
        raise ValueError(f"{springs}: the model has no clamps")
    lower, upper = int(side["clamps"]["lower_type"]), int(side["clamps"]["upper_type"])
    d = read_data(data)
    axis_name = cfg["loading"]["axis"]
    axis = "xy".index(axis_name)
    gauge = gauge_length(d.x, d.types, lower, upper, axis)
    spacing = float(cfg["lattice"]["spacing"])
    width = lattice_cross_section(d, axis_name, spacing, cfg["lattice"]["kind"])
    rate, per_step, steps = float(cfg["loading"]["strain_rate"]), strain_per_step(cfg), steps_of(cfg)
    quasistatic = is_quasistatic(cfg)
    v = rate * gauge / 2.0
    across = 0.0 if cfg["loading"]["transverse"] == "fixed" else None

    def velocity(sign: float) -> list[float | None]:
        vel: list[float | None] = [across, across, None]
        vel[axis] = sign * v
        return vel

    out = cfg["outputs"]
    field_strains = [float(e) for e in out["fields"]["strains"]]
    needed = [step_at(e, per_step, steps) for e in field_strains]
    if out["crack_strain"] is not None:
        needed.append(step_at(float(out["crack_strain"]), per_step, steps))
    nu_step = poisson_step(cfg, per_step, steps) if quasistatic else None
    if nu_step is not None:
        needed.append(nu_step)
    every = dump_interval(needed, steps, out["dumps"]["every"])
    dumps = []
    if every is not None:
        dumps.append({"pattern": DUMP_PATTERN, "every": every,
                      "columns": list(dump_columns(list(out["dumps"]["columns"]), bool(field_strains)))})
    springs_map = {}
    k11 = None
    for bt in side["bond_types"]:
        style = _spring_style(list(cfg["springs"]), bt["phases"], bt["shell"])
        springs_map[str(bt["type"])] = {"style": style, "k": bt["K"], "r0": bt["R0"], "rc": bt["RC"]}
        if sorted(bt["phases"]) == [1, 1] and bt["shell"] == 1:
            k11 = float(bt["K"])
    stiffness = gauge_stiffness(d, {int(bt["type"]): float(bt["K"]) for bt in side["bond_types"]}, (lower, upper))
    ftol = cfg["loading"]["ftol"]
    if quasistatic and ftol is None:
        ftol = default_ftol(stiffness["k_mean"], spacing, per_step, gauge)
    scene = {
        "data_file": str(Path(data).resolve()),
        "springs": springs_map,
        "dt": float(cfg["dt"]),
        "steps": steps,
        "masses": {str(t["type"]): float(t["mass"]) for t in side["atom_types"]},
        "clamps": [{"type": lower, "velocity": velocity(-1.0)}, {"type": upper, "velocity": velocity(1.0)}],
        "damping": 0.0 if quasistatic else float(cfg["damping"]),  # a relaxation has no time to damp
        "dumps": dumps,
        "thermo_every": 1 if quasistatic else int(cfg["thermo_every"]),  # a row per increment
        "thermo_file": THERMO_FILE,
        "halt_failure": cfg["loading"]["halt_failure"],
        "write_data": FINAL_DATA,
        "dimension": 2,
    }
    if quasistatic:
        scene["quasistatic"] = quasistatic_mapping(cfg, steps, ftol)
    crack = out["crack_strain"]
    # The peak search skips the grips' start-up transient: startup_transits crossings of the gauge
    # length by the fastest longitudinal wave (a lower bound on the time the waves need).
    wave_speed = longitudinal_wave_speed(d, {int(bt["type"]): float(bt["K"]) for bt in side["bond_types"]},
                                         axis_name, exclude_types=(lower, upper))
    startup_steps = 0 if quasistatic else math.ceil(float(cfg["analysis"]["startup_transits"]) * gauge / wave_speed
                                                    / float(cfg["dt"]))
    analysis = {
        "name": name, "kind": "lattice", "axis": axis_name, "lower": lower, "upper": upper,
        "gauge_length": gauge, "width": width, "spacing": spacing, "strain_per_step": per_step,
        "strain_rate": rate, "steps": steps, "dump_every": every,
        "field_steps": {strain_label(e): nearest_dump(s, every, steps) for e, s in zip(field_strains, needed)}
        if every else {},
        "crack_strain": crack,
        "crack_step": nearest_dump(step_at(float(crack), per_step, steps), every, steps)
        if (crack is not None and every) else None,
        "k11": k11, "lattice": cfg["lattice"]["kind"], "natoms": d.natoms, "nbonds": d.nbonds,
        "fit_window": cfg["analysis"]["fit_window"], "failure_fraction": cfg["analysis"]["failure_fraction"],
        "min_fit_r2": cfg["analysis"]["min_fit_r2"], "wave_speed": wave_speed, "startup_steps": startup_steps,
        "strain_cutoff": out["fields"]["strain_cutoff"], "bins": out["fields"]["bins"],
        "checks": dict(cfg["checks"]), "lammps_twin": bool(out["lammps_twin"]),
        "seeds": _seeds(cfg, images or {}), "description": cfg["description"],
        "loading": cfg["loading"]["mode"], "transverse": cfg["loading"]["transverse"], **stiffness,
        "dynamic_steps": dynamic_steps(cfg),
        "poisson_step": (nearest_dump(nu_step, every, steps) or every) if (nu_step is not None and every) else None,
        "units": calibration(cfg["units"]).as_mapping() if cfg.get("units") is not None else None,
    }
    return {"scene": scene, "analysis": analysis}


def oscillator_scene(name: str, cfg: Mapping[str, Any], data: str) -> dict[str, Any]:
    """scene.json content of the two-particle oscillator (type 2 held at the origin)."""
    osc = cfg["oscillator"]
    steps = steps_of(cfg)
    every = int(osc["every"])
    scene = {
        "data_file": str(Path(data).resolve()),
        # the spring must not break: RC far beyond any stretch of the motion
        "springs": {"1": {"style": "leb", "k": float(osc["k"]), "r0": float(osc["r0"]),
                          "rc": float(osc["r0"]) + 100.0 * abs(float(osc["x0"]) - float(osc["r0"]))}},
        "dt": float(osc["dt"]), "steps": steps,
        "masses": {"1": float(osc["mass"]), "2": float(osc["mass"])},
        "clamps": [{"type": 2, "velocity": [0.0, 0.0, None]}],
        "dumps": [{"pattern": DUMP_PATTERN, "every": every, "columns": ["id", "type", "x", "y", "vx", "vy"]}],
        "thermo_every": every, "thermo_file": THERMO_FILE, "write_data": FINAL_DATA, "dimension": 2,
    }
    analysis = {"name": name, "kind": "oscillator", "steps": steps, "dump_every": every,
                "oscillator": dict(osc), "checks": dict(cfg["checks"]), "natoms": 2, "nbonds": 1,
                "seeds": {}, "description": cfg["description"]}
    return {"scene": scene, "analysis": analysis}


def scene_step(name: str, cfg: Mapping[str, Any], data: str, out: str, springs: Any = None,
               images: Mapping[str, Any] | None = None) -> None:
    """Rule ``scene``: write scene.json; the Scene is built once to check it."""
    if cfg["kind"] == "oscillator":
        doc = oscillator_scene(name, cfg, data)
    else:
        sp = springs if isinstance(springs, str) else str(springs[0])
        doc = lattice_scene(name, cfg, data, sp, images)
    load_scene(doc)  # raises SceneError naming the problem
    Path(out).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def load_scene(doc: Mapping[str, Any] | str | Path):
    """The Scene of a scene.json document (or path)."""
    from imagemech.scene import scene_from_mapping

    if not isinstance(doc, Mapping):
        doc = json.loads(Path(doc).read_text(encoding="utf-8"))
    return scene_from_mapping(doc["scene"])


def load_analysis(path: str | Path) -> dict[str, Any]:
    return json.loads(Path(path).read_text(encoding="utf-8"))["analysis"]
