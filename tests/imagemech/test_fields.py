"""Per-atom virial stress against continuum elasticity, and the grid maps of Fig. 6.

Analytic reference: a nearest-neighbour triangular spring network (spring constant K, spacing
r0) is an isotropic 2D solid with Lame constants lambda = mu = sqrt(3) K / 4, and each particle
owns the area sqrt(3)/2 r0^2.  Under a small homogeneous strain eps an interior particle's
virial divided by that area is sigma = lambda tr(eps) I + 2 mu eps.  The spring law is linear in
the stretch but the stretch is not linear in eps, so the comparison carries an O(eps) relative
error: with |eps| <= 1e-5 the tolerance 1e-4 (relative to |sigma|) has a factor 10 of margin.
"""

from __future__ import annotations

import numpy as np
import pytest
from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.analysis.fields import grid_field, strain_field, stress_field, triangular_atom_area
from imagemech.culsm import run_culsm_scene
from imagemech.io import read_data, read_dump, write_data
from imagemech.lammps import run_lammps_scene
from imagemech.reference import per_atom_virial_stress, spring_table
from imagemech.scene import Dump, Scene, Spring

K = 1.3
LAM = MU = np.sqrt(3.0) * K / 4.0
COLS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "sxx", "syy", "szz", "sxy", "sxz", "syz")


def _strained(tmp_path, eps: np.ndarray, v: np.ndarray | None = None):
    d = triangular_lattice(LatticeSpec(nx=12, ny=10))
    X = d.x.copy()
    d.x[:, :2] = X[:, :2] @ (np.eye(2) + eps).T
    if v is not None:
        d.v = np.zeros_like(d.x)
        d.v[:, :2] = v
    path = write_data(tmp_path / "strained.data", d)
    scene = Scene(data_file=path, springs={t: Spring("leb", K, 1.0, 2.0) for t in (1, 2, 3)}, dt=0.01, steps=0,
                  dumps=(Dump("dump.%d.txt", 1, COLS),))
    return d, X, scene


def _interior(X: np.ndarray) -> np.ndarray:
    """Particles with all six neighbours (away from the free edges)."""
    lo, hi = X[:, :2].min(axis=0), X[:, :2].max(axis=0)
    return np.all((X[:, :2] > lo + 0.9) & (X[:, :2] < hi - 0.9), axis=1)


@pytest.mark.parametrize("exx,eyy,exy", [(1e-5, 0.0, 0.0), (-4e-6, 7e-6, 0.0), (0.0, 0.0, 5e-6), (3e-6, -2e-6, 4e-6)])
def test_interior_virial_is_the_continuum_stress(tmp_path, culsm_bin, exx, eyy, exy):
    eps = np.array([[exx, exy], [exy, eyy]])
    d, X, scene = _strained(tmp_path, eps)
    run_culsm_scene(scene, tmp_path, binary=culsm_bin)
    (f,) = read_dump(tmp_path / "dump.0.txt")
    sig = LAM * np.trace(eps) * np.eye(2) + 2 * MU * eps
    S = f.array("sxx", "syy", "sxy") / triangular_atom_area(1.0)
    inner = _interior(X)
    assert inner.sum() >= 40
    want = np.array([sig[0, 0], sig[1, 1], sig[0, 1]])
    scale = np.abs(want).max()
    assert np.abs(S[inner] - want).max() < 1e-4 * scale
    # positive in tension: the sign convention of LAMMPS compute stress/atom
    if exx > 0 and eyy == 0:
        assert (S[inner, 0] > 0).all()
    # the numpy oracle and LAMMPS give the same per-atom values
    data = read_data(scene.data_file)
    ref = per_atom_virial_stress(data.x[:, :2], np.zeros((data.natoms, 2)), np.ones(data.natoms),
                                 spring_table(scene, data), *_springs(data))
    # round-off: the stretch r - r0 ~ 1e-5 is known to ~1 ulp of r, 2.2e-16, per spring; six
    # springs, K ~ 1, so ~1e-15 absolute (1e-10 of the stress here); 1e-14 leaves a factor 10
    assert np.abs(ref[:, [0, 1, 3]] - f.array("sxx", "syy", "sxy")).max() < 1e-14
    run_lammps_scene(scene, tmp_path / "lammps")
    (fl,) = read_dump(tmp_path / "lammps" / "dump.0.txt")
    assert np.abs(fl.array("sxx", "syy", "sxy") - f.array("sxx", "syy", "sxy")).max() < 1e-14


def _springs(data):
    bi = data.bond_indices()
    dvec = data.x[bi[:, 0], :2] - data.x[bi[:, 1], :2]
    r = np.linalg.norm(dvec, axis=1)
    fbond = -K * (r - 1.0) / r
    return dvec, fbond


def test_kinetic_term_is_minus_m_v_v(tmp_path, culsm_bin):
    v = np.array([0.03, -0.02])
    d, X, scene = _strained(tmp_path, np.zeros((2, 2)), v=v)
    run_culsm_scene(scene, tmp_path, binary=culsm_bin)
    (f,) = read_dump(tmp_path / "dump.0.txt")
    m = 1.0
    # atol: the springs at rest still carry round-off forces (r = 1 +- 1 ulp), ~4e-16 of virial
    for col, want in (("sxx", -m * v[0] ** 2), ("syy", -m * v[1] ** 2), ("sxy", -m * v[0] * v[1])):
        np.testing.assert_allclose(f[col], want, rtol=0, atol=1e-14, err_msg=col)


def test_grid_maps(tmp_path, culsm_bin):
    eps = np.array([[1e-5, 2e-6], [2e-6, -3e-6]])
    d, X, scene = _strained(tmp_path, eps)
    run_culsm_scene(scene, tmp_path, binary=culsm_bin)
    (f,) = read_dump(tmp_path / "dump.0.txt")
    ext = (X[:, 0].min() - 0.25, X[:, 0].max() + 0.25, X[:, 1].min() - 0.25, X[:, 1].max() + 0.25)
    # per-particle area: an interior bin's mean is the continuum stress
    fld = stress_field(f, (4, 3), atom_area=triangular_atom_area(1.0), extent=ext, positions=X)
    assert fld.local_volume.startswith("per-particle area")
    sig = LAM * np.trace(eps) * np.eye(2) + 2 * MU * eps
    centre = fld.component("sigma_xx")[1, 1:3]
    assert np.abs(centre - sig[0, 0]).max() < 1e-4 * abs(sig[0, 0])  # these bins hold interior particles only
    # bin area: the sum over bins of value x area is the total virial, whatever the grid
    for bins in ((4, 3), (7, 5)):
        fb = stress_field(f, bins, extent=ext, positions=X)
        assert fb.local_volume == "bin area"
        area = np.diff(fb.xedges)[None, :] * np.diff(fb.yedges)[:, None]
        total = np.nansum(fb.component("sigma_xx") * area)
        assert total == pytest.approx(f["sxx"].sum(), rel=1e-12)
        assert fb.counts.sum() == d.natoms
    # Lagrangian strain map of an affine deformation: E = (F^T F - I)/2 in every bin
    Fm = np.eye(2) + eps
    E = 0.5 * (Fm.T @ Fm - np.eye(2))
    sf = strain_field(X, f.positions, 1.2, (4, 3), extent=ext)
    np.testing.assert_allclose(sf.component("exx"), E[0, 0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(sf.component("exy"), E[0, 1], rtol=0, atol=1e-14)


def test_grid_field_basics():
    pos = np.array([[0.1, 0.1], [0.9, 0.1], [0.1, 0.9], [0.4, 0.4]])
    vals = np.array([[1.0], [2.0], [3.0], [5.0]])
    g = grid_field(pos, vals, ("a",), (2, 2), extent=(0, 1, 0, 1))
    # values[k, iy, ix]; bin (0,0) holds particles 0 and 3
    assert g.component("a")[0, 0] == 3.0 and g.component("a")[0, 1] == 2.0 and g.component("a")[1, 0] == 3.0
    assert np.isnan(g.component("a")[1, 1]) and g.counts.tolist() == [[2, 1], [1, 0]]
    s = grid_field(pos, vals, ("a",), (2, 2), extent=(0, 1, 0, 1), mode="sum/area")
    assert s.component("a")[0, 0] == 6.0 / 0.25
    with pytest.raises(ValueError, match="do not match"):
        grid_field(pos, vals[:3], ("a",), (2, 2))
    with pytest.raises(ValueError, match="mode"):
        grid_field(pos, vals, ("a",), (2, 2), mode="median")
