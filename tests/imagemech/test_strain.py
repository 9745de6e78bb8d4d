"""Lagrangian strain (Shimizu et al. 2007) against OVITO's AtomicStrainModifier and analytic F.

Tolerances:
* affine deformation: 1e-10 absolute on E (issue 5).  Both codes solve the same 2x2 least-squares
  system from the same neighbour vectors, and an affine map makes the fit exact, so they differ
  by round-off only (~1e-15 for |E| ~ 0.1).
* fractured run: 1e-12 relative to the largest |E| of the frame, and 1e-9 relative per particle
  (to that particle's largest component).  The fit is still the same linear algebra on the same
  neighbours, but near the crack a particle keeps few neighbours and V is ill-conditioned: its
  round-off is amplified by cond(V) (<= ~1e3 here), hence the looser per-particle bound.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from lattice_builder import LatticeSpec, triangular_lattice
from scenes import pull_scene

from imagemech.analysis.strain import lagrangian_strain, neighbour_pairs
from imagemech.culsm import run_culsm_scene
from imagemech.io import read_dump
from imagemech.io.datafile import LatticeData

import ovito.io as ovito_io
from ovito.modifiers import AtomicStrainModifier
from ovito.pipeline import FileSource

CUTOFF = 1.2  # first neighbours of a triangular lattice of spacing 1 (second ones at sqrt(3))


def _write_dump(path: Path, ids: np.ndarray, x: np.ndarray, box: np.ndarray) -> Path:
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ATOMS", str(len(ids)), "ITEM: BOX BOUNDS ss ss pp"]
    lines += [f"{float(lo)!r} {float(hi)!r}" for lo, hi in box]
    lines.append("ITEM: ATOMS id type x y z")
    lines += [f"{i} 1 {a!r} {b!r} 0.0" for i, (a, b) in zip(ids.tolist(), x.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return path


def ovito_strain(reference: Path, current: Path, cutoff: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ids, E (N, 2, 2), F (N, 2, 2)) from OVITO, 2D cell, rows sorted by id."""
    pipe = ovito_io.import_file(str(current))

    def make_2d(frame, data):  # OVITO would treat the flat z = 0 cell as 3D
        data.cell_.is2D = True

    pipe.modifiers.append(make_2d)
    mod = AtomicStrainModifier(cutoff=cutoff, output_strain_tensors=True, output_deformation_gradients=True)
    mod.reference = FileSource()
    mod.reference.load(str(reference))
    pipe.modifiers.append(mod)
    data = pipe.compute()
    assert data.cell.is2D
    ids = np.asarray(data.particles["Particle Identifier"])
    order = np.argsort(ids)
    s = np.asarray(data.particles["Strain Tensor"])[order]     # xx yy zz xy xz yz
    fo = np.asarray(data.particles["Deformation Gradient"])[order]  # column-major 3x3
    E = np.stack([np.stack([s[:, 0], s[:, 3]], -1), np.stack([s[:, 3], s[:, 1]], -1)], 1)
    F = np.stack([np.stack([fo[:, 0], fo[:, 3]], -1), np.stack([fo[:, 1], fo[:, 4]], -1)], 1)
    return ids[order], E, F


@pytest.fixture(scope="module")
def lattice() -> LatticeData:
    return triangular_lattice(LatticeSpec(nx=14, ny=10, jitter=0.03, seed=3))


@pytest.mark.parametrize("Fa", [
    np.array([[1.02, 0.0], [0.0, 0.99]]),                   # tension with contraction
    np.array([[1.0, 0.15], [0.0, 1.0]]),                    # simple shear
    np.array([[1.1, -0.3], [0.25, 0.8]]),                   # general, with rotation
])
def test_affine_deformation_matches_ovito_and_the_exact_green_strain(tmp_path, lattice, Fa):
    X = lattice.x[:, :2]
    x = X @ Fa.T + np.array([0.3, -0.7])                    # x = F X + c
    res = lagrangian_strain(X, x, CUTOFF)
    E_exact = 0.5 * (Fa.T @ Fa - np.eye(2))
    # every particle with 2+ non-collinear neighbours recovers F and E exactly
    assert res.valid.all()
    np.testing.assert_allclose(res.F, np.broadcast_to(Fa, res.F.shape), rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.E, np.broadcast_to(E_exact, res.E.shape), rtol=0, atol=1e-12)
    box = np.array([[X[:, 0].min() - 1, X[:, 0].max() + 1], [X[:, 1].min() - 1, X[:, 1].max() + 1], [-0.5, 0.5]])
    box_cur = np.array([[x[:, 0].min() - 1, x[:, 0].max() + 1], [x[:, 1].min() - 1, x[:, 1].max() + 1], [-0.5, 0.5]])
    ref = _write_dump(tmp_path / "ref.dump", lattice.ids, X, box)
    cur = _write_dump(tmp_path / "cur.dump", lattice.ids, x, box_cur)
    ids, E_ov, F_ov = ovito_strain(ref, cur, CUTOFF)
    np.testing.assert_array_equal(ids, lattice.ids)
    assert np.abs(res.E - E_ov).max() < 1e-10
    assert np.abs(res.F - F_ov).max() < 1e-10


def test_fractured_run_matches_ovito(tmp_path, notched_data, culsm_bin):
    scene = pull_scene(notched_data, speed=0.02, steps=1200, every=1200, columns=("id", "type", "x", "y", "z"),
                       write_data=None)
    run_culsm_scene(scene, tmp_path, binary=culsm_bin)
    ref, cur = read_dump(tmp_path / "dump.0.txt")[0], read_dump(tmp_path / "dump.1200.txt")[0]
    res = lagrangian_strain(ref.array("x", "y"), cur.array("x", "y"), CUTOFF)
    ids, E_ov, _ = ovito_strain(tmp_path / "dump.0.txt", tmp_path / "dump.1200.txt", CUTOFF)
    np.testing.assert_array_equal(ids, ref.ids)
    assert res.valid.all()
    scale = np.abs(E_ov).max()
    assert scale > 0.1  # a real fracture: strains of order one at the crack
    assert np.abs(res.E - E_ov).max() < 1e-12 * scale
    per = np.abs(res.E - E_ov).reshape(-1, 4).max(axis=1) / np.abs(E_ov).reshape(-1, 4).max(axis=1)
    assert per.max() < 1e-9


def test_springs_as_neighbours_and_singular_fits(lattice):
    X = lattice.x[:, :2]
    pairs_cut = neighbour_pairs(X, CUTOFF)
    # for an unbroken lattice the spring list is the first-neighbour list
    springs = np.sort(lattice.bond_indices(), axis=1)
    assert {tuple(p) for p in pairs_cut.tolist()} == {tuple(p) for p in springs.tolist()}
    x = X * 1.01
    a, b = lagrangian_strain(X, x, CUTOFF), lagrangian_strain(X, x, pairs=springs)
    np.testing.assert_array_equal(a.E, b.E)
    # a particle with collinear neighbours only has no 2D fit: NaN, flagged invalid
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 5.0], [1.0, 5.0], [0.5, 5.9]])
    r = lagrangian_strain(line, line * 1.1, CUTOFF)
    assert r.valid.tolist() == [False, False, False, True, True, True]
    assert np.isnan(r.E[:3]).all() and np.isfinite(r.E[3:]).all()


def test_bad_input():
    with pytest.raises(ValueError, match="matching"):
        lagrangian_strain(np.zeros((3, 2)), np.zeros((4, 2)), 1.0)
    with pytest.raises(ValueError, match="cutoff"):
        lagrangian_strain(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="> 0"):
        neighbour_pairs(np.zeros((3, 2)), 0.0)
