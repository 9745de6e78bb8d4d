"""Property tests (hypothesis) over random pictures, lattices and notches.

Each property is checked against an independent computation: pixel lookup by explicit formula,
neighbour pairs by KD-tree, segment-rectangle intersection by separating axes.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from i2p_support import read_data
from scipy.spatial import cKDTree

from img2particle.clamps import ClampParams
from img2particle.datafile import write_lammps_data
from img2particle.errors import ModelError, NotchError, SegmentationError
from img2particle.lattice import LatticeParams, fit_lattice
from img2particle.model import ModelParams, build_model
from img2particle.notch import Crack
from img2particle.phase_field import PhaseField
from img2particle.segment import SegmentParams, segment
from img2particle.springs import SpringLaw, SpringTable, all_pairs

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def spring_table(n_phases: int, shells: int) -> SpringTable:
    laws = tuple(SpringLaw(p, 1.0 + p[0] + 10 * p[1], epsc=0.05, shell=s) for s in range(1, shells + 1) for p in all_pairs(n_phases))
    return SpringTable(laws, builtin=False)


@st.composite
def phase_fields(draw: st.DrawFn) -> PhaseField:
    n_phases = draw(st.integers(1, 3))
    coarse_h, coarse_w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    coarse = draw(st.lists(st.integers(0, n_phases), min_size=coarse_h * coarse_w, max_size=coarse_h * coarse_w))
    block = draw(st.integers(1, 6))  # blocks of pixels make regions, not only specks
    labels = np.kron(np.array(coarse, dtype=np.uint8).reshape(coarse_h, coarse_w), np.ones((block, block), np.uint8))
    pixel = draw(st.sampled_from([0.25, 0.5, 1.0, 1.7, 3.0]))
    h, w = labels.shape
    return PhaseField(np.ascontiguousarray(labels), (w * pixel, h * pixel), n_phases)


@st.composite
def lattices(draw: st.DrawFn, extent: tuple[float, float]) -> LatticeParams:
    kind = draw(st.sampled_from(["triangular", "square"]))
    shells = draw(st.integers(1, 2)) if kind == "square" else 1
    top = min(extent) / 2.5
    spacing = draw(st.floats(min_value=top / 20.0, max_value=top, allow_nan=False))
    return LatticeParams(kind, spacing, shells)  # type: ignore[arg-type]


def pixel_of(field: PhaseField, xy: np.ndarray) -> np.ndarray:
    """Independent lookup: column from x, row from the top (picture rows point down)."""
    h, w = field.labels.shape
    col = np.minimum((xy[:, 0] / (field.extent[0] / w)).astype(int), w - 1)
    row_from_bottom = np.minimum((xy[:, 1] / (field.extent[1] / h)).astype(int), h - 1)
    return field.labels[h - 1 - row_from_bottom, col]


@SETTINGS
@given(data=st.data())
def test_model_invariants(data: st.DataObject) -> None:
    field = data.draw(phase_fields())
    lat_params = data.draw(lattices(field.extent))
    params = ModelParams(lattice=lat_params, clamps=ClampParams("none"), springs=spring_table(field.n_phases, lat_params.shells))
    sites = fit_lattice(lat_params, field.extent).positions()
    label = pixel_of(field, sites)
    if not (label > 0).any():
        with pytest.raises(ModelError, match="no particles left"):
            build_model(field, params)
        return
    model = build_model(field, params)

    # particles: exactly the material sites, in site order, with their pixel's phase
    np.testing.assert_array_equal(model.site, np.flatnonzero(label > 0))
    np.testing.assert_array_equal(model.phase, label[label > 0])
    np.testing.assert_array_equal(model.atom_type, model.phase)  # no clamps here

    # springs: all lattice neighbour pairs (KD-tree) between particles, each once
    s = lat_params.spacing
    reach = s * (math.sqrt(2.0) if lat_params.shells == 2 else 1.0) * (1 + 1e-6)
    pairs = cKDTree(sites).query_pairs(reach, output_type="ndarray")
    expected = np.sort(pairs[(label[pairs[:, 0]] > 0) & (label[pairs[:, 1]] > 0)], axis=1)
    got = model.site[model.bonds]
    assert np.all(got[:, 0] < got[:, 1])
    np.testing.assert_array_equal(np.unique(got, axis=0), np.unique(expected, axis=0))
    assert got.shape[0] == expected.shape[0]  # each spring once

    # spring type from the unordered phase pair and the shell
    pair_type = {p: k for k, p in enumerate(all_pairs(field.n_phases), start=1)}
    length = np.linalg.norm(model.positions[model.bonds[:, 1]] - model.positions[model.bonds[:, 0]], axis=1)
    shell = np.where(length > 1.2 * s, 2, 1)
    a, b = model.phase[model.bonds[:, 0]], model.phase[model.bonds[:, 1]]
    want = [(sh - 1) * len(pair_type) + pair_type[(min(x, y), max(x, y))] for x, y, sh in zip(a.tolist(), b.tolist(), shell.tolist())]
    np.testing.assert_array_equal(model.bond_type, want)
    r0 = np.array([t.R0 for t in model.bond_types])[model.bond_type - 1]
    np.testing.assert_allclose(length, r0, rtol=1e-9)  # every spring starts at its rest length

    # phase fractions: the guaranteed bound always holds
    st_ = model.stats
    error = np.abs(np.array(st_.site_fractions) - np.array(st_.image_fractions))
    assert np.all(error <= np.array(st_.fraction_error_bound) + 1e-12)

    # the data file says exactly this
    buf = io.BytesIO()
    write_lammps_data(buf, model, "property test")
    parsed = read_data_bytes(buf.getvalue())
    np.testing.assert_array_equal(parsed.atoms[:, 3:5], model.positions)
    np.testing.assert_array_equal(parsed.atoms[:, 2], model.atom_type)
    np.testing.assert_array_equal(parsed.bonds[:, 1:], np.column_stack([model.bond_type, model.bonds + 1]))


def read_data_bytes(content: bytes):  # type: ignore[no-untyped-def]
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.data"
        path.write_bytes(content)
        return read_data(path)


def segment_meets_rect(a: np.ndarray, b: np.ndarray, corners: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Separating-axis test of segments a-b against a rectangle (corners, unit axes as rows).

    Returns (meets, margin): margin is the largest separation over the candidate axes (the
    rectangle's two axes and each segment's normal; negative: overlap). |margin| tiny means the
    segment only touches the boundary, where round-off decides: such cases are ambiguous.
    """
    margin = np.full(a.shape[0], -np.inf)
    for axis in axes:
        proj = corners @ axis
        sa, sb = a @ axis, b @ axis
        margin = np.maximum(margin, np.maximum(np.minimum(sa, sb) - proj.max(), proj.min() - np.maximum(sa, sb)))
    d = b - a
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1, keepdims=True)
    proj = corners @ normal.T  # (4, M)
    line = np.sum(a * normal, axis=1)
    margin = np.maximum(margin, np.maximum(proj.min(axis=0) - line, line - proj.max(axis=0)))
    return margin <= 0, margin


@SETTINGS
@given(
    cx=st.floats(0.3, 0.7),
    cy=st.floats(0.3, 0.7),
    length=st.floats(0.05, 0.5),
    width=st.floats(0.0, 0.2),
    angle=st.floats(-180.0, 180.0),
    spacing=st.floats(3.0, 12.0),
    kind=st.sampled_from(["triangular", "square"]),
)
def test_notch_cuts_exactly_its_region(
    cx: float, cy: float, length: float, width: float, angle: float, spacing: float, kind: str
) -> None:
    extent = (200.0, 150.0)
    crack = Crack(length * 150.0, width * 150.0, angle, (cx * 200.0, cy * 150.0))
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    u, v = np.array([c, s]) * crack.length / 2, np.array([-s, c]) * crack.width / 2
    centre = np.array(crack.centre)
    corners = np.array([centre - u - v, centre + u - v, centre + u + v, centre - u + v])
    assume(np.all(corners > 0) and np.all(corners < extent))
    field = PhaseField(np.ones((15, 20), np.uint8), extent, 1)
    lat = LatticeParams(kind, spacing, 2 if kind == "square" else 1)  # type: ignore[arg-type]
    sites = fit_lattice(lat, extent).positions()
    # inside the closed rectangle, by local coordinates
    rel = sites - centre
    du, dv = rel @ np.array([c, s]), rel @ np.array([-s, c])
    inside = (np.abs(du) <= crack.length / 2) & (np.abs(dv) <= crack.width / 2)
    edge = (np.abs(np.abs(du) - crack.length / 2) < 1e-9) | (np.abs(np.abs(dv) - crack.width / 2) < 1e-9)
    assume(not np.any(edge & (np.abs(du) <= crack.length / 2 + 1e-9) & (np.abs(dv) <= crack.width / 2 + 1e-9)))
    params = ModelParams(lattice=lat, clamps=ClampParams("none"), notches=(crack,), springs=spring_table(1, lat.shells))
    try:
        model = build_model(field, params)
    except NotchError as exc:  # a short crack between rows may miss every particle and spring
        assert "removes no particle and cuts no spring" in str(exc)
        return
    event("notch cut")
    np.testing.assert_array_equal(model.site, np.flatnonzero(~inside))
    topo = fit_lattice(lat, extent).topology().pairs
    both = ~inside[topo[:, 0]] & ~inside[topo[:, 1]]
    candidates = topo[both]
    axes = np.array([[c, s], [-s, c]])
    meets, margin = segment_meets_rect(sites[candidates[:, 0]], sites[candidates[:, 1]], corners, axes)
    clear = np.abs(margin) > 1e-9 * spacing
    key = lambda pairs: pairs[:, 0].astype(np.int64) * sites.shape[0] + pairs[:, 1]  # noqa: E731
    expected = key(candidates[clear & ~meets])
    got = key(model.site[model.bonds])
    got = got[~np.isin(got, key(candidates[~clear]))]
    np.testing.assert_array_equal(np.sort(got), np.sort(expected))


@settings(max_examples=60, deadline=None)
@given(
    levels=st.lists(st.integers(0, 255), min_size=4, max_size=64),
    n_phases=st.integers(2, 4),
    method=st.sampled_from(["multiotsu", "kmeans", "bins"]),
    order=st.sampled_from(["dark-first", "bright-first"]),
)
def test_segmentation_is_monotone_in_gray_level(levels: list[int], n_phases: int, method: str, order: str) -> None:
    gray = np.array(levels, dtype=np.uint8).reshape(1, -1)
    params = SegmentParams(n_phases=n_phases, method=method, order=order)  # type: ignore[arg-type]
    try:
        result = segment(gray, params)
    except SegmentationError as exc:
        assert "cannot" in str(exc)
        assert np.unique(gray).size < n_phases or "empty" in str(exc)
        return
    flat = result.labels.ravel()
    assert set(flat.tolist()) == set(range(1, n_phases + 1))  # every phase present
    ranked = flat[np.argsort(gray.ravel(), kind="stable")]
    step = np.diff(ranked.astype(int))
    assert np.all(step >= 0) if order == "dark-first" else np.all(step <= 0)
    same = gray.ravel()[:, None] == gray.ravel()[None, :]
    assert np.all(flat[:, None] == flat[None, :], where=same)  # equal levels, equal phase
