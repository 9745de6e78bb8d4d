"""Lattice topology must be exactly the nearest-neighbour graph (checked against a KD-tree)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from img2particle.errors import ParameterError
from img2particle.lattice import LatticeParams, SquareLattice, TriangularLattice, fit_lattice


def kdtree_pairs(xy: np.ndarray, r: float) -> set[tuple[int, int]]:
    return {(int(i), int(j)) for i, j in cKDTree(xy).query_pairs(r)}


@pytest.mark.parametrize("nx, ny", [(2, 2), (5, 4), (7, 9), (12, 3)])
def test_triangular_topology_is_nearest_neighbours(nx: int, ny: int) -> None:
    lat = TriangularLattice(nx, ny, 10.0, (1.5, 2.5))
    xy = lat.positions()
    topo = lat.topology()
    pairs = {(int(i), int(j)) for i, j in topo.pairs}
    assert pairs == kdtree_pairs(xy, 10.0 * 1.01)
    assert len(pairs) == topo.pairs.shape[0]  # each spring once
    assert np.all(topo.pairs[:, 0] < topo.pairs[:, 1])
    assert np.all(np.diff(topo.pairs[:, 0]) >= 0)  # ordered by first particle (locality)
    d = np.linalg.norm(xy[topo.pairs[:, 0]] - xy[topo.pairs[:, 1]], axis=1)
    np.testing.assert_allclose(d, 10.0, rtol=1e-12)
    # closed form: horizontal (nx-1) ny + two diagonals per site pair of rows
    assert topo.pairs.shape[0] == (nx - 1) * ny + (ny - 1) * (2 * nx - 1)


def test_triangular_interior_has_six_neighbours() -> None:
    lat = TriangularLattice(9, 9, 1.0)
    degree = np.bincount(lat.topology().pairs.ravel(), minlength=lat.n_sites).reshape(9, 9)
    assert np.all(degree[1:-1, 1:-1] == 6)


@pytest.mark.parametrize("shells", [1, 2])
def test_square_topology(shells: int) -> None:
    lat = SquareLattice(6, 5, 2.0, (0.5, 0.5), shells)
    xy = lat.positions()
    topo = lat.topology()
    pairs = {(int(i), int(j)) for i, j in topo.pairs}
    reach = 2.0 * (1.01 if shells == 1 else math.sqrt(2.0) * 1.01)
    assert pairs == kdtree_pairs(xy, reach)
    d = np.linalg.norm(xy[topo.pairs[:, 0]] - xy[topo.pairs[:, 1]], axis=1)
    np.testing.assert_allclose(d, np.array(lat.shell_distances)[topo.shell - 1], rtol=1e-12)


def test_row_major_order() -> None:
    xy = TriangularLattice(4, 3, 1.0).positions()
    rows = xy[:, 1].reshape(3, 4)
    assert np.all(rows == rows[:, :1])  # x fastest, rows of constant y
    assert np.all(np.diff(xy[:4, 0]) > 0)


@pytest.mark.parametrize("size, sites", [(1000.0, 11600), (2000.0, 46200)])
def test_paper_model_sizes(size: float, sites: int) -> None:
    """The paper's 1000^2 .. 2000^2 models at R0 = 10 have ~12k .. ~47k particles."""
    lat = fit_lattice(LatticeParams("triangular", 10.0), (size, size))
    assert lat.n_sites == sites


@pytest.mark.parametrize("kind", ["triangular", "square"])
@pytest.mark.parametrize("extent", [(100.0, 50.0), (95.0, 86.60254037844386), (33.3, 71.0)])
def test_fit_is_strictly_inside_and_centred(kind: str, extent: tuple[float, float]) -> None:
    lat = fit_lattice(LatticeParams(kind, 10.0), extent)  # type: ignore[arg-type]
    xy = lat.positions()
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    assert np.all(lo > 0) and np.all(hi < extent)
    np.testing.assert_allclose(lo, np.array(extent) - hi, atol=1e-9)


@pytest.mark.parametrize("spacing", [0.0, -1.0, float("nan")])
def test_bad_spacing(spacing: float) -> None:
    with pytest.raises(ParameterError, match="spacing"):
        fit_lattice(LatticeParams("triangular", spacing), (100.0, 100.0))


def test_model_too_small() -> None:
    with pytest.raises(ParameterError, match="fewer than 2"):
        fit_lattice(LatticeParams("triangular", 10.0), (12.0, 100.0))


@pytest.mark.parametrize("lattice", [TriangularLattice(7, 6, 2.0, (0.5, 0.3)), SquareLattice(5, 4, 1.5, (0.1, 0.2), 2)])
def test_site_groups_are_the_sites(lattice: TriangularLattice | SquareLattice) -> None:
    grid = np.concatenate([np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 2) for axes in lattice.site_groups()])
    order = np.lexsort(grid.T[::-1])
    sites = lattice.positions()
    np.testing.assert_array_equal(grid[order], sites[np.lexsort(sites.T[::-1])])


@pytest.mark.parametrize("shift", [(0.0, 0.0), (1.3, -0.6), (-2.0, 1.1)])
def test_grid_counts_equal_per_site_sampling(shift: tuple[float, float]) -> None:
    from img2particle.phase_field import PhaseField

    rng = np.random.default_rng(0)
    field = PhaseField(rng.integers(0, 3, (37, 53)).astype(np.uint8), (53 * 1.3, 37 * 1.3), 2)
    for lattice in (TriangularLattice(20, 15, 3.1, (0.7, 0.4)), SquareLattice(20, 14, 3.3, (0.2, 0.9))):
        pos = lattice.positions() + shift
        inside = np.all((pos >= 0) & (pos < field.extent), axis=1)
        expected = np.bincount(field.sample(pos[inside]), minlength=3)
        got = sum(field.count_on_grid(tuple(c + d for c, d in zip(axes, shift))) for axes in lattice.site_groups())
        np.testing.assert_array_equal(got, expected)
