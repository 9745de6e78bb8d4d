"""The workflow configuration: schema validation, sweep expansion, and the plan of the run.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks keys, types and ranges and fills
in defaults; :func:`check` adds the rules a schema cannot say well (exactly one of generator and
image, a generated image that exists, checks that fit the scene's kind, ...). Both stop with a
message that names the offending key, before any job runs. :func:`make_plan` then decides, per
scene, which stages are needed: the LAMMPS twin only where asked, fields only for the requested
strains, the oscillator analysis only for oscillator scenes.
"""

from __future__ import annotations

import copy
import itertools
import logging
import math
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

log = logging.getLogger(__name__)
REPO_ROOT = Path(__file__).resolve().parents[2]
SCHEMA = REPO_ROOT / "workflow" / "schemas" / "config.schema.yaml"


class ConfigError(ValueError):
    """A configuration that cannot run; the message starts with the key path."""


def validate(cfg: dict[str, Any], schema: Path | str = SCHEMA) -> dict[str, Any]:
    """Validate ``cfg`` in place against the schema (filling defaults), as the Snakefile does.

    Raises :class:`ConfigError` naming the key (the jsonschema error path) and the problem.
    """
    import jsonschema
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate as smk_validate

    _refuse_non_finite(cfg, ())
    try:
        smk_validate(cfg, str(schema))
    except WorkflowError as exc:
        cause = exc.__cause__ or exc.__context__
        while cause is not None and not isinstance(cause, jsonschema.ValidationError):
            cause = cause.__cause__ or cause.__context__
        if cause is None:
            raise ConfigError(str(exc)) from None
        message = cause.message if len(cause.message) <= 300 else cause.message[:300] + " ..."
        raise ConfigError(f"{key_path(cause.absolute_path)}: {message}") from None
    return cfg


def _refuse_non_finite(tree: Any, at: tuple[str | int, ...]) -> None:
    """YAML's .nan and .inf are numbers to JSON schema, and NaN passes every range (it compares
    false): no key of a scene means either, so any of them anywhere is an error naming its key."""
    if isinstance(tree, float) and not math.isfinite(tree):
        raise ConfigError(f"{key_path(at)}: needs a finite number, got {tree}")
    if isinstance(tree, Mapping):
        for k, v in tree.items():
            _refuse_non_finite(v, (*at, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            _refuse_non_finite(v, (*at, i))


@contextmanager
def in_files(paths: Sequence[str | Path]) -> Iterator[None]:
    """A :class:`ConfigError` raised inside names the config file(s) first, as
    ``config/sweep.yaml: sweep.grid.ks: ...`` (the Snakefile knows them; the checks do not)."""
    try:
        yield
    except ConfigError as exc:
        if not paths:
            raise
        raise ConfigError(f"{', '.join(str(p) for p in paths)}: {exc}") from None


def key_path(parts: Any) -> str:
    """``('scenes', 'a', 'springs', 0, 'K')`` -> ``scenes.a.springs[0].K`` (``<config>`` if empty)."""
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "<config>"


# --- sweep -----------------------------------------------------------------------------------

def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return f"{value:g}"
    text = str(value)
    return "".join(c if c.isalnum() or c in ".+-" else "-" for c in text)


def set_path(tree: Any, dotted: str, value: Any, where: str) -> None:
    """Set ``tree[a][b][2][c] = value`` for ``dotted = "a.b.2.c"``; parents must exist."""
    parts = dotted.split(".")
    node = tree
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not _is_index(part) or int(part) >= len(node):
                raise ConfigError(f"{where}: '{'.'.join(parts[:depth + 1])}' is not an item of a list of {len(node)}")
            key: Any = int(part)
        elif isinstance(node, dict):
            if not last and part not in node:
                raise ConfigError(f"{where}: the scene has no key '{'.'.join(parts[:depth + 1])}'")
            key = part
        else:
            raise ConfigError(f"{where}: '{'.'.join(parts[:depth])}' is a value, not a section")
        if last:
            node[key] = copy.deepcopy(value)
        else:
            node = node[key]


@dataclass(frozen=True)
class SweepPoint:
    scene: str
    values: dict[str, Any]  # axis label -> value


def _is_index(part: str) -> bool:
    """A list index in a dotted path: ASCII digits only (str.isdigit also takes '²', which int()
    refuses; found by tests/pipeline/test_config_hypothesis.py)."""
    return part.isascii() and part.isdigit()


def _parts(dotted: str) -> tuple[str | int, ...]:
    return tuple(int(p) if _is_index(p) else p for p in dotted.split("."))


def _causes(axis: tuple[str | int, ...], at: tuple[str | int, ...], problem: str) -> bool:
    """Setting key ``axis`` explains ``problem`` at key ``at``: it set that key or a section
    holding it, or set a key right inside it that the problem names (an unknown key, one of two
    alternatives)."""
    if at[:len(axis)] == axis:
        return True
    return (len(axis) == len(at) + 1 and axis[:-1] == at
            and re.search(rf"\b{re.escape(str(axis[-1]))}\b", problem) is not None)


def _grid_error(exc: ConfigError, sweep: Mapping[str, Any], points: list[SweepPoint]) -> ConfigError:
    """``exc`` about an expanded sweep scene (``scenes.NAME.KEY: problem``) named by the grid key
    the user wrote: ``sweep.grid.LABEL: value V for PATH: [KEY: ]problem``; by ``sweep.base.KEY``
    and the point's values when no axis sets KEY. Any other error is returned as it is."""
    location, _, problem = str(exc).partition(": ")
    for point in sorted(points, key=lambda p: -len(p.scene)):  # grid_a1_b2 prefixes grid_a1_b2.5
        head = f"scenes.{point.scene}"
        if location == head or location.startswith(head + "."):
            break
    else:
        return exc
    at = tuple(int(i) if i else k for i, k in re.findall(r"\[(\d+)\]|([^.\[\]]+)", location[len(head):]))
    grid = sweep["grid"]
    causes = [label for label in point.values if _causes(_parts(grid[label]["path"]), at, problem)]
    if not causes:
        values = ", ".join(f"{label}={value!r}" for label, value in point.values.items())
        return ConfigError(f"{key_path(('sweep', 'base', *at))}: {problem} (at the grid point {values})")
    label = causes[-1]  # axes are applied in grid order: the last one to set the key wins
    inside = "" if at in ((), _parts(grid[label]["path"])) else f"{key_path(at)}: "
    return ConfigError(f"sweep.grid.{label}: value {point.values[label]!r} for {grid[label]['path']}: {inside}{problem}")


def expand_sweep(sweep: Mapping[str, Any]) -> tuple[dict[str, dict[str, Any]], list[SweepPoint]]:
    """Every combination of the grid's axes applied to the base scene, named NAME_LABELVALUE_..."""
    labels = list(sweep["grid"])
    scenes: dict[str, dict[str, Any]] = {}
    points: list[SweepPoint] = []
    for combo in itertools.product(*(sweep["grid"][label]["values"] for label in labels)):
        scene = copy.deepcopy(sweep["base"])
        for label, value in zip(labels, combo):
            set_path(scene, sweep["grid"][label]["path"], value, f"sweep.grid.{label}.path")
        name = sweep.get("name", "grid") + "".join(f"_{label}{_format_value(v)}" for label, v in zip(labels, combo))
        if name in scenes:
            raise ConfigError(f"sweep.grid: two grid points give the scene name {name!r}")
        scenes[name] = scene
        points.append(SweepPoint(name, dict(zip(labels, combo))))
    return scenes, points


# --- semantic checks ---------------------------------------------------------------------------

def is_quasistatic(scene: Mapping[str, Any]) -> bool:
    """Whether a (validated) scene is loaded by quasi-static increments."""
    return scene["kind"] == "lattice" and scene["loading"].get("mode", "dynamic") == "quasistatic"


def steps_of(scene: Mapping[str, Any]) -> int:
    """Number of time steps of a scene (oscillator: duration / dt), or of load increments of a
    quasi-static one: ceil(final_strain / strain_step), so the last increment reaches it."""
    if scene["kind"] == "oscillator":
        osc = scene["oscillator"]
        return max(1, int(round(osc["duration"] / osc["dt"])))
    load = scene["loading"]
    if load["steps"] is not None:
        return int(load["steps"])
    if is_quasistatic(scene):
        # round first: 0.08 / 2.5e-4 is 320.00000000000006 in floating point, 320 increments
        return max(1, math.ceil(round(load["final_strain"] / load["strain_step"], 9)))
    return dynamic_steps(scene)


def dynamic_steps(scene: Mapping[str, Any]) -> int:
    """Time steps of a lattice scene loaded dynamically at its strain rate and dt (the time loop a
    benchmark of a quasi-static scene runs)."""
    load = scene["loading"]
    if load["steps"] is not None and not is_quasistatic(scene):
        return int(load["steps"])
    final = load["final_strain"] if load["steps"] is None else int(load["steps"]) * load["strain_step"]
    return max(1, int(round(final / (load["strain_rate"] * scene["dt"]))))


def strain_per_step(scene: Mapping[str, Any]) -> float:
    """Grip strain per time step (dynamic: strain_rate x dt) or per load increment (strain_step)."""
    if is_quasistatic(scene):
        return float(scene["loading"]["strain_step"])
    return float(scene["loading"]["strain_rate"]) * float(scene["dt"])


def _check_lattice(name: str, s: Mapping[str, Any], images: Mapping[str, Any]) -> None:
    from imagemech.pipeline.units import check_units

    at = f"scenes.{name}"
    if ("generator" in s) == ("image" in s):
        raise ConfigError(f"{at}: a lattice scene needs exactly one of 'generator' and 'image'")
    if "image" in s:
        img = s["image"]
        if (img["generated"] is None) == (img["path"] is None):
            raise ConfigError(f"{at}.image: give exactly one of 'generated' and 'path'")
        if img["generated"] is not None and img["generated"] not in images:
            known = ", ".join(images) or "none"
            raise ConfigError(f"{at}.image.generated: no image {img['generated']!r} in the images section (have {known})")
    if s["loading"]["steps"] is None and s["loading"]["final_strain"] is None:
        raise ConfigError(f"{at}.loading: give final_strain or steps")
    seen = set()
    for k, sp in enumerate(s["springs"]):
        key = (min(sp["phases"]), max(sp["phases"]), sp["shell"])
        if key in seen:
            raise ConfigError(f"{at}.springs[{k}]: phases {sp['phases']} shell {sp['shell']} given twice")
        seen.add(key)
        if (sp["RC"] is None) == (sp["epsc"] is None):
            raise ConfigError(f"{at}.springs[{k}]: give exactly one of RC and epsc")
    window = s["analysis"]["fit_window"]
    if window is not None and not window[0] < window[1]:
        raise ConfigError(f"{at}.analysis.fit_window: needs lo < hi, got {window}")
    _check_loading(at, s)
    check_units(at, s)
    if s["checks"]["oscillator_error"] is not None:
        raise ConfigError(f"{at}.checks.oscillator_error: only an oscillator scene has it")
    if s["checks"]["energy_rel_diff"] is not None and not s["outputs"]["lammps_twin"]:
        raise ConfigError(f"{at}.checks.energy_rel_diff: needs outputs.lammps_twin: true")


def _check_loading(at: str, s: Mapping[str, Any]) -> None:
    """Keys that only one loading mode reads, and quasi-static settings that cannot give a result."""
    load, analysis = s["loading"], s["analysis"]
    if not is_quasistatic(s):
        for key, where in (("ftol", "loading"), ("poisson_strain", "analysis")):
            if s[where].get(key) is not None:
                raise ConfigError(f"{at}.{where}.{key}: only quasi-static loading has it (loading.mode: quasistatic)")
        return
    final = load["steps"] * load["strain_step"] if load["steps"] is not None else load["final_strain"]
    if analysis["poisson_strain"] is not None and analysis["poisson_strain"] > final * (1 + 1e-9):
        raise ConfigError(f"{at}.analysis.poisson_strain: {analysis['poisson_strain']:g} is beyond the run's last "
                          f"grip strain {final:g}")
    if load["halt_failure"] is not None and load["halt_failure"] >= analysis["failure_fraction"]:
        raise ConfigError(f"{at}.loading.halt_failure: {load['halt_failure']:g} stops the run before the stress "
                          f"falls below analysis.failure_fraction {analysis['failure_fraction']:g} of the peak, so no "
                          "failure strain could be read; choose halt_failure < failure_fraction")


def _check_oscillator(name: str, s: Mapping[str, Any]) -> None:
    at = f"scenes.{name}"
    for key in ("generator", "image", "units"):
        if s.get(key) is not None:
            raise ConfigError(f"{at}.{key}: an oscillator scene has no {key}")
    if s["outputs"]["lammps_twin"]:
        raise ConfigError(f"{at}.outputs.lammps_twin: the oscillator is checked against the analytic solution, not LAMMPS")
    if s["outputs"]["fields"]["strains"]:
        raise ConfigError(f"{at}.outputs.fields: an oscillator has no fields")
    for key in ("energy_rel_diff", "modulus_ratio_tolerance"):
        if s["checks"][key] is not None:
            raise ConfigError(f"{at}.checks.{key}: only a lattice scene has it")
    osc = s["oscillator"]
    if osc["x0"] == osc["r0"]:
        raise ConfigError(f"{at}.oscillator.x0: equals r0, so nothing moves")


def check(cfg: Mapping[str, Any], scenes: Mapping[str, Mapping[str, Any]]) -> None:
    """Cross-key rules of a validated config (and its expanded sweep scenes)."""
    if not scenes:
        raise ConfigError("scenes: the configuration defines no scene (and no sweep)")
    for name, s in scenes.items():
        if s["kind"] == "oscillator":
            _check_oscillator(name, s)
        else:
            _check_lattice(name, s, cfg["images"])
    for k, name in enumerate(cfg["bench"]["scenes"]):
        if name not in scenes:
            raise ConfigError(f"bench.scenes[{k}]: no scene {name!r}")
        if scenes[name]["kind"] != "lattice":
            raise ConfigError(f"bench.scenes[{k}]: {name!r} is not a lattice scene")


# --- plan ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Plan:
    """Which stages each scene needs, decided once from the validated config."""

    scenes: dict[str, dict[str, Any]]
    images: tuple[str, ...]            # generated images actually used
    lattice: tuple[str, ...]
    oscillators: tuple[str, ...]
    segmented: tuple[str, ...]         # image scenes (segmentation stage)
    generated: tuple[str, ...]         # generator scenes
    twins: tuple[str, ...]             # scenes with a LAMMPS twin
    fields: dict[str, tuple[float, ...]]  # scene -> requested field strains
    backend: dict[str, str]            # scene -> culsm --backend value
    gpu: dict[str, int]                # scene -> GPUs its CuLSM run requests
    bench: tuple[tuple[str, str], ...]  # (scene, variant)
    sweep: tuple[SweepPoint, ...] = ()
    gpu_present: bool = False
    notes: tuple[str, ...] = field(default=())

    def scene_regex(self, names: tuple[str, ...] | list[str]) -> str:
        """A wildcard constraint matching exactly ``names`` (never the empty string)."""
        import re

        return "|".join(re.escape(n) for n in names) or "(?!)"

    @property
    def has_sweep(self) -> bool:
        return bool(self.sweep)


def bench_variants(bench: Mapping[str, Any], gpu_present: bool) -> tuple[list[str], list[str]]:
    """Variants to time (culsm-cpu, culsm-cuda, lammps-N) and notes on what was dropped."""
    variants, notes = [], []
    for b in bench["culsm_backends"]:
        if b == "cuda" and not gpu_present:
            notes.append("bench: no GPU on this machine, culsm-cuda is not timed")
            continue
        variants.append(f"culsm-{b}")
    variants += [f"lammps-{n}" for n in bench["lammps_ranks"]]
    return list(dict.fromkeys(variants)), notes


def resolve_backend(scene: Mapping[str, Any], engine: Mapping[str, Any], gpu_present: bool) -> tuple[str, int]:
    """(value of culsm --backend, GPUs to request). auto asks for a GPU where one is present."""
    backend = scene["backend"] or engine["backend"]
    if backend == "cuda":
        return "cuda", 1
    if backend == "auto":
        return "auto", 1 if gpu_present else 0
    return "cpu", 0


def make_plan(cfg: dict[str, Any], gpu_present: bool = False) -> Plan:
    """Expand the sweep, check the config and decide what runs; ``cfg`` must be validated."""
    from imagemech.pipeline.units import apply_units, poisson_notes

    cfg = copy.deepcopy(cfg)
    scenes: dict[str, dict[str, Any]] = dict(cfg["scenes"])
    points: list[SweepPoint] = []
    if cfg["sweep"] is not None:
        swept, points = expand_sweep(cfg["sweep"])
        clash = sorted(set(swept) & set(scenes))
        if clash:
            raise ConfigError(f"sweep.name: sweep scene {clash[0]!r} has the name of a scene")
        if cfg["sweep"]["base"].get("kind") == "oscillator":
            raise ConfigError("sweep.base: the sweep base must be a lattice scene")
        # the values put in by the grid are checked like any scene's, and named by their grid key
        try:
            validate({"scenes": swept, "images": cfg["images"]})
            for name, s in swept.items():
                _check_lattice(name, s, cfg["images"])
        except ConfigError as exc:
            raise _grid_error(exc, cfg["sweep"], points) from None
        scenes.update(swept)
    check(cfg, scenes)
    notes = []
    for n, s in list(scenes.items()):
        if s["kind"] == "lattice" and s.get("units") is not None:
            scenes[n] = apply_units(s)
            notes += poisson_notes(n, s)
    for note in notes:
        log.warning("%s", note)
    lattice = tuple(n for n, s in scenes.items() if s["kind"] == "lattice")
    osc = tuple(n for n, s in scenes.items() if s["kind"] == "oscillator")
    segmented = tuple(n for n in lattice if "image" in scenes[n])
    images = tuple(dict.fromkeys(scenes[n]["image"]["generated"] for n in segmented
                                 if scenes[n]["image"]["generated"] is not None))
    backend, gpu = {}, {}
    for n, s in scenes.items():
        backend[n], gpu[n] = resolve_backend(s, cfg["engine"], gpu_present)
    variants, bench_notes = bench_variants(cfg["bench"], gpu_present)
    notes += bench_notes
    bench = tuple((n, v) for n in cfg["bench"]["scenes"] for v in variants)
    return Plan(
        scenes=scenes, images=images, lattice=lattice, oscillators=osc, segmented=segmented,
        generated=tuple(n for n in lattice if "generator" in scenes[n]),
        twins=tuple(n for n in lattice if scenes[n]["outputs"]["lammps_twin"]),
        fields={n: tuple(float(e) for e in scenes[n]["outputs"]["fields"]["strains"]) for n in lattice
                if scenes[n]["outputs"]["fields"]["strains"]},
        backend=backend, gpu=gpu, bench=bench, sweep=tuple(points), gpu_present=gpu_present,
        notes=tuple(notes),
    )


def strain_label(strain: float) -> str:
    """File-name form of a strain: 0.02 -> '0.02'."""
    if not math.isfinite(strain):
        raise ConfigError(f"strain {strain} is not finite")
    return f"{strain:g}"
