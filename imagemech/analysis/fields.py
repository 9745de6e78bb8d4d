"""Per-particle quantities mapped onto a regular grid (the paper's Fig. 6 maps).

Virial stress: dumps hold LAMMPS ``compute stress/atom`` values S_i (pressure x volume units,
positive in tension).  A stress needs a local volume (an area in 2D, thickness 1); two are offered
and each field records which it used:

* ``atom_area`` given: sigma_i = S_i / atom_area per particle (for a triangular lattice of spacing
  r0 each particle owns sqrt(3)/2 r0^2, :func:`triangular_atom_area`), then the mean over a bin;
* otherwise: sigma_bin = (sum of S_i in the bin) / bin area (the Omega of the paper's virial
  formula is the bin), which is insensitive to the lattice geometry but dilutes bins that the
  specimen only partly covers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imagemech.analysis.strain import lagrangian_strain
from imagemech.io.dump import DumpFrame

STRESS_2D = ("sxx", "syy", "sxy")


def triangular_atom_area(r0: float) -> float:
    """Area per particle of a triangular lattice with spacing r0: sqrt(3)/2 r0^2."""
    return 0.5 * np.sqrt(3.0) * r0 * r0


@dataclass(frozen=True)
class GridField:
    """Values on a regular grid: ``values[k, iy, ix]`` for component ``names[k]``; NaN = empty bin."""

    xedges: np.ndarray
    yedges: np.ndarray
    values: np.ndarray
    counts: np.ndarray
    names: tuple[str, ...]
    local_volume: str

    def component(self, name: str) -> np.ndarray:
        return self.values[self.names.index(name)]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (float(self.xedges[0]), float(self.xedges[-1]), float(self.yedges[0]), float(self.yedges[-1]))


def grid_edges(positions: np.ndarray, bins: tuple[int, int],
               extent: tuple[float, float, float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Bin edges covering ``extent`` (xlo, xhi, ylo, yhi), default the positions' bounding box."""
    if extent is None:
        lo, hi = positions[:, :2].min(axis=0), positions[:, :2].max(axis=0)
        pad = 1e-9 * np.maximum(hi - lo, 1.0)
        extent = (lo[0] - pad[0], hi[0] + pad[0], lo[1] - pad[1], hi[1] + pad[1])
    return np.linspace(extent[0], extent[1], bins[0] + 1), np.linspace(extent[2], extent[3], bins[1] + 1)


def grid_field(positions: np.ndarray, values: np.ndarray, names: tuple[str, ...],
               bins: tuple[int, int], *, extent: tuple[float, float, float, float] | None = None,
               mode: str = "mean", local_volume: str = "") -> GridField:
    """Bin per-particle ``values`` (N, k) at ``positions`` (N, >=2): the bin ``mean`` or ``sum/area``."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    if values.shape[1] != len(names) or values.shape[0] != positions.shape[0]:
        raise ValueError(f"values {values.shape} do not match {positions.shape[0]} particles x {len(names)} names")
    if mode not in ("mean", "sum/area"):
        raise ValueError(f"mode must be 'mean' or 'sum/area', got {mode!r}")
    xe, ye = grid_edges(positions, bins, extent)
    px, py = positions[:, 0], positions[:, 1]
    ok = np.isfinite(values).all(axis=1)
    counts, _, _ = np.histogram2d(py[ok], px[ok], bins=(ye, xe))
    out = np.empty((values.shape[1], bins[1], bins[0]))
    area = np.diff(xe)[None, :] * np.diff(ye)[:, None]
    for k in range(values.shape[1]):
        s, _, _ = np.histogram2d(py[ok], px[ok], bins=(ye, xe), weights=values[ok, k])
        with np.errstate(invalid="ignore", divide="ignore"):
            out[k] = s / counts if mode == "mean" else s / area
        out[k][counts == 0] = np.nan
    return GridField(xe, ye, out, counts.astype(np.int64), tuple(names), local_volume)


def stress_field(frame: DumpFrame, bins: tuple[int, int], *, atom_area: float | None = None,
                 extent: tuple[float, float, float, float] | None = None,
                 positions: np.ndarray | None = None) -> GridField:
    """sigma_xx, sigma_yy, sigma_xy on a grid from a dump with stress columns (see module doc).

    ``positions`` default to the frame's; pass the reference positions to bin two engines'
    particles identically.
    """
    S = frame.array(*STRESS_2D)
    pos = frame.positions if positions is None else positions
    names = ("sigma_xx", "sigma_yy", "sigma_xy")
    if atom_area is not None:
        if atom_area <= 0:
            raise ValueError(f"atom_area must be > 0, got {atom_area}")
        return grid_field(pos, S / atom_area, names, bins, extent=extent, mode="mean",
                          local_volume=f"per-particle area {atom_area:.6g}")
    return grid_field(pos, S, names, bins, extent=extent, mode="sum/area", local_volume="bin area")


def strain_field(x_ref: np.ndarray, x: np.ndarray, cutoff: float, bins: tuple[int, int], *,
                 extent: tuple[float, float, float, float] | None = None) -> GridField:
    """Bin means of the Lagrangian strain (exx, eyy, exy), binned at the reference positions."""
    res = lagrangian_strain(x_ref[:, :2], x[:, :2], cutoff)
    c = res.components
    vals = np.column_stack([c["exx"], c["eyy"], c["exy"]])
    return grid_field(x_ref, vals, ("exx", "eyy", "exy"), bins, extent=extent, mode="mean",
                      local_volume=f"Lagrangian strain, neighbours within {cutoff:.6g} (reference)")
