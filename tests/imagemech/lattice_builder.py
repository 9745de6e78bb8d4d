"""A tiny vectorised triangular-lattice builder for test scenes (not img2particle).

Rows of ``nx`` particles spaced ``r0``, odd rows shifted by r0/2, rows sqrt(3)/2 r0 apart; springs
between nearest neighbours.  Optional circular soft inclusions (type 2), a notch (springs cut
along a horizontal line from the left edge) and clamp columns at the left/right ends (types 3, 4).
Spring types: 1 stiff-stiff, 2 soft-soft, 3 stiff-soft (clamp particles count as stiff).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from imagemech.io.datafile import LatticeData

STIFF, SOFT, LEFT, RIGHT = 1, 2, 3, 4


@dataclass(frozen=True)
class LatticeSpec:
    nx: int = 30
    ny: int = 16
    r0: float = 1.0
    inclusions: tuple[tuple[float, float, float], ...] = ()  # (cx, cy, radius) in units of r0
    notch_length: float = 0.0        # in units of r0; see notch_axis
    notch_axis: str = "x"            # "x": from the left edge along the middle row gap;
                                     # "y": from the bottom edge along x = the middle (mode I
                                     # under tension along x)
    clamp_columns: int = 0           # grip depth at each end (types 3 / 4), see below
    mass: float = 1.0
    jitter: float = 0.0              # random displacement amplitude (units of r0), seeded
    seed: int = 1


def triangular_lattice(spec: LatticeSpec) -> LatticeData:
    j, i = np.divmod(np.arange(spec.nx * spec.ny), spec.nx)
    x = (i + 0.5 * (j % 2)) * spec.r0
    y = j * (np.sqrt(3.0) / 2.0) * spec.r0
    pos = np.column_stack([x, y, np.zeros_like(x)])
    if spec.jitter:
        rng = np.random.default_rng(spec.seed)
        pos[:, :2] += rng.uniform(-spec.jitter, spec.jitter, size=(pos.shape[0], 2)) * spec.r0
    types = np.full(pos.shape[0], STIFF, dtype=np.int64)
    for cx, cy, rad in spec.inclusions:
        inside = (x - cx * spec.r0) ** 2 + (y - cy * spec.r0) ** 2 <= (rad * spec.r0) ** 2
        types[inside] = SOFT
    if spec.clamp_columns:
        # grips: particles within (columns - 3/4) r0 of either end, so that one column means the
        # particles at exactly the extreme x (every other row); all of a grip's particles then
        # share x, as an affine deformation of the specimen requires
        reach = (spec.clamp_columns - 0.75) * spec.r0
        types[x < x.min() + reach] = LEFT
        types[x > x.max() - reach] = RIGHT
    pairs = np.array(sorted(cKDTree(pos[:, :2]).query_pairs(1.05 * spec.r0 * (1 + 2 * spec.jitter))),
                     dtype=np.int64).reshape(-1, 2)
    if spec.notch_length > 0:
        xa, xb = pos[pairs[:, 0], 0], pos[pairs[:, 1], 0]
        ya, yb = pos[pairs[:, 0], 1], pos[pairs[:, 1], 1]
        if spec.notch_axis == "x":
            ymid = (spec.ny // 2 - 0.5) * (np.sqrt(3.0) / 2.0) * spec.r0
            crosses = (np.minimum(ya, yb) < ymid) & (np.maximum(ya, yb) > ymid) \
                & (0.5 * (xa + xb) < spec.notch_length * spec.r0)
        elif spec.notch_axis == "y":
            # a quarter-spacing off the lattice columns, so no particle sits on the cut line
            xmid = (spec.nx // 2 - 0.25) * spec.r0
            crosses = (np.minimum(xa, xb) < xmid) & (np.maximum(xa, xb) > xmid) \
                & (0.5 * (ya + yb) < spec.notch_length * spec.r0)
        else:
            raise ValueError(f"notch_axis must be 'x' or 'y', got {spec.notch_axis!r}")
        pairs = pairs[~crosses]
    soft = types[pairs] == SOFT
    btype = np.where(soft.all(axis=1), 2, np.where(soft.any(axis=1), 3, 1)).astype(np.int64)
    lo = pos.min(axis=0) - 0.5 * spec.r0
    hi = pos.max(axis=0) + 0.5 * spec.r0
    lo[2], hi[2] = -0.5, 0.5
    ntypes = 4 if spec.clamp_columns else 2
    return LatticeData(
        ids=np.arange(1, pos.shape[0] + 1, dtype=np.int64), types=types, x=pos,
        box=np.column_stack([lo, hi]), masses={t: spec.mass for t in range(1, ntypes + 1)},
        bond_ids=np.arange(1, pairs.shape[0] + 1, dtype=np.int64), bond_types=btype,
        bonds=pairs + 1, natomtypes=ntypes, nbondtypes=3, mol=np.ones(pos.shape[0], np.int64),
        atom_style="bond", title="triangular test lattice",
    )
