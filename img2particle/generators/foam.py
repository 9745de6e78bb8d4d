"""Voronoi foams with a target porosity: the original ImgGenerator, done exactly.

Cell walls are the Voronoi edges of seed points (styles in :mod:`.seeds`). For each pixel
centre the distance to the nearest wall is w = min_j (d_j^2 - d_1^2) / (2 |s_j - s_1|) over
the next seeds j (SciPy cKDTree: seeds have no topology to give neighbours). Pixels with
w <= t are wall (phase 1), the rest pore (void, or phase 2); t is the order statistic that
makes the pore fraction equal to the requested porosity, so no iteration on a wall width is
needed (the original adjusted a drawn line width until the porosity matched).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ParameterError
from ..phase_field import PhaseField
from .grid import grid_shape, pixel_centres
from .seeds import STYLES, SeedStyle, seed_points

NEXT_SEEDS = 4  # wall candidates examined per pixel


def wall_distance(points: np.ndarray, seeds: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
    """Distance from each point to the nearest Voronoi edge of ``seeds``."""
    if seeds.shape[0] < 2:
        raise ParameterError("a foam needs at least 2 cells")
    tree = cKDTree(seeds)
    k = min(NEXT_SEEDS, seeds.shape[0])
    out = np.empty(points.shape[0])
    for start in range(0, points.shape[0], chunk):
        p = points[start : start + chunk]
        d, idx = tree.query(p, k=k)
        sep = np.linalg.norm(seeds[idx[:, 1:]] - seeds[idx[:, :1]], axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = (d[:, 1:] ** 2 - d[:, :1] ** 2) / (2.0 * sep)
        w[~np.isfinite(w)] = np.inf  # coincident seeds have no wall between them
        out[start : start + chunk] = w.min(axis=1)
    return out


def pores_from_distance(w: np.ndarray, porosity: float) -> np.ndarray:
    """Boolean pore mask with exactly round(porosity * n) pores: the points farthest from walls."""
    n_walls = w.size - int(round(porosity * w.size))
    pores = np.ones(w.size, dtype=bool)
    if n_walls > 0:
        walls = np.argpartition(w, n_walls - 1)[:n_walls]
        pores[walls] = False
    return pores


@dataclass(frozen=True)
class FoamParams:
    style: SeedStyle = "poisson"
    lx: float = 256.0
    ly: float = 256.0
    n_cells: int = 256
    porosity: float = 0.6  # pore area fraction
    pixel_size: float = 1.0
    seed: int = 0
    pore_phase: int = 0  # 0: void; 2: a second phase filling the cells

    def validate(self) -> None:
        if self.style not in STYLES:
            raise ParameterError(f"style {self.style!r}: choose one of {', '.join(STYLES)}")
        if self.n_cells < 2:
            raise ParameterError(f"n_cells {self.n_cells}: must be >= 2")
        if not 0.0 < self.porosity < 1.0:
            raise ParameterError(f"porosity {self.porosity}: must be in (0, 1)")
        if self.pore_phase not in (0, 2):
            raise ParameterError(f"pore_phase {self.pore_phase}: must be 0 (void) or 2")


def foam(p: FoamParams) -> tuple[PhaseField, dict[str, Any]]:
    p.validate()
    shape = grid_shape(p.lx, p.ly, p.pixel_size)
    rng = np.random.default_rng(p.seed)
    seeds = seed_points(p.style, p.n_cells, p.lx, p.ly, rng)
    w = wall_distance(pixel_centres(shape, p.lx, p.ly), seeds)
    pores = pores_from_distance(w, p.porosity)
    labels = np.where(pores, np.uint8(p.pore_phase), np.uint8(1)).reshape(shape)
    n_walls = int(np.count_nonzero(~pores))
    info = {
        "cells": int(seeds.shape[0]),
        "porosity": float(pores.mean()),
        "wall_half_width": float(w[~pores].max()) if n_walls else 0.0,
    }
    return PhaseField(labels, (p.lx, p.ly), 2 if p.pore_phase == 2 else 1), info


def foam_in_region(
    points: np.ndarray, region: np.ndarray, n_cells: int, porosity: float, rng: np.random.Generator
) -> np.ndarray:
    """Wall mask of a foam confined to ``region`` (boolean per point), seeds uniform in it."""
    inside = points[region]
    if inside.shape[0] < 2 * n_cells:
        raise ParameterError(f"foam region of {inside.shape[0]} pixels is too small for {n_cells} cells")
    seeds = inside[rng.choice(inside.shape[0], size=n_cells, replace=False)]
    walls = np.zeros(points.shape[0], dtype=bool)
    walls[np.flatnonzero(region)] = ~pores_from_distance(wall_distance(inside, seeds), porosity)
    return walls
