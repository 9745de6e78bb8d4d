"""Broken-spring sets and fracture-pattern metrics.

A spring is named by its unordered pair of atom ids, so sets from different engines (and files
whose bond ids were renumbered by ``write_data``) compare directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import directed_hausdorff

from imagemech.io.datafile import LatticeData
from imagemech.scene import Scene


def spring_keys(bonds: np.ndarray) -> np.ndarray:
    """One int64 per spring from its (M, 2) atom ids, independent of their order."""
    b = np.asarray(bonds, dtype=np.int64)
    lo, hi = np.minimum(b[:, 0], b[:, 1]), np.maximum(b[:, 0], b[:, 1])
    if b.size and hi.max() >= 2**31:
        raise ValueError("atom ids >= 2^31 are not supported in spring keys")
    return (lo << 31) | hi


def broken_from_data(initial: LatticeData, final: LatticeData) -> np.ndarray:
    """(M,) bool over ``initial``'s springs: True where the spring is absent from ``final``.

    Both engines' ``write_data`` leave broken springs out (CuLSM: README; LAMMPS: fix bond/break
    deletes them, bpm/spring's type-0 springs are not written).
    """
    final_keys = spring_keys(final.bonds)
    unknown = np.setdiff1d(final_keys, spring_keys(initial.bonds))
    if unknown.size:
        raise ValueError(f"{final.source}: {unknown.size} springs that {initial.source} does not have")
    return ~np.isin(spring_keys(initial.bonds), final_keys)


def overstretched(initial: LatticeData, scene: Scene, x: np.ndarray) -> np.ndarray:
    """(M,) bool: springs longer than their RC at positions ``x`` (ordered as ``initial``)."""
    bi = initial.bond_indices()
    length0 = initial.bond_lengths()
    rc = np.empty(initial.nbonds)
    for t in np.unique(initial.bond_types):
        sel = initial.bond_types == t
        s = scene.springs[int(t)]
        rc[sel] = length0[sel] * (1.0 + s.epsc) if s.style == "lecs" else s.rc  # type: ignore[operator]
    r = np.linalg.norm(x[bi[:, 0]] - x[bi[:, 1]], axis=1)
    return r > rc


def jaccard(a: np.ndarray, b: np.ndarray) -> float:
    """|A & B| / |A | B| of two boolean masks over the same springs (1.0 when both are empty)."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"masks differ in shape: {a.shape} vs {b.shape}")
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def midpoints(data: LatticeData, mask: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """(K, 2) midpoints of the masked springs (reference positions unless ``x`` is given)."""
    pos = data.x if x is None else x
    bi = data.bond_indices()[np.asarray(mask, dtype=bool)]
    return 0.5 * (pos[bi[:, 0], :2] + pos[bi[:, 1], :2])


def hausdorff(pa: np.ndarray, pb: np.ndarray) -> float:
    """Symmetric Hausdorff distance between two point sets (0 if both empty, inf if one is)."""
    if len(pa) == 0 and len(pb) == 0:
        return 0.0
    if len(pa) == 0 or len(pb) == 0:
        return float("inf")
    return float(max(directed_hausdorff(pa, pb)[0], directed_hausdorff(pb, pa)[0]))


def broken_fraction(mask: np.ndarray) -> float:
    mask = np.asarray(mask, dtype=bool)
    return float(np.count_nonzero(mask)) / mask.size if mask.size else 0.0


@dataclass(frozen=True)
class FractureMetrics:
    """Agreement of two fracture patterns over the same initial springs."""

    jaccard: float              # 1 = same broken springs
    hausdorff: float            # crack-path distance between broken-spring midpoints (length)
    broken_fraction_a: float
    broken_fraction_b: float
    n_broken_a: int
    n_broken_b: int

    @property
    def broken_fraction_ratio(self) -> float:
        """min/max of the two broken fractions: 1 = equal amounts of fracture."""
        hi = max(self.broken_fraction_a, self.broken_fraction_b)
        return 1.0 if hi == 0 else min(self.broken_fraction_a, self.broken_fraction_b) / hi


def fracture_metrics(data: LatticeData, broken_a: np.ndarray, broken_b: np.ndarray) -> FractureMetrics:
    return FractureMetrics(
        jaccard=jaccard(broken_a, broken_b),
        hausdorff=hausdorff(midpoints(data, broken_a), midpoints(data, broken_b)),
        broken_fraction_a=broken_fraction(broken_a), broken_fraction_b=broken_fraction(broken_b),
        n_broken_a=int(np.count_nonzero(broken_a)), n_broken_b=int(np.count_nonzero(broken_b)),
    )
