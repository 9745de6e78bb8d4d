"""Phase field to particle model: orientation, clamps, typing, springs, phase fractions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from img2particle.clamps import ClampParams
from img2particle.errors import ModelError, ParameterError
from img2particle.generators import generate
from img2particle.lattice import LatticeParams, fit_lattice
from img2particle.model import ModelParams, build_model
from img2particle.phase_field import PhaseField
from img2particle.springs import SpringLaw, SpringTable, n_pairs, pair_index

TRI = LatticeParams("triangular", 4.0)


def halves(top: int = 1, bottom: int = 2, shape: tuple[int, int] = (40, 60)) -> PhaseField:
    labels = np.full(shape, bottom, dtype=np.uint8)
    labels[: shape[0] // 2] = top  # row 0 is the top of the picture
    return PhaseField(labels, (float(shape[1]), float(shape[0])), max(top, bottom))


def test_image_rows_point_down() -> None:
    """The top rows of the picture are at large y in the model."""
    model = build_model(halves(), ModelParams(lattice=TRI, clamps=ClampParams("none")))
    y = model.positions[:, 1]
    assert np.all(model.phase[y > 20.0] == 1)
    assert np.all(model.phase[y < 20.0] == 2)
    assert (model.phase == 1).any() and (model.phase == 2).any()


def test_image_columns_point_right() -> None:
    labels = np.full((40, 60), 2, dtype=np.uint8)
    labels[:, :15] = 1  # left quarter
    model = build_model(PhaseField(labels, (60.0, 40.0), 2), ModelParams(lattice=TRI, clamps=ClampParams("none")))
    x = model.positions[:, 0]
    np.testing.assert_array_equal(model.phase, np.where(x < 15.0, 1, 2))


def test_pixel_edges_are_half_open() -> None:
    """A site exactly on a pixel edge belongs to the pixel right of / above the edge."""
    labels = np.array([[1, 2], [1, 2]], dtype=np.uint8)
    field = PhaseField(labels, (2.0, 2.0), 2)
    pos = np.array([[1.0, 0.5], [0.999999, 0.5], [1.5, 1.0], [0.5, 2.0]])
    np.testing.assert_array_equal(field.sample(pos), [2, 1, 2, 1])


@pytest.mark.parametrize("axis", ["x", "y"])
def test_clamps_are_margins_with_their_own_types(axis: str) -> None:
    width = 2.0
    params = ModelParams(lattice=TRI, clamps=ClampParams(axis, width))  # type: ignore[arg-type]
    model = build_model(halves(), params)
    coord = model.positions[:, 0 if axis == "x" else 1]
    lo, hi = coord.min(), coord.max()
    margin = width * TRI.spacing
    expected = np.where(coord < lo + margin - 1e-9, 3, np.where(coord > hi - margin + 1e-9, 4, model.phase))
    np.testing.assert_array_equal(model.atom_type, expected)
    roles = {t.type: t.role for t in model.atom_types}
    assert roles[3] == ("clamp_left" if axis == "x" else "clamp_bottom")
    assert roles[4] == ("clamp_right" if axis == "x" else "clamp_top")
    # clamp particles keep their phase: the spring types ignore the clamp roles
    assert np.all(model.phase[model.atom_type == 3] >= 1)


def test_clamp_margin_in_void_is_an_error() -> None:
    labels = np.ones((40, 60), dtype=np.uint8)
    labels[:, :10] = 0  # left margin (sites at x < 9) void
    with pytest.raises(ModelError, match="clamp left has no particles"):
        build_model(PhaseField(labels, (60.0, 40.0), 1), ModelParams(lattice=TRI))


def test_spring_types_are_unordered_phase_pairs() -> None:
    field = generate("poisson-composite", {"lx": 200, "ly": 160, "radius": 12, "area_fraction": 0.3, "seed": 3}).field
    model = build_model(field, ModelParams(lattice=TRI))
    a, b = model.phase[model.bonds[:, 0]], model.phase[model.bonds[:, 1]]
    expected = np.where((a == 1) & (b == 1), 1, np.where((a == 2) & (b == 2), 3, 2))
    np.testing.assert_array_equal(model.bond_type, expected)
    assert set(np.unique(model.bond_type)) == {1, 2, 3}
    for t in model.bond_types:
        assert t.phases == {1: (1, 1), 2: (1, 2), 3: (2, 2)}[t.type]


def test_pair_index_enumerates_all_pairs() -> None:
    for p in range(1, 6):
        a, b = np.meshgrid(np.arange(1, p + 1), np.arange(1, p + 1))
        idx = pair_index(a.ravel(), b.ravel(), p)
        np.testing.assert_array_equal(idx, pair_index(b.ravel(), a.ravel(), p))  # unordered
        assert sorted(set(idx.tolist())) == list(range(n_pairs(p)))


def test_caller_spring_parameters() -> None:
    laws = (
        SpringLaw((1, 1), K=3.0, R0=4.0, RC=4.2),
        SpringLaw((2, 1), K=2.0, R0=4.0, epsc=0.5),  # order of the pair does not matter
        SpringLaw((2, 2), K=1.0, RC=5.0),  # R0 defaults to the lattice distance
    )
    model = build_model(halves(), ModelParams(lattice=TRI, springs=SpringTable(laws, builtin=False)))
    got = {t.phases: (t.K, t.R0, t.RC) for t in model.bond_types}
    assert got == {(1, 1): (3.0, 4.0, 4.2), (1, 2): (2.0, 4.0, 6.0), (2, 2): (1.0, 4.0, 5.0)}


@pytest.mark.parametrize(
    "laws, message",
    [
        ((SpringLaw((1, 1), 1.0, RC=5.0), SpringLaw((2, 2), 1.0, RC=5.0)), r"no spring parameters for phases \(1, 2\)"),
        ((SpringLaw((1, 1), 1.0, RC=5.0), SpringLaw((1, 2), 1.0, RC=5.0), SpringLaw((2, 2), 1.0, RC=3.0)), "must be > R0"),
        ((SpringLaw((1, 1), 0.0, RC=5.0), SpringLaw((1, 2), 1.0, RC=5.0), SpringLaw((2, 2), 1.0, RC=5.0)), "K 0.0 must be > 0"),
        ((SpringLaw((1, 1), 1.0), SpringLaw((1, 2), 1.0, RC=5.0), SpringLaw((2, 2), 1.0, RC=5.0)), "exactly one of RC and epsc"),
        (
            (SpringLaw((1, 1), 1.0, RC=5.0), SpringLaw((1, 2), 1.0, RC=5.0), SpringLaw((2, 2), 1.0, RC=5.0), SpringLaw((1, 3), 1.0, RC=5.0)),
            r"phases \(1, 3\) shell 1 but the model has 2 phase",
        ),
    ],
)
def test_bad_spring_tables(laws: tuple[SpringLaw, ...], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        build_model(halves(), ModelParams(lattice=TRI, springs=SpringTable(laws, builtin=False)))


def test_square_lattice_second_shell_types() -> None:
    params = ModelParams(lattice=LatticeParams("square", 4.0, shells=2), clamps=ClampParams("none"),
                         springs=SpringTable(tuple(SpringLaw(p, 1.0, epsc=0.1, shell=s) for s in (1, 2) for p in ((1, 1), (1, 2), (2, 2))), builtin=False))
    model = build_model(halves(), params)
    length = np.linalg.norm(model.positions[model.bonds[:, 0]] - model.positions[model.bonds[:, 1]], axis=1)
    diagonal = model.bond_type > 3
    np.testing.assert_allclose(length[diagonal], 4.0 * math.sqrt(2.0), rtol=1e-12)
    np.testing.assert_allclose(length[~diagonal], 4.0, rtol=1e-12)
    r0 = {t.type: t.R0 for t in model.bond_types}
    assert r0[4] == pytest.approx(4.0 * math.sqrt(2.0), rel=1e-15) and r0[1] == 4.0


def test_void_sites_have_no_particles_and_counts_add_up() -> None:
    labels = np.ones((40, 60), dtype=np.uint8)
    labels[10:30, 20:40] = 0
    field = PhaseField(labels, (60.0, 40.0), 1)
    model = build_model(field, ModelParams(lattice=TRI, clamps=ClampParams("none")))
    sites = fit_lattice(TRI, field.extent).positions()
    void = field.sample(sites) == 0
    np.testing.assert_array_equal(model.site, np.flatnonzero(~void))
    assert model.stats.void_sites == int(void.sum())
    assert sum(model.atom_counts().values()) == model.n_atoms
    assert sum(model.bond_counts().values()) == model.n_bonds


def test_drop_floating_keeps_what_the_clamps_hold() -> None:
    labels = np.ones((40, 60), dtype=np.uint8)
    labels[:, 28:32] = 0  # a void band splits the model into two halves, each held by a clamp
    labels[12:28, 6:22] = 0  # a hole around an island: x in [10, 18), y in [16, 24)
    labels[16:24, 10:18] = 1
    field = PhaseField(labels, (60.0, 40.0), 1)
    kept = build_model(field, ModelParams(lattice=TRI, clamps=ClampParams("x", 1.0), drop_floating=True))
    everything = build_model(field, ModelParams(lattice=TRI, clamps=ClampParams("x", 1.0)))
    x, y = everything.positions[:, 0], everything.positions[:, 1]
    island = (x >= 10.0) & (x < 18.0) & (y >= 16.0) & (y < 24.0)
    assert kept.stats.floating_removed == int(island.sum()) > 0
    assert kept.n_atoms == everything.n_atoms - kept.stats.floating_removed


def composite_model(kind: str, spacing: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|site - image| fraction, sampling error and bound of a Poisson composite, labels 0..2."""
    field = generate("poisson-composite", {"lx": 300, "ly": 240, "radius": 15, "area_fraction": 0.35, "seed": seed}).field
    shells = 2 if kind == "square" else 1
    laws = tuple(SpringLaw(p, 1.0, epsc=0.1, shell=s) for s in range(1, shells + 1) for p in ((1, 1), (1, 2), (2, 2)))
    params = ModelParams(lattice=LatticeParams(kind, spacing, shells), springs=SpringTable(laws, builtin=False))  # type: ignore[arg-type]
    s = build_model(field, params).stats
    error = np.abs(np.array(s.site_fractions) - np.array(s.image_fractions))
    return error, np.array(s.fraction_sampling_error), np.array(s.fraction_error_bound)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("kind", ["triangular", "square"])
@pytest.mark.parametrize("spacing", [2.0, 4.0, 8.0])
def test_phase_fractions_within_the_sampling_error(kind: str, spacing: float, seed: int) -> None:
    """Particle (site) fractions equal the image's area fractions within 3 sampling errors.

    The sampling error sigma is the spread of the site fractions over 16 random placements of
    the lattice; one model is one such placement, so |error| <= 3 sigma fails with a chance of
    well under 1 % per case for a near-normal spread (seeded: the outcome is fixed). Observed
    |error| / sigma for these 18 cases is at most 1.6.
    """
    error, sigma, bound = composite_model(kind, spacing, seed)
    assert np.all(error[1:] <= 3.0 * sigma[1:])
    assert np.all(error <= bound)  # the guaranteed worst case holds too
    assert sigma[1] > 0 and sigma[1] < 0.02 * bound[1]  # ... and is far from sharp here


def test_sampling_error_grows_with_the_spacing() -> None:
    sigmas = [composite_model("triangular", s, 0)[1][1] for s in (1.0, 4.0, 16.0)]
    assert sigmas[0] < sigmas[1] < sigmas[2]


def test_error_bound_is_attainable_by_aligned_stripes() -> None:
    """Stripes whose edges lie just above lattice rows: every boundary row is misattributed."""
    lat = fit_lattice(TRI, (60.0, 60.0))
    rows_y = np.unique(lat.positions()[:, 1])
    labels = np.ones((600, 60), dtype=np.uint8)  # 0.1 pixel rows: edges placed finely
    y_edges = rows_y[1::2] - 0.05  # edge just below every other row: that row samples phase 2
    pixel_rows_from_bottom = np.round(y_edges / 0.1).astype(int)
    for r in pixel_rows_from_bottom:
        labels[600 - r - 9 : 600 - r] = 2  # a thin band of phase 2 just above each edge (0.9 high)
    field = PhaseField(labels, (60.0, 60.0), 2)
    model = build_model(field, ModelParams(lattice=TRI, clamps=ClampParams("none")))
    s = model.stats
    error = abs(s.site_fractions[2] - s.image_fractions[2])
    assert error <= s.fraction_error_bound[2]
    assert error > 0.1 * s.fraction_error_bound[2]  # the worst case is not a gross overestimate
