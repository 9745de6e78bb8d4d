"""The Griffith study at test size: the crack removes exactly the springs crossing its line, the
fracture energy derivation equals a direct count on a built lattice, the toughness fit recovers
a synthetic K_IC, the linear first-break prediction is consistent with the energy release rate,
and the engine's quasi-static peak is the linear first-break load (both breaking policies), on
plates of a few hundred particles."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from imagemech.pipeline.config import ConfigError
from imagemech.scene import Spring
from imagemech.studies import griffith as g
from imagemech.studies.config import griffith_plates, validate
from imagemech.studies.engine import OK

SPRING = {1: Spring("leb", 1.0, 1.0, 1.01)}


def _pairs(plate: g.Plate) -> np.ndarray:
    return plate.data.bond_indices()


def test_centre_crack_removes_the_springs_crossing_its_line():
    spec = g.PlateSpec(nx=12, ny=10, crack_springs=5)
    plate = g.build_plate(spec)
    full = g.build_plate(g.PlateSpec(nx=12, ny=10))
    xy = plate.xy
    assert plate.data.natoms == full.data.natoms == 120
    assert plate.data.nbonds + 5 == full.data.nbonds and len(plate.removed) == 5
    # every removed spring crosses the crack line, its midpoint within c of the centre; they are
    # the 5 crossing springs nearest the centre (midpoints a/2 apart: -a, -a/2, 0, a/2, a)
    a, b = xy[plate.removed[:, 0]], xy[plate.removed[:, 1]]
    assert g.crossing(a, b, spec.crack_y).all()
    mid = np.sort(0.5 * (a[:, 0] + b[:, 0]) - spec.centre_x)
    np.testing.assert_allclose(mid, [-1.0, -0.5, 0.0, 0.5, 1.0], atol=1e-12)
    assert spec.c == pytest.approx(1.25) and spec.crack_length == pytest.approx(2.5)
    # the intact springs crossing the line lie outside the crack, none is a row spring
    ids = _pairs(plate)
    cross = g.crossing(xy[ids[:, 0]], xy[ids[:, 1]], spec.crack_y)
    imid = 0.5 * (xy[ids[cross, 0], 0] + xy[ids[cross, 1], 0])
    assert cross.sum() == 2 * spec.nx - 1 - 5 and np.all(np.abs(imid - spec.centre_x) > spec.c)
    # symmetric under the half turn about the crack centre
    centre = np.array([spec.centre_x, spec.crack_y])
    turned = np.sort(np.round(2 * centre - 0.5 * (a + b), 9), axis=0)
    np.testing.assert_allclose(turned, np.sort(np.round(0.5 * (a + b), 9), axis=0), atol=1e-9)
    # grips: the bottom and top rows, nothing else
    assert set(np.flatnonzero(plate.data.types == 2)) == set(np.flatnonzero(plate.row == 0))
    assert set(np.flatnonzero(plate.data.types == 3)) == set(np.flatnonzero(plate.row == spec.ny - 1))


def test_edge_crack_cuts_from_the_left_edge():
    spec = g.PlateSpec(nx=10, ny=8, crack_springs=4, edge=True)
    plate = g.build_plate(spec)
    a, b = plate.xy[plate.removed[:, 0]], plate.xy[plate.removed[:, 1]]
    np.testing.assert_allclose(np.sort(0.5 * (a[:, 0] + b[:, 0])), [0.25, 0.75, 1.25, 1.75])
    assert g.crossing(a, b, spec.crack_y).all() and spec.c == pytest.approx(2.0)


@pytest.mark.parametrize("ratio, nx, n", [(0.1, 80, 15), (0.2, 80, 31), (0.4, 80, 63), (0.2, 20, 7), (0.05, 20, 1)])
def test_crack_springs_are_odd_and_nearest_the_ratio(ratio, nx, n):
    assert g.centre_crack_springs(ratio, nx) == n
    assert g.ny_for(80, 1.5) % 2 == 0


def test_even_centre_crack_and_odd_rows_are_refused():
    with pytest.raises(ValueError, match="odd number"):
        g.PlateSpec(nx=12, ny=10, crack_springs=4)
    with pytest.raises(ValueError, match="even ny"):
        g.PlateSpec(nx=12, ny=9)


@pytest.mark.parametrize("k, a, eps_c", [(1.0, 1.0, 0.01), (1e-3, 10.0, 0.01), (2.5, 0.5, 0.07)])
def test_fracture_energy_equals_a_direct_count(k, a, eps_c):
    """G = K a eps_c^2 from 2 crossing springs per length a (the module's derivation), against
    the springs counted on the built lattice (2 nx - 1 across W = (nx - 1/2) a), exactly."""
    for crack in (0, 7):
        plate = g.build_plate(g.PlateSpec(nx=20, ny=12, a=a, crack_springs=crack))
        count = g.counted_fracture_energy(plate, k, a, a * (1 + eps_c))
        assert count["crossing_springs"] == 2 * 20 - 1
        assert count["per_length"] == pytest.approx(2.0 / a, rel=1e-12)
        assert count["G"] == pytest.approx(g.fracture_energy(k, a, eps_c), rel=1e-12)
    assert g.griffith_toughness(k, a, eps_c) == pytest.approx(k * eps_c * math.sqrt(2 * a / math.sqrt(3)), rel=1e-12)


def test_uncracked_plate_has_the_lattice_modulus():
    """E = 2K/sqrt(3) within 1%: the free zigzag edges of a 30-particle-wide plate soften it by
    O(a / W) (-0.6% at W = 19.5 a, -0.3% at 39.5 a)."""
    spec = g.PlateSpec(nx=30, ny=g.ny_for(30, 1.5))
    lin = g.linear_plate(g.build_plate(spec), SPRING)
    assert lin.reaction * spec.height / spec.width == pytest.approx(g.lattice_modulus(1.0), rel=0.01)


def test_finite_width_corrections():
    al = np.array([0.0, 0.1, 0.2, 0.4, 0.6, 0.7])
    t, f = g.finite_width(al, "tada"), g.finite_width(al, "feddersen")
    assert t[0] == f[0] == 1.0 and np.all(np.diff(t) > 0)
    # Feddersen's secant is within 0.3% of Tada's polynomial up to 2c/W = 0.7 (both handbook formulas)
    np.testing.assert_allclose(f, t, rtol=3e-3)
    assert float(g.finite_width(0.5, "tada")) == pytest.approx(0.9975 * math.sqrt(2.0) ** 0.5, rel=1e-12)
    assert np.all(g.finite_width(al, "none") == 1.0)
    with pytest.raises(ValueError, match="one of"):
        g.finite_width(0.1, "isida")


def test_fit_recovers_a_synthetic_toughness():
    w, k_ic = 79.5, 0.0207
    c = np.array([3.75, 7.75, 11.75, 15.75])
    sigma = k_ic / (np.sqrt(np.pi * c) * g.finite_width(2 * c / w, "tada"))
    fit = g.fit_toughness(c, sigma, w, "tada")
    assert fit.k_ic == pytest.approx(k_ic, rel=1e-12) and fit.slope == pytest.approx(-0.5, abs=1e-12)
    assert fit.rms_rel < 1e-12
    # 1% scatter: K_IC to about 1% / sqrt(4), the slope to a few hundredths
    noisy = sigma * (1 + 0.01 * np.array([1, -1, -1, 1]))
    fit = g.fit_toughness(c, noisy, w, "tada")
    assert fit.k_ic == pytest.approx(k_ic, rel=0.01) and abs(fit.slope + 0.5) < 0.03
    # without the finite-width correction the same data look less steep than c^-1/2
    assert g.fit_toughness(c, sigma, w, "none").slope < -0.5


def test_release_rate_and_stress_route_agree():
    """sqrt(E G_onset) (compliance, no finite-width formula) and sigma sqrt(pi c) F (Tada) describe
    the same stress intensity at the first break: within 5% at c = 3.75 a (measured 3.7%; the
    central difference over 2c +- a on a crack of 7.5 a, and the lattice's departure from the
    continuum K field, shrink as c / a grows: 1% at c = 15.75 a)."""
    spec = g.PlateSpec(nx=40, ny=g.ny_for(40, 1.5), crack_springs=g.centre_crack_springs(0.2, 40))
    lin = g.linear_plate(g.build_plate(spec), SPRING)
    k_stress = float(g.apparent_toughness(lin.stress_first_break, spec.c, spec.width, "tada"))
    k_energy = math.sqrt(g.lattice_modulus(1.0) * g.onset_release_rate(spec, SPRING, lin.u_first_break))
    assert k_energy == pytest.approx(k_stress, rel=0.05)
    assert lin.first_spring >= 0 and lin.stretch[lin.first_spring] > 0


@pytest.fixture(scope="module")
def small_runs(tmp_path_factory, caps):
    st = g.GriffithSettings(nx=20, aspect=1.5)
    tmp = tmp_path_factory.mktemp("griffith")
    return st, {(r, p): g.run_plate(st, r, p, tmp / f"{r}-{p}", caps=caps) for r, p in
                ((0.0, "one"), (0.2, "one"), (0.2, "all"))}


def test_engine_peak_is_the_linear_first_break(small_runs):
    """The peak is the last increment before the break: below the linear first-break stress by
    at most one increment (1/200) plus the geometric nonlinearity the linearisation drops
    (O(strain) < eps_c = 1%); measured 0.9945 at this size. The plate then breaks through in the
    same increment, every relaxation converged."""
    st, runs = small_runs
    row, cv = runs[(0.2, "one")]
    assert row["status"] == OK and row["converged"] and row["failed"]
    assert abs(row["engine_over_linear"] - 1.0) <= g.linear_tolerance(st)
    assert row["peak_stress"] < row["linear_stress"] <= row["peak_stress_upper"] * (1 + st.eps_c)
    assert row["first_break_increment"] == row["peak_increment"] + 1 and row["broken_at_peak"] == 0
    assert row["stress_after"] < 0.05 * row["peak_stress"]
    # lattice trapping: the first-break toughness is well above Griffith's sqrt(E G) (docs/studies.md)
    assert 1.4 < row["k_over_griffith"] < 2.2 and 1.4 < row["k_energy_over_griffith"] < 2.2
    assert list(cv.columns[:4]) == ["ratio", "policy", "step", "strain"]


def test_policies_share_every_increment_before_the_first_break(small_runs):
    """Before any spring breaks the two policies do the same arithmetic: the same peak, bit for bit."""
    _, runs = small_runs
    one, all_ = runs[(0.2, "one")][0], runs[(0.2, "all")][0]
    assert one["peak_stress"] == all_["peak_stress"] and one["peak_increment"] == all_["peak_increment"]


def test_uncracked_run_gives_the_modulus(small_runs):
    row, _ = small_runs[1][(0.0, "one")]
    assert row["status"] == OK and row["broken_at_peak"] == 0
    assert row["modulus_engine"] == pytest.approx(row["modulus_lattice"], rel=0.01)


def test_tables_fits_and_checks(small_runs, tmp_path):
    st, runs = small_runs
    rows = pd.DataFrame([r for r, _ in runs.values()])
    fake = rows[rows["ratio"] == 0.2].iloc[[0]].copy()     # a second crack, synthetic, for the fit
    fake["ratio"], fake["c"], fake["alpha"], fake["c_over_a"] = 0.4, 3.75, 0.385, 3.75
    fake["peak_stress"] = fake["linear_stress"] = float(rows[rows["ratio"] == 0.2]["peak_stress"].iloc[0]) * 0.7
    fake["engine_over_linear"] = 1.0
    rows = pd.concat([rows, fake], ignore_index=True)
    fit = g.fits(rows, st, "one")
    assert set(fit["correction"]) == set(g.CORRECTIONS) and set(fit["source"]) == {"engine", "linear"}
    chk = g.checks(rows, fit, st, "one", tolerance=0.1, slope_tolerance=0.1)
    assert len(chk) == 4 and chk["passed"].iloc[0]
    curves = pd.concat([cv for _, cv in runs.values()], ignore_index=True)
    sizes = g.size_series([16, 24], 0.2, aspect=1.5, k=1.0, a=1.0, eps_c=0.01)
    assert list(sizes["nx"]) == [16, 24] and sizes["k_over_griffith"].is_monotonic_increasing
    g.figure(rows, curves, sizes, st, "one", tmp_path / "griffith.png")
    assert (tmp_path / "griffith.png").stat().st_size > 10_000


def test_config_section_defaults_and_errors():
    cfg = validate({"run": ["griffith"]}, {})
    assert cfg["griffith"]["policies"] == ["one", "all"] and cfg["griffith"]["ftol_fraction"] == 1e-5
    assert griffith_plates(cfg)[:2] == ["0-one", "0.1-one"] and "0.4-all" in griffith_plates(cfg)
    with pytest.raises(ConfigError, match=r"^studies\.griffith\.policies\[0\]: 'some' is not one of"):
        validate({"griffith": {"policies": ["some"]}}, {})
    with pytest.raises(ConfigError, match=r"^studies\.griffith: Additional properties are not allowed \('crack'"):
        validate({"griffith": {"crack": [0.1]}}, {})
