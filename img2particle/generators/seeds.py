"""Seed-point styles of the original ImgGenerator (cell centres of a foam).

square / hexagonal: regular arrangements with pitch (lx + ly) / (2 sqrt(n)), centred in the box
as in the original; random: uniform; poisson: Poisson-disk sample (scipy.stats.qmc) thinned to
n; fibonacci: the golden-angle (sunflower) spiral, r_k ~ sqrt(k + 1/2), covering the box.
Points may lie slightly outside the box; the foam is cut by the box like the original's.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

SeedStyle = Literal["poisson", "hexagonal", "square", "random", "fibonacci"]
STYLES: tuple[str, ...] = ("poisson", "hexagonal", "square", "random", "fibonacci")
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def _centred(points: np.ndarray, lx: float, ly: float) -> np.ndarray:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return points - (lo + hi) / 2.0 + np.array([lx / 2.0, ly / 2.0])


def seed_points(style: str, n: int, lx: float, ly: float, rng: np.random.Generator) -> np.ndarray:
    """(m, 2) seed points; m = n except for the regular styles, which fill the box at pitch."""
    pitch = (lx + ly) / (2.0 * math.sqrt(n))
    if style == "random":
        return rng.uniform([0.0, 0.0], [lx, ly], size=(n, 2))
    if style == "square":
        i, j = np.meshgrid(np.arange(round(lx / pitch) + 1), np.arange(round(ly / pitch) + 1))
        return _centred(np.column_stack([i.ravel(), j.ravel()]) * pitch, lx, ly)
    if style == "hexagonal":
        row = pitch * math.sqrt(3.0) / 2.0
        i, j = np.meshgrid(np.arange(round(lx / pitch) + 2), np.arange(round(ly / row) + 1))
        x = (i + 0.5 * (j % 2)) * pitch
        return _centred(np.column_stack([x.ravel(), (j * row).ravel()]), lx, ly)
    if style == "poisson":
        # maximal random packings reach ~0.55 disk coverage: radius 0.75 sqrt(A/n) gives > n points
        from scipy.stats import qmc  # local: scipy.stats costs ~2 s to import
        engine = qmc.PoissonDisk(2, radius=0.75 * math.sqrt(lx * ly / n), l_bounds=[0, 0], u_bounds=[lx, ly], rng=rng)
        points = engine.fill_space()
        return points[rng.permutation(points.shape[0])[:n]]
    if style == "fibonacci":
        k = np.arange(n) + 0.5
        radius = 0.5 * math.hypot(lx, ly) * np.sqrt(k / n)
        theta = k * GOLDEN_ANGLE
        return np.column_stack([lx / 2.0 + radius * np.cos(theta), ly / 2.0 + radius * np.sin(theta)])
    raise ValueError(style)
