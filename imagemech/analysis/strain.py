"""Lagrangian (Green) strain per particle, after Shimizu, Ogata & Li (2007), vectorised.

For particle i with first neighbours j (all particles within ``cutoff`` of i in the *reference*
configuration), with reference separations d0_ij = X_j - X_i and current ones d_ij = x_j - x_i,
the least-squares deformation gradient is

    F_i = (sum_j d_ij d0_ij^T) (sum_j d0_ij d0_ij^T)^-1,        E_i = (F_i^T F_i - I) / 2.

(Shimizu's J is F^T, and their eta = (J J^T - I)/2 is the same E.)  This is the definition of
OVITO's AtomicStrainModifier, which the tests use as the reference.  A particle with fewer than
``dim`` non-collinear neighbours has a singular fit: its row is NaN and ``valid`` is False.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class StrainResult:
    F: np.ndarray          # (N, dim, dim) deformation gradient
    E: np.ndarray          # (N, dim, dim) Green-Lagrange strain
    valid: np.ndarray      # (N,) bool
    n_neighbours: np.ndarray  # (N,) int

    @property
    def components(self) -> dict[str, np.ndarray]:
        """exx, eyy, exy (and ezz, exz, eyz in 3D) as flat arrays."""
        dim = self.E.shape[1]
        names = ["x", "y", "z"][:dim]
        out = {}
        for a in range(dim):
            out[f"e{names[a]}{names[a]}"] = self.E[:, a, a]
        for a in range(dim):
            for b in range(a + 1, dim):
                out[f"e{names[a]}{names[b]}"] = self.E[:, a, b]
        return out

    def von_mises(self) -> np.ndarray:
        """Von Mises shear strain as OVITO defines it (2D: sqrt(exy^2 + (exx-eyy)^2/2))."""
        E = self.E
        if E.shape[1] == 2:
            return np.sqrt(E[:, 0, 1] ** 2 + 0.5 * (E[:, 0, 0] - E[:, 1, 1]) ** 2)
        return np.sqrt(E[:, 0, 1] ** 2 + E[:, 0, 2] ** 2 + E[:, 1, 2] ** 2
                       + ((E[:, 0, 0] - E[:, 1, 1]) ** 2 + (E[:, 1, 1] - E[:, 2, 2]) ** 2
                          + (E[:, 2, 2] - E[:, 0, 0]) ** 2) / 6.0)

    def volumetric(self) -> np.ndarray:
        """Trace / dim, as OVITO's volumetric strain."""
        return np.trace(self.E, axis1=1, axis2=2) / self.E.shape[1]


def neighbour_pairs(x_ref: np.ndarray, cutoff: float) -> np.ndarray:
    """(P, 2) index pairs i < j with |X_i - X_j| <= cutoff in the reference configuration."""
    if cutoff <= 0:
        raise ValueError(f"strain cutoff must be > 0, got {cutoff}")
    pairs = cKDTree(x_ref).query_pairs(cutoff, output_type="ndarray").astype(np.int64).reshape(-1, 2)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]  # a fixed order: sums do not depend on the tree


def lagrangian_strain(x_ref: np.ndarray, x: np.ndarray, cutoff: float | None = None, *,
                      pairs: np.ndarray | None = None) -> StrainResult:
    """Per-particle F and E from reference ``x_ref`` and current ``x`` (both (N, dim)).

    Neighbours are either ``pairs`` (e.g. the spring list, as index pairs) or everything within
    ``cutoff`` in the reference configuration (OVITO's choice; use ~1.2 r0 on a triangular
    lattice for the six first neighbours).
    """
    x_ref = np.asarray(x_ref, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if x_ref.shape != x.shape or x.ndim != 2 or x.shape[1] not in (2, 3):
        raise ValueError(f"positions must be matching (N, 2|3) arrays, got {x_ref.shape} and {x.shape}")
    n, dim = x.shape
    if pairs is None:
        if cutoff is None:
            raise ValueError("give a neighbour cutoff or the neighbour pairs")
        pairs = neighbour_pairs(x_ref, cutoff)
    pairs = np.asarray(pairs, dtype=np.int64)
    # both directions: for i the vector to j, for j the vector to i (sign cancels in the outer products)
    i = np.concatenate([pairs[:, 0], pairs[:, 1]])
    j = np.concatenate([pairs[:, 1], pairs[:, 0]])
    d0 = x_ref[j] - x_ref[i]
    d = x[j] - x[i]
    V = np.zeros((n, dim, dim))
    W = np.zeros((n, dim, dim))
    for a in range(dim):
        for b in range(dim):
            V[:, a, b] = np.bincount(i, d0[:, a] * d0[:, b], n)
            W[:, a, b] = np.bincount(i, d[:, a] * d0[:, b], n)
    counts = np.bincount(i, minlength=n)
    # singular V (too few or collinear neighbours): relative condition test on the determinant
    det = np.linalg.det(V)
    scale = np.einsum("nii->n", V) ** dim
    valid = (counts >= dim) & (np.abs(det) > 1e-12 * np.where(scale > 0, scale, 1.0))
    Vs = np.where(valid[:, None, None], V, np.eye(dim))
    F = np.linalg.solve(np.swapaxes(Vs, 1, 2), np.swapaxes(W, 1, 2)).swapaxes(1, 2)  # W V^-1
    E = 0.5 * (np.einsum("nka,nkb->nab", F, F) - np.eye(dim))
    F[~valid] = np.nan
    E[~valid] = np.nan
    return StrainResult(F, E, valid, counts)
