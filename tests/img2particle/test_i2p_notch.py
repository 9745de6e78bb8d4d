"""A notch removes exactly the particles inside it and every spring that meets it."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from img2particle.clamps import ClampParams
from img2particle.errors import ModelError, NotchError
from img2particle.lattice import LatticeParams, fit_lattice
from img2particle.model import ModelParams, build_model
from img2particle.notch import Crack, EdgeNotch, MaskNotch, parse_notch_spec
from img2particle.phase_field import PhaseField

EXTENT = (400.0, 300.0)
LATTICE = LatticeParams("triangular", 10.0)


def uniform_field(extent: tuple[float, float] = EXTENT) -> PhaseField:
    return PhaseField(np.ones((30, 40), dtype=np.uint8), extent, 1)


def lattice_sites() -> np.ndarray:
    return fit_lattice(LATTICE, EXTENT).positions()


def segment_meets_polygon(a: np.ndarray, b: np.ndarray, corners: np.ndarray, samples: int = 2001) -> np.ndarray:
    """Independent check: any of many points along the segment inside the convex polygon."""
    t = np.linspace(0.0, 1.0, samples)
    hit = np.zeros(a.shape[0], dtype=bool)
    for k in t:
        hit |= inside_convex(a + k * (b - a), corners)
    return hit


def inside_convex(p: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Closed convex polygon test by cross products (counter-clockwise corners)."""
    ok = np.ones(p.shape[0], dtype=bool)
    for i in range(len(corners)):
        e = corners[(i + 1) % len(corners)] - corners[i]
        d = p - corners[i]
        ok &= e[0] * d[:, 1] - e[1] * d[:, 0] >= -1e-9
    return ok


def check_notch(notch, corners: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    params = ModelParams(lattice=LATTICE, clamps=ClampParams("none"), notches=(notch,))
    model = build_model(uniform_field(), params)
    sites = lattice_sites()
    inside = inside_convex(sites, corners)
    kept = np.flatnonzero(~inside)
    np.testing.assert_array_equal(model.site, kept)  # exactly the sites outside survive, in order
    # springs: the lattice topology among surviving sites minus those meeting the notch
    topo = fit_lattice(LATTICE, EXTENT).topology().pairs
    both = ~inside[topo[:, 0]] & ~inside[topo[:, 1]]
    candidates = topo[both]
    crossing = segment_meets_polygon(sites[candidates[:, 0]], sites[candidates[:, 1]], corners)
    expected = {(int(i), int(j)) for i, j in candidates[~crossing]}
    got = {(int(model.site[i]), int(model.site[j])) for i, j in model.bonds}
    assert got == expected


def test_edge_notch_from_bottom() -> None:
    notch = EdgeNotch(depth=120.0, width=25.0)
    corners = np.array([[187.5, 0.0], [212.5, 0.0], [212.5, 120.0], [187.5, 120.0]])
    check_notch(notch, corners)


def test_narrow_edge_notch_still_separates() -> None:
    """Narrower than the spacing: springs across it are cut although few particles are inside."""
    notch = EdgeNotch(depth=100.0, width=3.0, position=201.0)
    corners = np.array([[199.5, 0.0], [202.5, 0.0], [202.5, 100.0], [199.5, 100.0]])
    check_notch(notch, corners)


def test_edge_notch_from_left() -> None:
    notch = EdgeNotch(depth=90.0, width=30.0, edge="left", position=150.0)
    corners = np.array([[0.0, 135.0], [90.0, 135.0], [90.0, 165.0], [0.0, 165.0]])
    check_notch(notch, corners)


@pytest.mark.parametrize("angle", [90.0, 37.0, 150.0])
def test_centre_and_inclined_crack(angle: float) -> None:
    notch = Crack(length=120.0, width=14.0, angle=angle, centre=(190.0, 140.0))
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    u = np.array([c, s]) * 60.0
    v = np.array([-s, c]) * 7.0
    centre = np.array([190.0, 140.0])
    corners = np.array([centre - u - v, centre + u - v, centre + u + v, centre - u + v])
    check_notch(notch, corners)


def test_zero_width_crack_cuts_springs_only() -> None:
    notch = Crack(length=100.0, width=0.0, angle=90.0, centre=(201.0, 150.0))
    model = build_model(uniform_field(), ModelParams(lattice=LATTICE, clamps=ClampParams("none"), notches=(notch,)))
    sites = lattice_sites()
    assert model.n_atoms == sites.shape[0]
    a, b = model.positions[model.bonds[:, 0]], model.positions[model.bonds[:, 1]]
    crosses = ((a[:, 0] - 201.0) * (b[:, 0] - 201.0) < 0) & (np.maximum(a[:, 1], b[:, 1]) >= 100.0) & (
        np.minimum(a[:, 1], b[:, 1]) <= 200.0
    )
    assert not crosses.any()
    assert model.stats.notches[0].springs_cut > 0


def test_mask_notch(tmp_path: Path) -> None:
    mask = np.zeros((30, 40), dtype=np.uint8)  # 10 model units per pixel
    mask[0:12, 18:22] = 255  # x in [180, 220), y in [180, 300): a notch from the top
    path = tmp_path / "mask.png"
    cv2.imwrite(str(path), mask)
    model = build_model(uniform_field(), ModelParams(lattice=LATTICE, clamps=ClampParams("none"), notches=(MaskNotch(str(path)),)))
    sites = lattice_sites()
    inside = (sites[:, 0] >= 180.0) & (sites[:, 0] < 220.0) & (sites[:, 1] >= 180.0)
    np.testing.assert_array_equal(model.site, np.flatnonzero(~inside))


@pytest.mark.parametrize(
    "notch, message",
    [
        (EdgeNotch(depth=300.0, width=20.0), "reaches the opposite edge"),
        (EdgeNotch(depth=50.0, width=500.0), "does not fit"),
        (EdgeNotch(depth=50.0, width=40.0, edge="top", position=390.0), "does not fit"),
        (Crack(length=400.0, width=5.0, angle=90.0), "reaches outside"),
        (Crack(length=50.0, width=5.0, angle=0.0, centre=(380.0, 150.0)), "reaches outside"),
    ],
)
def test_notch_larger_than_model(notch, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(NotchError, match=message):
        build_model(uniform_field(), ModelParams(lattice=LATTICE, notches=(notch,)))


def test_notch_in_void_removes_nothing() -> None:
    labels = np.ones((30, 40), dtype=np.uint8)
    labels[20:, 15:25] = 0  # void at the bottom centre
    field = PhaseField(labels, EXTENT, 1)
    with pytest.raises(NotchError, match="removes no particle"):
        build_model(field, ModelParams(lattice=LATTICE, notches=(EdgeNotch(depth=50.0, width=20.0),)))


def test_no_particles_left(tmp_path: Path) -> None:
    path = tmp_path / "all.png"
    cv2.imwrite(str(path), np.full((3, 4), 255, dtype=np.uint8))
    with pytest.raises(ModelError, match="no particles left"):
        build_model(uniform_field(), ModelParams(lattice=LATTICE, notches=(MaskNotch(str(path)),)))


def test_parse_notch_specs() -> None:
    assert parse_notch_spec("edge:bottom,depth=300,width=20") == EdgeNotch(300.0, 20.0, "bottom")
    assert parse_notch_spec("edge:left,depth=3,width=2,position=5") == EdgeNotch(3.0, 2.0, "left", 5.0)
    assert parse_notch_spec("crack:length=200,width=0,angle=60,x=500,y=400") == Crack(200.0, 0.0, 60.0, (500.0, 400.0))
    assert parse_notch_spec("mask:n.png,threshold=10") == MaskNotch("n.png", 10)
