"""Lattices and their exact nearest-neighbour topology.

Sites are numbered row-major (x fastest, then y; z slowest for a future 3D lattice), which is
spatially local, and springs come from fixed neighbour *offsets* on the index grid: no distance
search. Each spring is listed once, from its lower site, in site order and then slot order.

A lattice is anything implementing :class:`Lattice`; an FCC lattice for voxel stacks will
implement the same protocol with a 3D grid (shape (nx, ny, nz)) and a 4-site basis expressed as
more offset slots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, Sequence

import numpy as np

from .errors import ParameterError

LatticeKind = Literal["triangular", "square"]


@dataclass(frozen=True)
class LatticeParams:
    """Which lattice and its spacing (nearest-neighbour distance)."""

    kind: LatticeKind = "triangular"
    spacing: float = 10.0
    shells: int = 1  # neighbour shells that get springs (square: 1 or 2; triangular: 1)

    def validate(self) -> None:
        if self.kind not in ("triangular", "square"):
            raise ParameterError(f"unknown lattice {self.kind!r} (choose triangular or square)")
        if not (math.isfinite(self.spacing) and self.spacing > 0):
            raise ParameterError(f"lattice spacing {self.spacing:g}: must be > 0")
        max_shells = 2 if self.kind == "square" else 1
        if not 1 <= self.shells <= max_shells:
            raise ParameterError(f"shells {self.shells}: a {self.kind} lattice supports 1..{max_shells}")


@dataclass(frozen=True)
class Topology:
    """Springs of a lattice as pairs of site indices (i < j) with their neighbour shell."""

    pairs: np.ndarray  # (M, 2) int32 or int64
    shell: np.ndarray  # (M,) int8, 1 = nearest neighbours


class Lattice(Protocol):
    """What the model builder needs from a lattice."""

    @property
    def dim(self) -> int: ...

    @property
    def spacing(self) -> float: ...

    @property
    def n_sites(self) -> int: ...

    @property
    def shell_distances(self) -> tuple[float, ...]:
        """Spring rest distance of each shell in use (index 0 = shell 1)."""
        ...

    @property
    def cell_volume(self) -> float:
        """Area (2D) or volume (3D) per site."""
        ...

    @property
    def cell_diameter(self) -> float:
        """Diameter of the circumscribed circle of a site's Voronoi cell."""
        ...

    @property
    def primitive_vectors(self) -> np.ndarray:
        """(dim, dim) rows spanning the lattice's translations (a shift by one maps it onto itself)."""
        ...

    def positions(self) -> np.ndarray:
        """(n_sites, dim) float64 coordinates in site order."""
        ...

    def site_groups(self) -> list[tuple[np.ndarray, ...]]:
        """The sites as a union of Cartesian products: per group, 1D coordinates per axis (x first).

        Lets a field be sampled on the whole lattice with 1D index arithmetic only (used for the
        sampling error, where the lattice is sampled at many placements).
        """
        ...

    def topology(self) -> Topology: ...


def index_dtype(n: int) -> type[np.integer]:
    """Smallest signed integer type able to hold site indices 0..n-1 (and -1)."""
    return np.int32 if n < 2**31 - 1 else np.int64


@dataclass(frozen=True)
class _Slot:
    """Neighbour offset (di, dj) on the grid, per row parity, and its shell."""

    even: tuple[int, int]
    odd: tuple[int, int]
    shell: int


def _grid_topology(nx: int, ny: int, slots: Sequence[_Slot]) -> Topology:
    """Springs from offsets on an nx x ny row-major grid (vectorised; no distance search)."""
    n = nx * ny
    dtype = index_dtype(n)
    i = np.arange(nx, dtype=dtype)[None, :]
    j = np.arange(ny, dtype=dtype)[:, None]
    odd = (np.arange(ny) % 2 == 1)[:, None]
    columns: list[np.ndarray] = []
    for slot in slots:
        di = np.where(odd, slot.odd[0], slot.even[0]).astype(dtype)
        dj = np.where(odd, slot.odd[1], slot.even[1]).astype(dtype)
        ni, nj = i + di, j + dj
        valid = (ni >= 0) & (ni < nx) & (nj >= 0) & (nj < ny)
        columns.append(np.where(valid, nj * nx + ni, -1).astype(dtype).ravel())
    neighbour = np.stack(columns, axis=1)  # (n, K): row-major flattening gives site, then slot order
    del columns
    valid = neighbour >= 0
    first = np.broadcast_to(np.arange(n, dtype=dtype)[:, None], neighbour.shape)[valid]
    second = neighbour[valid]
    shell = np.broadcast_to(np.array([s.shell for s in slots], dtype=np.int8)[None, :], neighbour.shape)[valid]
    return Topology(np.stack([first, second], axis=1), shell)


@dataclass(frozen=True)
class TriangularLattice:
    """Hexagonal packing (the paper's): rows along x, odd rows shifted by s/2, row pitch s*sqrt(3)/2.

    Every interior site has 6 nearest neighbours at distance s.
    """

    nx: int
    ny: int
    spacing: float
    origin: tuple[float, float] = (0.0, 0.0)

    dim = 2

    @property
    def row_pitch(self) -> float:
        return self.spacing * math.sqrt(3.0) / 2.0

    @property
    def n_sites(self) -> int:
        return self.nx * self.ny

    @property
    def shell_distances(self) -> tuple[float, ...]:
        return (self.spacing,)

    @property
    def cell_volume(self) -> float:
        return self.spacing * self.row_pitch

    @property
    def cell_diameter(self) -> float:
        return 2.0 * self.spacing / math.sqrt(3.0)

    @property
    def primitive_vectors(self) -> np.ndarray:
        return np.array([[self.spacing, 0.0], [0.5 * self.spacing, self.row_pitch]])

    @property
    def size(self) -> tuple[float, float]:
        """Extent of the sites' bounding box."""
        shift = 0.5 if self.ny > 1 else 0.0
        return ((self.nx - 1 + shift) * self.spacing, (self.ny - 1) * self.row_pitch)

    def positions(self) -> np.ndarray:
        i = np.arange(self.nx, dtype=np.float64)[None, :]
        j = np.arange(self.ny)[:, None]
        xy = np.empty((self.ny, self.nx, 2))
        xy[:, :, 0] = self.origin[0] + (i + 0.5 * (j % 2)) * self.spacing
        xy[:, :, 1] = self.origin[1] + j.astype(np.float64) * self.row_pitch
        return xy.reshape(-1, 2)

    def site_groups(self) -> list[tuple[np.ndarray, ...]]:
        x = self.origin[0] + np.arange(self.nx) * self.spacing
        y = self.origin[1] + np.arange(self.ny) * self.row_pitch
        return [(x, y[0::2]), (x + 0.5 * self.spacing, y[1::2])]

    def topology(self) -> Topology:
        # even rows: upper neighbours at columns i-1 and i; odd rows (shifted +s/2): i and i+1
        return _grid_topology(
            self.nx,
            self.ny,
            (_Slot((1, 0), (1, 0), 1), _Slot((-1, 1), (0, 1), 1), _Slot((0, 1), (1, 1), 1)),
        )


@dataclass(frozen=True)
class SquareLattice:
    """Square lattice; shell 1 = 4 axial neighbours at s, shell 2 = 4 diagonal ones at s*sqrt(2).

    With shell 1 only the lattice has no shear stiffness; use shells=2 for a stable solid.
    """

    nx: int
    ny: int
    spacing: float
    origin: tuple[float, float] = (0.0, 0.0)
    shells: int = 1

    dim = 2

    @property
    def n_sites(self) -> int:
        return self.nx * self.ny

    @property
    def shell_distances(self) -> tuple[float, ...]:
        return (self.spacing, self.spacing * math.sqrt(2.0))[: self.shells]

    @property
    def cell_volume(self) -> float:
        return self.spacing * self.spacing

    @property
    def cell_diameter(self) -> float:
        return self.spacing * math.sqrt(2.0)

    @property
    def primitive_vectors(self) -> np.ndarray:
        return np.array([[self.spacing, 0.0], [0.0, self.spacing]])

    @property
    def size(self) -> tuple[float, float]:
        return ((self.nx - 1) * self.spacing, (self.ny - 1) * self.spacing)

    def positions(self) -> np.ndarray:
        xy = np.empty((self.ny, self.nx, 2))
        xy[:, :, 0] = self.origin[0] + np.arange(self.nx, dtype=np.float64)[None, :] * self.spacing
        xy[:, :, 1] = self.origin[1] + np.arange(self.ny, dtype=np.float64)[:, None] * self.spacing
        return xy.reshape(-1, 2)

    def site_groups(self) -> list[tuple[np.ndarray, ...]]:
        return [(self.origin[0] + np.arange(self.nx) * self.spacing, self.origin[1] + np.arange(self.ny) * self.spacing)]

    def topology(self) -> Topology:
        slots = [_Slot((1, 0), (1, 0), 1), _Slot((0, 1), (0, 1), 1)]
        if self.shells >= 2:
            slots += [_Slot((1, 1), (1, 1), 2), _Slot((-1, 1), (-1, 1), 2)]
        return _grid_topology(self.nx, self.ny, slots)


def _count(length: float, step: float, extra: float, axis: str) -> int:
    """Most sites n with (n - 1) * step + extra < length, so that the lattice is strictly inside."""
    n = math.ceil((length - extra) / step) if length > extra else 0
    if n < 2:
        raise ParameterError(f"model {axis} size {length:g} holds fewer than 2 lattice sites at this spacing")
    return n


def fit_lattice(params: LatticeParams, extent: tuple[float, ...]) -> TriangularLattice | SquareLattice:
    """The largest lattice of the given kind and spacing strictly inside [0, extent], centred."""
    params.validate()
    if len(extent) != 2:
        raise ParameterError(f"{params.kind} lattices are 2D; got a {len(extent)}D model")
    lx, ly = extent
    s = params.spacing
    lattice: TriangularLattice | SquareLattice
    if params.kind == "triangular":
        pitch = s * math.sqrt(3.0) / 2.0
        nx, ny = _count(lx, s, 0.5 * s, "x"), _count(ly, pitch, 0.0, "y")
        lattice = TriangularLattice(nx, ny, s)
    else:
        nx, ny = _count(lx, s, 0.0, "x"), _count(ly, s, 0.0, "y")
        lattice = SquareLattice(nx, ny, s, shells=params.shells)
    w, h = lattice.size
    origin = ((lx - w) / 2.0, (ly - h) / 2.0)
    if isinstance(lattice, TriangularLattice):
        return TriangularLattice(nx, ny, s, origin)
    return SquareLattice(nx, ny, s, origin, params.shells)
