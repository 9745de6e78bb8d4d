"""A typed description of one LSM simulation, and its CuLSM command script.

The same :class:`Scene` produces the CuLSM script (:func:`to_culsm_script`, format of
``culsm_src/README.md``) and the matched LAMMPS input (:func:`imagemech.lammps.input.to_lammps_input`).
Paths of outputs (dumps, thermo, final data file) are kept as given: relative ones land in the
working directory the engine runs in (both CuLSM and LAMMPS resolve relative paths against the
current directory, not the script's folder; the runners use the run folder as both).  The data
file path is written resolved, so both engines read the same file wherever they run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

SpringStyle = Literal["leb", "lecs", "cut"]
DUMP_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "sxx", "syy", "szz", "sxy", "sxz", "syz")
DEFAULT_DUMP_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz")
STRESS_COLUMNS = ("sxx", "syy", "szz", "sxy", "sxz", "syz")


class SceneError(ValueError):
    """An impossible scene; the message names the field and the problem."""


def _finite_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise SceneError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class Spring:
    """One spring (bond) type.  ``leb``/``cut``: K, R0, RC;  ``lecs``: K, EPSC (R0 per spring)."""

    style: SpringStyle
    k: float
    r0: float | None = None
    rc: float | None = None
    epsc: float | None = None

    def __post_init__(self) -> None:
        if self.style not in ("leb", "lecs", "cut"):
            raise SceneError(f"spring style must be leb, lecs or cut, got {self.style!r}")
        _finite_positive("spring K", self.k)
        if self.style == "lecs":
            if self.epsc is None or self.r0 is not None or self.rc is not None:
                raise SceneError("lecs spring takes K and EPSC only (R0 is each spring's initial length)")
            _finite_positive("lecs EPSC", self.epsc)
        else:
            if self.r0 is None or self.rc is None or self.epsc is not None:
                raise SceneError(f"{self.style} spring takes K, R0 and RC")
            _finite_positive(f"{self.style} R0", self.r0)
            _finite_positive(f"{self.style} RC", self.rc)
            if self.rc <= self.r0:
                raise SceneError(f"{self.style} spring needs RC > R0, got R0={self.r0} RC={self.rc}")

    def cutoff(self, initial_length: float) -> float:
        """RC of a spring of this type with the given initial length."""
        if self.style == "lecs":
            return initial_length * (1.0 + self.epsc)  # type: ignore[operator]
        return self.rc  # type: ignore[return-value]

    def rest_length(self, initial_length: float) -> float:
        return initial_length if self.style == "lecs" else self.r0  # type: ignore[return-value]


Velocity = tuple[float | None, float | None, float | None]
BreakPolicy = Literal["one", "all"]


@dataclass(frozen=True)
class QuasiStatic:
    """Quasi-static loading (CuLSM ``quasistatic``, culsm_src/README.md): ``increments`` load
    increments, each moving every prescribed clamp component by ``dload`` times its velocity, then
    relaxing with FIRE to ``ftol`` (largest force on a free particle) within ``maxiter`` iterations
    (``etol``: relative energy change, 0 = off) and breaking springs beyond their limit by
    ``policy`` until none is left at that load. ``fire_dt`` / ``dmax``: FIRE's initial time step and
    largest move per iteration (None: the engine's defaults).
    """

    dload: float
    increments: int
    ftol: float
    maxiter: int
    etol: float = 0.0
    policy: BreakPolicy = "one"
    fire_dt: float | None = None
    dmax: float | None = None

    def __post_init__(self) -> None:
        _finite_positive("quasistatic dload", self.dload)
        _finite_positive("quasistatic ftol", self.ftol)
        if self.increments < 0:
            raise SceneError(f"quasistatic increments must be >= 0, got {self.increments}")
        if self.maxiter < 1:
            raise SceneError(f"quasistatic maxiter must be >= 1, got {self.maxiter}")
        if not (math.isfinite(self.etol) and self.etol >= 0):
            raise SceneError(f"quasistatic etol must be finite and >= 0, got {self.etol}")
        if self.policy not in ("one", "all"):
            raise SceneError(f"quasistatic break policy must be 'one' or 'all', got {self.policy!r}")
        for name in ("fire_dt", "dmax"):
            if getattr(self, name) is not None:
                _finite_positive(f"quasistatic {name}", getattr(self, name))


@dataclass(frozen=True)
class Clamp:
    """Particles of ``type`` move rigidly at ``velocity``; a ``None`` component is free."""

    type: int
    velocity: Velocity

    def __post_init__(self) -> None:
        if self.type < 1:
            raise SceneError(f"clamp type must be >= 1, got {self.type}")
        if len(self.velocity) != 3:
            raise SceneError(f"clamp velocity needs 3 components (None = free), got {self.velocity!r}")
        for c in self.velocity:
            if c is not None and not math.isfinite(c):
                raise SceneError(f"clamp velocity component must be finite or None, got {c!r}")


@dataclass(frozen=True)
class Dump:
    """A LAMMPS text dump every ``every`` steps; ``%d`` in ``pattern`` becomes the step."""

    pattern: str
    every: int
    columns: tuple[str, ...] = DEFAULT_DUMP_COLUMNS

    def __post_init__(self) -> None:
        if self.every < 1:
            raise SceneError(f"dump every must be >= 1, got {self.every}")
        unknown = [c for c in self.columns if c not in DUMP_COLUMNS]
        if unknown or not self.columns:
            raise SceneError(f"dump columns {unknown or '[]'} not in {DUMP_COLUMNS}")
        if "%d" in self.pattern.replace("%d", "", 1):
            raise SceneError(f"dump pattern has more than one %d: {self.pattern}")

    @property
    def wants_stress(self) -> bool:
        return any(c in STRESS_COLUMNS for c in self.columns)


@dataclass(frozen=True)
class Scene:
    """Everything both engines need for one run."""

    data_file: Path
    springs: Mapping[int, Spring]
    dt: float
    steps: int
    masses: Mapping[int, float] = field(default_factory=dict)
    clamps: tuple[Clamp, ...] = ()
    damping: float = 0.0
    dumps: tuple[Dump, ...] = ()
    thermo_every: int = 0
    thermo_file: str = "thermo.csv"
    halt_failure: float | None = None
    write_data: str | None = None
    dimension: int = 2
    quasistatic: QuasiStatic | None = None  # set: `quasistatic` loading instead of `run` (dt, steps unused)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data_file", Path(self.data_file))
        if not self.springs:
            raise SceneError("scene defines no spring types")
        for t in self.springs:
            if t < 1:
                raise SceneError(f"spring type must be >= 1, got {t}")
        for t, m in self.masses.items():
            if t < 1:
                raise SceneError(f"mass type must be >= 1, got {t}")
            _finite_positive(f"mass of type {t}", m)
        _finite_positive("dt", self.dt)
        if self.steps < 0:
            raise SceneError(f"steps must be >= 0, got {self.steps}")
        if not (math.isfinite(self.damping) and self.damping >= 0):
            raise SceneError(f"damping must be finite and >= 0, got {self.damping}")
        if self.thermo_every < 0:
            raise SceneError(f"thermo_every must be >= 0, got {self.thermo_every}")
        types = [c.type for c in self.clamps]
        if len(set(types)) != len(types):
            raise SceneError(f"a type is clamped twice: {types}")
        if self.halt_failure is not None:
            if not 0 < self.halt_failure < 1:
                raise SceneError(f"halt failure fraction must be in (0, 1), got {self.halt_failure}")
            if not self.clamps or self.thermo_every == 0:
                raise SceneError("halt failure needs clamps (the reaction force) and thermo output")
        if self.dimension not in (2, 3):
            raise SceneError(f"dimension must be 2 or 3, got {self.dimension}")

    @property
    def clamp_types(self) -> tuple[int, ...]:
        return tuple(sorted(c.type for c in self.clamps))


def _num(x: float) -> str:
    """Shortest text that reads back to the same float64 (so both engines get identical numbers)."""
    return repr(float(x))


def _vel(c: float | None) -> str:
    return "NULL" if c is None else _num(c)


def to_culsm_script(scene: Scene, *, header: str = "") -> str:
    """The CuLSM command script for ``scene`` (commands of ``culsm_src/README.md``)."""
    out = [f"# CuLSM script written by imagemech{(': ' + header) if header else ''}",
           f"read_data {scene.data_file.resolve()}",
           f"dimension {scene.dimension}"]
    for t, m in sorted(scene.masses.items()):
        out.append(f"mass {t} {_num(m)}")
    for t, s in sorted(scene.springs.items()):
        if s.style == "lecs":
            out.append(f"bond {t} lecs {_num(s.k)} {_num(s.epsc)}")  # type: ignore[arg-type]
        else:
            out.append(f"bond {t} {s.style} {_num(s.k)} {_num(s.r0)} {_num(s.rc)}")  # type: ignore[arg-type]
    for c in sorted(scene.clamps, key=lambda c: c.type):
        out.append(f"fix {c.type} " + " ".join(_vel(v) for v in c.velocity))
    if scene.damping > 0:
        out.append(f"damp {_num(scene.damping)}")
    for d in scene.dumps:
        out.append(f"dump {d.pattern} {d.every} " + " ".join(d.columns))
    if scene.thermo_every:
        out.append(f"thermo {scene.thermo_every} {scene.thermo_file}")
    if scene.halt_failure is not None:
        out.append(f"halt failure {_num(scene.halt_failure)}")
    qs = scene.quasistatic
    if qs is None:
        out.append(f"run {_num(scene.dt)} {scene.steps}")
    else:
        tune = [f"break {qs.policy}"] + ([f"dt {_num(qs.fire_dt)}"] if qs.fire_dt is not None else []) + (
            [f"dmax {_num(qs.dmax)}"] if qs.dmax is not None else [])
        out.append("min_modify " + " ".join(tune))
        out.append(f"quasistatic {_num(qs.dload)} {qs.increments} {_num(qs.ftol)} {qs.maxiter} {_num(qs.etol)}")
    if scene.write_data:
        out.append(f"write_data {scene.write_data}")
    return "\n".join(out) + "\n"


def scene_from_mapping(cfg: Mapping[str, Any], base: Path | str = ".") -> Scene:
    """Build a Scene from a config mapping (YAML), relative ``data_file`` resolved against ``base``.

    Keys: data_file, springs {type: {style, k, r0, rc | epsc}}, dt, steps, masses {type: m},
    clamps [{type, velocity: [vx|null, vy|null, vz|null]}], damping, dumps [{pattern, every,
    columns}], thermo_every, thermo_file, halt_failure, write_data, dimension, quasistatic {dload,
    increments, ftol, maxiter, etol, policy, fire_dt, dmax}.
    """
    known = {"data_file", "springs", "dt", "steps", "masses", "clamps", "damping", "dumps",
             "thermo_every", "thermo_file", "halt_failure", "write_data", "dimension", "quasistatic"}
    unknown = set(cfg) - known
    if unknown:
        raise SceneError(f"unknown scene keys: {sorted(unknown)}")
    for key in ("data_file", "springs", "dt", "steps"):
        if key not in cfg:
            raise SceneError(f"scene lacks required key '{key}'")
    try:
        springs = {int(t): Spring(**s) for t, s in cfg["springs"].items()}
        clamps = tuple(Clamp(int(c["type"]), tuple(c["velocity"])) for c in cfg.get("clamps", ()))
        dumps = tuple(Dump(d["pattern"], int(d["every"]), tuple(d.get("columns", DEFAULT_DUMP_COLUMNS)))
                      for d in cfg.get("dumps", ()))
        qs = QuasiStatic(**cfg["quasistatic"]) if cfg.get("quasistatic") else None
    except (TypeError, KeyError) as exc:
        raise SceneError(f"malformed scene entry: {exc}") from None
    data = Path(cfg["data_file"])
    if not data.is_absolute():
        data = Path(base) / data
    return Scene(data_file=data, springs=springs, dt=float(cfg["dt"]), steps=int(cfg["steps"]),
                 masses={int(t): float(m) for t, m in cfg.get("masses", {}).items()},
                 clamps=clamps, damping=float(cfg.get("damping", 0.0)), dumps=dumps,
                 thermo_every=int(cfg.get("thermo_every", 0)),
                 thermo_file=str(cfg.get("thermo_file", "thermo.csv")),
                 halt_failure=cfg.get("halt_failure"), write_data=cfg.get("write_data"),
                 dimension=int(cfg.get("dimension", 2)), quasistatic=qs)


def to_lammps_input(scene: Scene, **kwargs: Any) -> str:
    """The matched LAMMPS input; see :func:`imagemech.lammps.input.to_lammps_input`."""
    from imagemech.lammps.input import to_lammps_input as _impl

    return _impl(scene, **kwargs)
