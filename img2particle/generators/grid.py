"""Pixel grid shared by the generators: shape and pixel-centre coordinates (y up)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

MAX_PIXELS = 1 << 28


def grid_shape(lx: float, ly: float, pixel_size: float) -> tuple[int, int]:
    """(height, width) in pixels of a model of lx x ly at the given pixel size."""
    for name, value in (("lx", lx), ("ly", ly), ("pixel_size", pixel_size)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} {value}: must be > 0")
    width, height = round(lx / pixel_size), round(ly / pixel_size)
    if width < 2 or height < 2:
        raise ParameterError(f"model {lx:g} x {ly:g} at pixel size {pixel_size:g} has fewer than 2 x 2 pixels")
    if width * height > MAX_PIXELS:
        raise ParameterError(f"{width} x {height} pixels is too large (limit {MAX_PIXELS})")
    return height, width


def pixel_centres(shape: tuple[int, int], lx: float, ly: float, rows: slice | None = None) -> np.ndarray:
    """(n, 2) model coordinates of pixel centres, row-major in image order (row 0 at the top)."""
    height, width = shape
    r = np.arange(height)[rows] if rows is not None else np.arange(height)
    x = (np.arange(width) + 0.5) * (lx / width)
    y = ly - (r + 0.5) * (ly / height)
    xy = np.empty((r.size, width, 2))
    xy[:, :, 0] = x[None, :]
    xy[:, :, 1] = y[:, None]
    return xy.reshape(-1, 2)
