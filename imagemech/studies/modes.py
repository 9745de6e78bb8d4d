"""The linearised lattice: assembled stiffness matrix, its highest frequency, and the engine's bound.

Velocity Verlet applied to M x'' = -H x is stable for every mode exactly when dt < 2 / omega_max,
omega_max^2 the largest eigenvalue of the mass-weighted stiffness A = M^-1/2 H M^-1/2 over the
free degrees of freedom (a prescribed component is not a degree of freedom: its particle is moved,
not integrated). H is the Hessian of the spring energy sum_s K_s (r_s - R0_s)^2 / 2 at the given
positions; each spring adds, in its 2x2 (or 3x3) blocks of the two ends,

    B_s = K n n^T + K (r - R0) / r (I - n n^T)     (+B at ii and jj, -B at ij and ji)

the second term being the geometric stiffness of a pre-tensioned spring (zero at rest length).
Springs that carry no force at these positions (beyond RC) do not count. omega_max comes from
``scipy.sparse.linalg.eigsh`` (Lanczos, largest algebraic eigenvalue); :func:`gershgorin_omega_max`
re-derives the engine's cheap bound (``culsm_src/src/model/stability.cpp``) so the two can be
compared on any scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

from imagemech.io.datafile import LatticeData
from imagemech.reference import spring_table
from imagemech.scene import Scene


def particle_masses(data: LatticeData, scene: Scene) -> np.ndarray:
    masses = dict(data.masses)
    masses.update(scene.masses)
    table = np.zeros(data.natomtypes + 1)
    for t, m in masses.items():
        if t <= data.natomtypes:
            table[t] = m
    m = table[data.types]
    if (m <= 0).any():
        raise ValueError(f"{data.source}: particle without a positive mass (types {sorted(set(data.types[m <= 0]))})")
    return m


def prescribed(data: LatticeData, scene: Scene) -> np.ndarray:
    """(N, dim) bool: components whose motion a clamp prescribes."""
    fixed = np.zeros((data.natoms, scene.dimension), dtype=bool)
    for c in scene.clamps:
        sel = data.types == c.type
        for a in range(scene.dimension):
            if c.velocity[a] is not None:
                fixed[sel, a] = True
    return fixed


def hessian(data: LatticeData, scene: Scene, x: np.ndarray | None = None) -> sp.csr_matrix:
    """(N dim, N dim) Hessian of the spring energy at positions ``x`` (default the file's)."""
    dim = scene.dimension
    pos = (data.x if x is None else x)[:, :dim]
    st = spring_table(scene, data)
    d = pos[st.i] - pos[st.j]
    r = np.linalg.norm(d, axis=1)
    engaged = r <= st.rc
    i, j, k, r0, d, r = st.i[engaged], st.j[engaged], st.k[engaged], st.r0[engaged], d[engaged], r[engaged]
    n = d / r[:, None]
    eye = np.eye(dim)
    nn = n[:, :, None] * n[:, None, :]
    block = k[:, None, None] * nn + (k * (r - r0) / r)[:, None, None] * (eye - nn)
    rows, cols, vals = [], [], []
    a, b = np.meshgrid(np.arange(dim), np.arange(dim), indexing="ij")
    for (p, q, sign) in ((i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)):
        rows.append((p[:, None, None] * dim + a[None]).ravel())
        cols.append((q[:, None, None] * dim + b[None]).ravel())
        vals.append((sign * block).ravel())
    size = data.natoms * dim
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(size, size)).tocsr()


def dynamical_matrix(data: LatticeData, scene: Scene, x: np.ndarray | None = None) -> sp.csr_matrix:
    """M^-1/2 H M^-1/2 restricted to the free degrees of freedom."""
    dim = scene.dimension
    free = ~prescribed(data, scene).ravel()
    w = 1.0 / np.sqrt(np.repeat(particle_masses(data, scene), dim))
    h = hessian(data, scene, x)
    a = sp.diags(w) @ h @ sp.diags(w)
    idx = np.flatnonzero(free)
    return a.tocsr()[idx][:, idx].tocsr()


@dataclass(frozen=True)
class Spectrum:
    omega_max: float     # rad per time unit
    dofs: int

    @property
    def dt_critical(self) -> float:
        """2 / omega_max: velocity Verlet's exact linear stability limit."""
        return 2.0 / self.omega_max if self.omega_max > 0 else float("inf")


def omega_max(data: LatticeData, scene: Scene, x: np.ndarray | None = None, *, tol: float = 1e-12,
              seed: int = 0) -> Spectrum:
    """Highest angular frequency of the linearised scene (eigsh; dense eigvalsh below 400 dofs).

    Lanczos converges fastest at the ends of the spectrum, so the largest eigenvalue of a sparse
    matrix with 1e5 rows takes well under a second; ``tol`` is eigsh's relative accuracy.
    """
    a = dynamical_matrix(data, scene, x)
    n = a.shape[0]
    if n == 0:
        return Spectrum(0.0, 0)
    if n < 400:
        lam = float(np.linalg.eigvalsh(a.toarray())[-1])
    else:
        v0 = np.random.default_rng(seed).standard_normal(n)
        lam = float(eigsh(a, k=1, which="LA", tol=tol, v0=v0, return_eigenvectors=False)[0])
    return Spectrum(float(np.sqrt(max(lam, 0.0))), n)


def gershgorin_omega_max(data: LatticeData, scene: Scene) -> float:
    """The engine's bound: omega_max^2 <= max over particles not fully prescribed of
    sum_{springs s of i} K_s (1/m_i + 1/sqrt(m_i m_j)) (culsm_src/README.md, Stability estimate).

    All springs count, as in the engine before the first step (none is broken for good yet).
    """
    st = spring_table(scene, data)
    m = particle_masses(data, scene)
    cross = st.k / np.sqrt(m[st.i] * m[st.j])
    row = np.bincount(st.i, st.k / m[st.i] + cross, data.natoms) + np.bincount(st.j, st.k / m[st.j] + cross, data.natoms)
    movable = ~prescribed(data, scene).all(axis=1)
    bound = float(row[movable].max()) if movable.any() else 0.0
    return float(np.sqrt(bound))
