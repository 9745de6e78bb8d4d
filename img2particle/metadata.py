"""Run metadata (``model.meta.json``): provenance and the numbers that describe the model.

No time stamps or host names: the same inputs and code give byte-identical metadata.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import platform
import subprocess
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import scipy

from .model import ParticleModel

FORMAT = "img2particle-metadata/1"


def tool_version() -> str:
    try:
        return importlib_metadata.version("imagemech")
    except importlib_metadata.PackageNotFoundError:
        return "unknown"


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """Commit of the source tree this package runs from, if it is a git checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def environment() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "opencv": cv2.__version__,
    }


def to_jsonable(value: Any) -> Any:
    """Dataclasses, tuples and numpy scalars as plain JSON values."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def array_sha256(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def model_summary(model: ParticleModel) -> dict[str, Any]:
    lattice = model.lattice
    stats = model.stats
    return {
        "box": [list(b) for b in model.box],
        "lattice": {
            "kind": type(lattice).__name__.replace("Lattice", "").lower(),
            **{k: to_jsonable(v) for k, v in dataclasses.asdict(lattice).items()},  # type: ignore[call-overload]
            "sites": stats.lattice_sites,
            "springs": stats.lattice_springs,
        },
        "atoms": model.n_atoms,
        "bonds": model.n_bonds,
        "atoms_per_type": {str(k): v for k, v in model.atom_counts().items()},
        "bonds_per_type": {str(k): v for k, v in model.bond_counts().items()},
        "void_sites": stats.void_sites,
        "notches": to_jsonable(stats.notches),
        "floating_removed": stats.floating_removed,
        "isolated_particles": stats.isolated_particles,
    }


def fractions(model: ParticleModel) -> dict[str, Any]:
    s = model.stats
    return {
        "labels": "index 0 = void, 1..P = phases",
        "image_area": list(s.image_fractions),
        "lattice_sites": list(s.site_fractions),
        "sampling_error": list(s.fraction_sampling_error),
        "sampling_shifts": s.sampling_shifts,
        "error_bound": list(s.fraction_error_bound),
        "particles_by_phase": [None, *s.particle_fractions],
    }
