"""The paper's Poisson composites: soft circular inclusions in a stiff matrix.

Inclusion centres come from Poisson-disk sampling (``scipy.stats.qmc.PoissonDisk``, minimum
centre distance 2 r + gap, so inclusions never overlap) over the model box; the maximal sample
is thinned uniformly at random to the number of inclusions whose rasterised area (discs clipped
by the box, pixel centres within r) is closest to the requested area fraction. The achieved
fraction is within half an inclusion's area of the request, unless the packing cannot reach it
(an error). Matrix = phase 1, inclusions = ``inclusion_phase`` (2, or 0 for pores).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..phase_field import PhaseField
from .grid import grid_shape


@dataclass(frozen=True)
class PoissonCompositeParams:
    lx: float = 1000.0
    ly: float = 1000.0
    radius: float = 50.0  # inclusion radius (model units)
    area_fraction: float = 0.3  # of the model box covered by inclusions
    gap: float = 0.0  # minimum distance between inclusion surfaces
    pixel_size: float = 1.0
    seed: int = 0
    inclusion_phase: int = 2  # 2: a second (soft) phase; 0: void

    def validate(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ParameterError(f"radius {self.radius}: must be > 0")
        if not 0.0 < self.area_fraction < 1.0:
            raise ParameterError(f"area_fraction {self.area_fraction}: must be in (0, 1)")
        if not (math.isfinite(self.gap) and self.gap >= 0):
            raise ParameterError(f"gap {self.gap}: must be >= 0")
        if self.inclusion_phase not in (0, 2):
            raise ParameterError(f"inclusion_phase {self.inclusion_phase}: must be 2 (soft phase) or 0 (void)")
        if self.radius < 2 * self.pixel_size:
            raise ParameterError(f"radius {self.radius:g} is under 2 pixels of size {self.pixel_size:g}")


def _disc_pixels(centres: np.ndarray, radius: float, shape: tuple[int, int], lx: float, ly: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat pixel indices covered by each disc and the disc number of each (vectorised stencil)."""
    height, width = shape
    dx, dy = lx / width, ly / height
    kx, ky = math.ceil(radius / dx) + 1, math.ceil(radius / dy) + 1
    oc, orow = np.meshgrid(np.arange(-kx, kx + 1), np.arange(-ky, ky + 1))
    oc, orow = oc.ravel(), orow.ravel()
    pixels: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    per_chunk = max(1, (1 << 22) // oc.size)
    for start in range(0, centres.shape[0], per_chunk):
        c = centres[start : start + per_chunk]
        col = np.floor(c[:, 0] / dx).astype(np.int64)[:, None] + oc[None, :]
        row = np.floor((ly - c[:, 1]) / dy).astype(np.int64)[:, None] + orow[None, :]
        px = (col + 0.5) * dx - c[:, 0:1]
        py = (ly - (row + 0.5) * dy) - c[:, 1:2]
        inside = (px * px + py * py <= radius * radius) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
        owner = np.broadcast_to(np.arange(start, start + c.shape[0])[:, None], inside.shape)
        pixels.append((row * width + col)[inside])
        owners.append(owner[inside])
    return np.concatenate(pixels), np.concatenate(owners)


def poisson_composite(p: PoissonCompositeParams) -> tuple[PhaseField, dict[str, Any]]:
    p.validate()
    shape = grid_shape(p.lx, p.ly, p.pixel_size)
    rng = np.random.default_rng(p.seed)
    min_distance = 2.0 * p.radius + p.gap
    from scipy.stats import qmc  # local: scipy.stats costs ~2 s to import
    engine = qmc.PoissonDisk(2, radius=min_distance, l_bounds=[0.0, 0.0], u_bounds=[p.lx, p.ly], rng=rng)
    candidates = engine.fill_space()
    candidates = candidates[rng.permutation(candidates.shape[0])]
    pixels, owners = _disc_pixels(candidates, p.radius, shape, p.lx, p.ly)
    area = np.bincount(owners, minlength=candidates.shape[0])
    total = shape[0] * shape[1]
    cumulative = np.concatenate([[0], np.cumsum(area)]) / total
    n = int(np.argmin(np.abs(cumulative - p.area_fraction)))
    half_disc = math.pi * p.radius**2 / (p.lx * p.ly) / 2.0
    if p.area_fraction - cumulative[n] > half_disc:
        raise ParameterError(
            f"area_fraction {p.area_fraction:g} is out of reach: Poisson-disk packing of radius {p.radius:g} "
            f"(gap {p.gap:g}) gives at most {cumulative[-1]:.3f} in this box"
        )
    labels = np.ones(total, dtype=np.uint8)
    labels[pixels[owners < n]] = p.inclusion_phase
    n_phases = 2 if p.inclusion_phase == 2 else 1
    info = {
        "inclusions": n,
        "candidates": int(candidates.shape[0]),
        # from the labels: a pixel centre exactly between two touching discs is counted once
        "area_fraction": float(np.count_nonzero(labels != 1)) / total,
        "area_fraction_tolerance": half_disc,
        "centres_sha256": _sha(candidates[:n]),
    }
    return PhaseField(labels.reshape(shape), (p.lx, p.ly), n_phases), info


def _sha(a: np.ndarray) -> str:
    import hashlib

    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()
