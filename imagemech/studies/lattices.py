"""Small triangular lattices for the stability study and the hard cases (vectorised numpy).

Rows of ``nx`` particles ``r0`` apart, odd rows shifted by r0/2, rows sqrt(3)/2 r0 apart, springs
between nearest neighbours. Particle types: phases ``1..P`` from ``phase_of(x, y)``, then the
clamps: ``P + 1`` the particles of the leftmost column(s), ``P + 2`` the rightmost. Spring types
number the unordered phase pairs (a <= b) in order (1,1), (1,2), ..., (1,P), (2,2), ...; a clamp
particle counts as phase 1. The pipeline's scenes come from img2particle; these are the few
hundred particle scenes whose every parameter a study controls (masses, initial velocities,
pre-stretch, cuts).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from imagemech.io.datafile import LatticeData

PhaseFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


def pair_type(a: int, b: int, n_phases: int) -> int:
    """Spring type of the unordered phase pair (a, b), 1-based, (1,1) = 1, (1,2) = 2, ..."""
    lo, hi = min(a, b), max(a, b)
    if not 1 <= lo <= hi <= n_phases:
        raise ValueError(f"phase pair ({a}, {b}) outside 1..{n_phases}")
    before = sum(n_phases - p + 1 for p in range(1, lo))
    return before + (hi - lo) + 1


def n_pair_types(n_phases: int) -> int:
    return n_phases * (n_phases + 1) // 2


@dataclass(frozen=True)
class LatticeSpec:
    nx: int
    ny: int
    r0: float = 1.0
    n_phases: int = 1
    phase_of: PhaseFunction | None = None           # (x, y) -> phase per particle (default 1)
    clamp_columns: int = 1                          # 0: no clamps
    masses: Mapping[int, float] = field(default_factory=dict)  # type -> mass (default 1)
    cut: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None  # (xa, xb) -> spring removed

    def __post_init__(self) -> None:
        if self.nx < 2 or self.ny < 2:
            raise ValueError(f"lattice needs nx, ny >= 2, got {self.nx} x {self.ny}")
        if self.r0 <= 0:
            raise ValueError(f"r0 must be > 0, got {self.r0}")

    @property
    def left_type(self) -> int:
        return self.n_phases + 1

    @property
    def right_type(self) -> int:
        return self.n_phases + 2

    @property
    def n_types(self) -> int:
        return self.n_phases + (2 if self.clamp_columns else 0)


def triangular_sites(nx: int, ny: int, r0: float) -> np.ndarray:
    """(nx * ny, 2) site positions, row by row."""
    j, i = np.divmod(np.arange(nx * ny), nx)
    return np.column_stack([(i + 0.5 * (j % 2)) * r0, j * (np.sqrt(3.0) / 2.0) * r0])


def build(spec: LatticeSpec, *, velocities: np.ndarray | None = None, scale: float = 1.0,
          title: str = "imagemech.studies lattice") -> LatticeData:
    """The lattice of ``spec``; positions multiplied by ``scale`` (a uniform pre-stretch)."""
    xy = triangular_sites(spec.nx, spec.ny, spec.r0)
    phase = np.ones(len(xy), dtype=np.int64)
    if spec.phase_of is not None:
        phase = np.asarray(spec.phase_of(xy[:, 0], xy[:, 1]), dtype=np.int64)
        if phase.shape != (len(xy),) or phase.min() < 1 or phase.max() > spec.n_phases:
            raise ValueError(f"phase_of must give one phase in 1..{spec.n_phases} per particle")
    types = phase.copy()
    if spec.clamp_columns:
        # one column = the particles at exactly the extreme x (every other row), so a clamp's
        # particles share x; k columns reach (k - 3/4) r0 inwards
        reach = (spec.clamp_columns - 0.75) * spec.r0
        types[xy[:, 0] < xy[:, 0].min() + reach] = spec.left_type
        types[xy[:, 0] > xy[:, 0].max() - reach] = spec.right_type
    pairs = np.array(sorted(cKDTree(xy).query_pairs(1.01 * spec.r0)), dtype=np.int64).reshape(-1, 2)
    if spec.cut is not None:
        pairs = pairs[~np.asarray(spec.cut(xy[pairs[:, 0]], xy[pairs[:, 1]]), dtype=bool)]
    pa, pb = phase[pairs[:, 0]], phase[pairs[:, 1]]
    clamp = types > spec.n_phases
    pa = np.where(clamp[pairs[:, 0]], 1, pa)
    pb = np.where(clamp[pairs[:, 1]], 1, pb)
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    table = np.zeros((spec.n_phases + 1, spec.n_phases + 1), dtype=np.int64)
    for a in range(1, spec.n_phases + 1):
        for b in range(a, spec.n_phases + 1):
            table[a, b] = pair_type(a, b, spec.n_phases)
    btype = table[lo, hi]
    pos = np.column_stack([xy * scale, np.zeros(len(xy))])
    box_lo = pos.min(axis=0) - 0.5 * spec.r0
    box_hi = pos.max(axis=0) + 0.5 * spec.r0
    box_lo[2], box_hi[2] = -0.5, 0.5
    v = None
    if velocities is not None:
        v = np.zeros_like(pos)
        v[:, :2] = np.asarray(velocities, dtype=float).reshape(len(pos), 2)
    masses = {t: float(spec.masses.get(t, 1.0)) for t in range(1, spec.n_types + 1)}
    return LatticeData(
        ids=np.arange(1, len(pos) + 1, dtype=np.int64), types=types, x=pos,
        box=np.column_stack([box_lo, box_hi]), masses=masses,
        bond_ids=np.arange(1, len(pairs) + 1, dtype=np.int64), bond_types=btype, bonds=pairs + 1,
        natomtypes=spec.n_types, nbondtypes=n_pair_types(spec.n_phases),
        mol=np.ones(len(pos), dtype=np.int64), v=v, atom_style="bond", title=title,
    )


def random_velocities(n: int, amplitude: float, seed: int, fixed: np.ndarray | None = None) -> np.ndarray:
    """(n, 2) Gaussian velocities of rms ``amplitude`` per component, zero on ``fixed`` particles,
    total momentum of the free particles removed (equal masses assumed for that step)."""
    rng = np.random.default_rng(seed)
    v = rng.standard_normal((n, 2)) * amplitude
    free = np.ones(n, dtype=bool) if fixed is None else ~np.asarray(fixed, dtype=bool)
    v[free] -= v[free].mean(axis=0)
    v[~free] = 0.0
    return v


def disc(cx: float, cy: float, radius: float, inside: int = 2, outside: int = 1) -> PhaseFunction:
    """Phase ``inside`` within a disc, ``outside`` elsewhere."""
    def phase(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where((x - cx) ** 2 + (y - cy) ** 2 <= radius**2, inside, outside)
    return phase


def stripes(period: float, inside: int = 2, outside: int = 1) -> PhaseFunction:
    """Alternating bands across x: phase ``inside`` in the second half of every period."""
    def phase(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where(np.mod(x, period) >= 0.5 * period, inside, outside)
    return phase


def vertical_cut(x_cut: float, y_max: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Removes the springs crossing the line x = x_cut below y_max (an edge notch from y = 0)."""
    def cut(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        crosses = (np.minimum(a[:, 0], b[:, 0]) < x_cut) & (np.maximum(a[:, 0], b[:, 0]) > x_cut)
        return crosses & (0.5 * (a[:, 1] + b[:, 1]) < y_max)
    return cut
