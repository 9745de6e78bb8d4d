"""Material properties from stress-strain curves.

Analytic reference (issue 5): a homogeneous nearest-neighbour triangular spring lattice has
Young's modulus E = 2K / sqrt(3) in 2D (lambda = mu = sqrt(3) K / 4).  To measure it without grip
artefacts the grips are the first and the last particle of every row, moved with the affine
velocity field v_x = rate (x - x_centre) (two clamp types per side: the rows alternate between
two x positions); y is free.  Then the uniaxial affine state is an exact equilibrium of the
lattice (its diagonal springs are unstretched at Poisson ratio 1/3, so the free edges carry no
force) and only the dynamics of the ramp (a constant lag, absorbed by the fit's intercept) and
the O(strain) geometric nonlinearity remain: < 0.1% for strains below 5e-3.  Tolerance: 1%, as
the issue asks; measured 2e-4.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.analysis.properties import (DEFAULT_MIN_FIT_R2, MaterialProperties, StressStrainCurve,
                                           clamp_separation, crack_length, lattice_cross_section,
                                           material_properties, modulus_rejection, properties_table,
                                           stress_strain_from_thermo, youngs_modulus)
from imagemech.analysis.tables import provenance, write_table
from imagemech.culsm import run_culsm_scene
from imagemech.io import write_data
from imagemech.lammps import run_lammps_scene
from imagemech.scene import Clamp, Scene, Spring

K = 1.0
E_ANALYTIC = 2 * K / np.sqrt(3)


@pytest.fixture(scope="module")
def homogeneous(tmp_path_factory):
    d = triangular_lattice(LatticeSpec(nx=30, ny=8))
    x = d.x[:, 0]
    t = d.types.copy()
    first, last = x.min(), x.max()
    t[x == first] = 3                 # even rows' first particle (x = 0)
    t[x == first + 0.5] = 5           # odd rows' first particle
    t[x == last] = 4                  # odd rows' last particle
    t[x == last - 0.5] = 6            # even rows' last particle
    d.types, d.natomtypes, d.masses = t, 6, {k: 1.0 for k in range(1, 7)}
    path = write_data(tmp_path_factory.mktemp("homog") / "homog.data", d)
    rate, xc = 1e-5, 0.5 * (first + last)
    clamps = tuple(Clamp(k, (rate * (x[t == k][0] - xc), None, None)) for k in (3, 4, 5, 6))
    scene = Scene(data_file=path, springs={k: Spring("leb", K, 1.0, 1.5) for k in (1, 2, 3)}, dt=0.1,
                  steps=6000, clamps=clamps, damping=0.05, thermo_every=100)
    return d, scene


def test_homogeneous_lattice_has_the_analytic_modulus(tmp_path, homogeneous, culsm_bin):
    d, scene = homogeneous
    th = run_culsm_scene(scene, tmp_path / "culsm", binary=culsm_bin).thermo
    left, right = (3, 5), (4, 6)  # the outer types gauge the strain
    L0 = clamp_separation(d, left, right)
    W = lattice_cross_section(d)
    assert L0 == pytest.approx(29.5) and W == pytest.approx(8 * np.sqrt(3) / 2)
    curve = stress_strain_from_thermo(th, left, right, length0=L0, width=W)
    assert curve.strain.max() == pytest.approx(6e-3, rel=1e-6)
    E, r2 = youngs_modulus(curve, (1e-3, 5e-3))
    assert abs(E / E_ANALYTIC - 1) < 0.01, E
    assert r2 > 0.9999
    # LAMMPS on the same scene gives the same curve
    lth = run_lammps_scene(scene, tmp_path / "lammps").thermo
    lc = stress_strain_from_thermo(lth, left, right, length0=L0, width=W)
    np.testing.assert_allclose(lc.stress, curve.stress, rtol=0, atol=1e-9 * np.abs(curve.stress).max())


def test_gripping_only_every_other_row_end_underestimates_E(tmp_path, homogeneous, culsm_bin):
    """Why the affine grips: with one grip type per side, the unclamped row ends lack a
    horizontal spring, and that end compliance lowers the apparent modulus by ~1/L (here 6%)."""
    d, scene = homogeneous
    v = 1e-5 * 14.75
    s = dataclasses.replace(scene, clamps=(Clamp(3, (-v, None, None)), Clamp(4, (v, None, None))))
    th = run_culsm_scene(s, tmp_path, binary=culsm_bin).thermo
    curve = stress_strain_from_thermo(th, 3, 4, length0=clamp_separation(d, 3, 4), width=lattice_cross_section(d))
    E, _ = youngs_modulus(curve, (1e-3, 5e-3))
    assert E / E_ANALYTIC - 1 < -0.01


def _triangle() -> StressStrainCurve:
    """Linear to (0.02, 0.04), linear down to 0 at 0.03, then zero: toughness = 0.03 * 0.04 / 2."""
    e = np.linspace(0, 0.04, 401)
    s = np.where(e <= 0.02, 2.0 * e, np.maximum(0.04 - 4.0 * (e - 0.02), 0.0))
    return StressStrainCurve(np.arange(e.size) * 10, e, s, 10.0, 5.0, "x")


def test_properties_of_a_known_curve():
    c = _triangle()
    p = material_properties(c, fit_window=(0.0, 0.015), failure_fraction=0.125)
    assert p.youngs_modulus == pytest.approx(2.0, rel=1e-12) and p.fit_r2 == pytest.approx(1.0)
    assert p.tensile_strength == pytest.approx(0.04) and p.strain_at_peak == pytest.approx(0.02)
    # failure: first point after the peak below 12.5% of it: s < 0.005 <=> e > 0.02875
    assert p.failure_strain == pytest.approx(0.0288, abs=1e-9)
    # area up to failure (the trapezoid rule is exact on piecewise-linear data with knots on the grid)
    e_f = p.failure_strain
    area = 0.5 * 0.02 * 0.04 + 0.5 * (0.04 + (0.04 - 4 * (e_f - 0.02))) * (e_f - 0.02)
    assert p.toughness == pytest.approx(area, rel=1e-12)
    assert p.fracture_energy is None and p.fracture_energy_note.startswith("not determined: no crack")
    assert p.modulus_note is None


def test_fracture_energy_is_released_energy_per_crack_length():
    c = _triangle()
    pe = 1.0 - np.where(c.step >= 2500, 0.25, 0.0)  # 0.25 released between peak (step 2000) and failure
    th = pd.DataFrame({"step": c.step, "pe": pe})
    p = material_properties(c, fit_window=(0.0, 0.015), thermo=th, crack_length=5.0)
    assert p.fracture_energy == pytest.approx(0.25 / 5.0)
    with pytest.raises(ValueError, match="crack_length"):
        material_properties(c, fit_window=(0.0, 0.015), thermo=th, crack_length=0.0)


def _dynamic(seed: int = 4) -> StressStrainCurve:
    """The shape of the paper's clamp reactions (results/paper poisson_rho2.5): the grips' start-up
    reaction (a plateau of rho c v) decaying as springs break, with wave noise on top."""
    e = np.arange(0, 101) * 1e-4
    rng = np.random.default_rng(seed)
    s = 2.1e-6 * np.exp(-e / 5e-3) * (1.0 + 0.03 * rng.standard_normal(e.size))
    s[0] = 0.0
    return StressStrainCurve(np.arange(e.size) * 100, e, s, 1545.0, 1585.0, "x")


def test_a_noisy_falling_curve_gives_no_modulus():
    p = material_properties(_dynamic(), fit_window=(1.6e-4, 6.4e-4))
    assert p.youngs_modulus is None
    slope, r2 = youngs_modulus(_dynamic(), (1.6e-4, 6.4e-4))
    assert slope < 0 and r2 < 0.9 and p.fit_r2 == r2  # the fit quality is still reported
    assert p.modulus_note == modulus_rejection(slope, r2, (1.6e-4, 6.4e-4), DEFAULT_MIN_FIT_R2)
    assert p.modulus_note.startswith("not determined: the linear fit over strain 0.00016..0.00064 has slope -")
    assert "slope not positive" in p.modulus_note and "R^2 below 0.9" in p.modulus_note
    # everything else is still read from the curve
    assert p.tensile_strength == pytest.approx(_dynamic().stress.max()) and p.toughness > 0


@pytest.mark.parametrize("slope, noise, min_r2, reason", [
    (-2.0, 0.0, 0.9, "(slope not positive)"),         # a perfect fit (R^2 = 1) of a falling curve
    (0.0, 0.0, 0.9, "(slope not positive)"),          # flat: slope exactly 0, not polyfit's round-off
    (2.0, 0.05, 0.9, "(R^2 below 0.9)"),              # rising, but mostly noise
    (2.0, 0.05, 0.0, None),                           # the same, with the check switched off
    (2.0, 0.0, 1.0, None),                            # exact: passes even R^2 >= 1
])
def test_modulus_needs_a_positive_slope_and_a_good_fit(slope, noise, min_r2, reason):
    e = np.linspace(0.0, 0.01, 51)
    s = 0.01 + slope * e + noise * np.sin(e * 3000.0)
    c = StressStrainCurve(np.arange(e.size), e, s, 10.0, 5.0, "x")
    p = material_properties(c, fit_window=(0.0, 0.01), min_fit_r2=min_r2)
    if reason is None:
        assert p.youngs_modulus == youngs_modulus(c, (0.0, 0.01))[0] > 0 and p.modulus_note is None
    else:
        assert p.youngs_modulus is None and p.modulus_note.endswith(reason), p.modulus_note


def test_a_clean_linear_curve_keeps_its_modulus():
    e = np.linspace(0.0, 5e-3, 41)
    E = 2.0 / np.sqrt(3.0) * 1e-3  # 2 K / sqrt 3 for K = 1e-3, through an intercept (the dynamic lag)
    c = StressStrainCurve(np.arange(e.size) * 100, e, E * e - 3e-7, 100.0, 10.0, "x")
    p = material_properties(c, fit_window=(1e-3, 4e-3), min_fit_r2=0.999999)
    assert p.youngs_modulus == pytest.approx(E, rel=1e-12) and p.fit_r2 == pytest.approx(1.0, abs=1e-12)
    assert p.modulus_note is None


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan")])
def test_min_fit_r2_outside_0_1_is_refused(bad):
    with pytest.raises(ValueError, match="min_fit_r2 must be in"):
        material_properties(_triangle(), fit_window=(0.0, 0.015), min_fit_r2=bad)


def test_a_value_not_determined_is_an_empty_cell_with_its_reason(tmp_path):
    p = material_properties(_dynamic(), fit_window=(1.6e-4, 6.4e-4))
    out = write_table(properties_table(p, provenance(engine="test")), tmp_path / "props.csv")
    text = out.read_text()
    assert "nan" not in text.lower()
    back = pd.read_csv(out, keep_default_na=False).set_index("quantity")
    assert back.loc["youngs_modulus", "value"] == "" and back.loc["youngs_modulus", "note"] == p.modulus_note
    assert back.loc["fracture_energy", "value"] == ""
    assert back.loc["fracture_energy", "note"].startswith("not determined")
    assert back.loc["tensile_strength", "note"] == "" and float(back.loc["tensile_strength", "value"]) > 0


def test_crack_length_of_a_straight_crack(homogeneous):
    d, _ = homogeneous
    bi = d.bond_indices()
    xa, xb = d.x[bi[:, 0], 0], d.x[bi[:, 1], 0]
    cut = (np.minimum(xa, xb) < 10.3) & (np.maximum(xa, xb) > 10.3)
    # midpoints span the rows: from the first row (y = 0, horizontal spring) to the last
    assert crack_length(d, cut) == pytest.approx(7 * np.sqrt(3) / 2)
    assert crack_length(d, np.zeros(d.nbonds, bool)) == 0.0
    with pytest.raises(ValueError, match="shape"):
        crack_length(d, cut[:-1])


def test_table_has_units_and_provenance(tmp_path):
    p = material_properties(_triangle(), fit_window=(0.0, 0.015))
    t = properties_table(p, provenance(engine="test", seed="none"))
    assert list(t.columns[:3]) == ["quantity", "value", "unit"]
    assert set(t["quantity"]) == set(MaterialProperties.UNITS)
    assert (t["unit"] != "").all() and {"imagemech", "numpy", "machine", "engine", "seed", "fit_window"} <= set(t.columns)
    out = write_table(t, tmp_path / "props.csv")
    back = pd.read_csv(out)
    assert back.loc[back["quantity"] == "youngs_modulus", "value"].item() == p.youngs_modulus


def test_errors(homogeneous):
    d, _ = homogeneous
    c = _triangle()
    with pytest.raises(ValueError, match="fewer than 3 points"):
        youngs_modulus(c, (0.5, 0.6))
    th = pd.DataFrame({"step": [0], "dx_3": [0.0], "fx_3": [0.0]})
    with pytest.raises(KeyError, match="missing columns"):
        stress_strain_from_thermo(th, 3, 4, length0=1.0, width=1.0)
    with pytest.raises(ValueError, match="need particles"):
        clamp_separation(d, 3, 9)


def test_gauge_length_is_between_the_inner_faces_of_thick_clamps():
    # Two-column rigid clamps (img2particle's default width): only the lattice between the inner
    # clamp columns deforms, so L0 = inner face to inner face, not centroid to centroid.
    d = triangular_lattice(LatticeSpec(nx=20, ny=4))
    x = d.x[:, 0]
    t = d.types.copy()
    t[x < 1.6] = 3
    t[x > x.max() - 1.6] = 4
    d.types = t
    inner_left, inner_right = x[t == 3].max(), x[t == 4].min()
    assert clamp_separation(d, 3, 4) == pytest.approx(inner_right - inner_left)
    assert clamp_separation(d, 4, 3) == pytest.approx(inner_right - inner_left)  # order does not matter
    assert clamp_separation(d, 3, 4) < x[t == 4].mean() - x[t == 3].mean()
    # Across y loading the width is the particle extent along x plus one in-row spacing.
    assert lattice_cross_section(d, axis="y") == pytest.approx(np.ptp(x) + 1.0)


# --- quasi-static curves ----------------------------------------------------------------------------
#
# A quasi-static run has one row per load increment, each an equilibrium: no start-up transient,
# and in an increment where springs break the load first rises along the earlier state's secant
# (the grips move with every spring intact), then drops at the new, fixed, grip position.

W_QS, L0_QS, CRACK_QS = 5.0, 10.0, 2.5


def _quasistatic() -> tuple[StressStrainCurve, pd.DataFrame]:
    """Increments of 1e-3 in grip strain. Secant 2 up to 0.004; at 0.005 springs break and the
    secant falls to 1; at 0.007 the rest breaks. PE = sigma eps W L0 / 2 (linear springs)."""
    e = np.arange(8) * 1e-3
    secant = np.array([2.0, 2.0, 2.0, 2.0, 2.0, 1.0, 1.0, 0.0])
    s = secant * e
    breaks = np.array([0, 0, 0, 0, 0, 3, 0, 5])
    th = pd.DataFrame({"step": np.arange(8), "pe": 0.5 * s * e * W_QS * L0_QS, "broken": np.cumsum(breaks),
                       "breaks": breaks})
    return StressStrainCurve(np.arange(8), e, s, L0_QS, W_QS, "x"), th


def test_quasistatic_properties_are_exact_on_a_known_curve():
    c, th = _quasistatic()
    p = material_properties(c, fit_window=(0.0, 0.004), thermo=th, crack_length=CRACK_QS, quasistatic=True,
                            spring_energy=1e-3)
    assert p.loading == "quasistatic"
    assert p.youngs_modulus == pytest.approx(2.0, rel=1e-12) and p.fit_r2 == pytest.approx(1.0, abs=1e-12)
    assert p.fit_intercept == pytest.approx(0.0, abs=1e-15)  # no start-up lag to absorb
    assert p.tensile_strength == pytest.approx(0.008) and p.strain_at_peak == pytest.approx(0.004)
    assert p.failure_strain == pytest.approx(0.007) and p.failure_note is None  # first row below 10% of the peak
    # the area under the recorded curve: e^2 to 0.004, then three chords
    assert p.toughness == pytest.approx(1.6e-5 + 6.5e-6 + 5.5e-6 + 3e-6, rel=1e-12)
    # the grips' work: the breaking increments along the secant of the state before them,
    # 2 (0.005^2 - 0.004^2) / 2 and 1 (0.007^2 - 0.006^2) / 2, per unit gauge area
    work = (1.6e-5 + 9e-6 + 5.5e-6 + 6.5e-6) * W_QS * L0_QS
    assert p.external_work == pytest.approx(work, rel=1e-12) and p.stored_energy == pytest.approx(0.0, abs=1e-18)
    assert p.fracture_energy == pytest.approx(work / CRACK_QS, rel=1e-12) and p.fracture_energy_note is None
    # which is what the breaks released: the energy drop at each breaking increment, at fixed grips
    drops = 0.5 * (2.0 - 1.0) * 0.005**2 * W_QS * L0_QS + 0.5 * (1.0 - 0.0) * 0.007**2 * W_QS * L0_QS
    assert p.fracture_energy * CRACK_QS == pytest.approx(drops, rel=1e-12)
    assert p.fracture_energy_springs == pytest.approx(1e-3 / CRACK_QS) and p.fracture_energy_springs_note is None


def test_the_work_of_fracture_subtracts_the_energy_still_stored():
    c, th = _quasistatic()
    p = material_properties(c, fit_window=(0.0, 0.004), thermo=th, crack_length=CRACK_QS, quasistatic=True,
                            failure_fraction=0.65)
    # first row after the peak below 0.65 * 0.008 = 0.0052: the one at 0.005, with energy still stored
    assert p.failure_strain == pytest.approx(0.005)
    stored = 0.5 * 0.005 * 0.005 * W_QS * L0_QS
    work = (1.6e-5 + 9e-6) * W_QS * L0_QS
    assert p.stored_energy == pytest.approx(stored, rel=1e-12)
    assert p.fracture_energy == pytest.approx((work - stored) / CRACK_QS, rel=1e-12)
    assert p.fracture_energy_springs is None and p.fracture_energy_springs_note.startswith("not determined")


def test_the_grip_work_is_the_trapezoid_without_breaks():
    from imagemech.analysis.properties import grip_work_density

    c, th = _quasistatic()
    trapezoid = grip_work_density(c)
    assert trapezoid[-1] == pytest.approx(material_properties(c, fit_window=(0.0, 0.004)).toughness, rel=1e-12)
    with_breaks = grip_work_density(c, th["breaks"].to_numpy())
    assert np.array_equal(with_breaks[:5], trapezoid[:5])  # the same up to the first break
    assert with_breaks[-1] > trapezoid[-1]  # the chords leave out what the breaks cut off


def test_a_quasistatic_run_that_does_not_fail_says_so():
    c, th = _quasistatic()
    head = StressStrainCurve(c.step[:6], c.strain[:6], c.stress[:6], L0_QS, W_QS, "x")
    p = material_properties(head, fit_window=(0.0, 0.004), thermo=th.iloc[:6], crack_length=CRACK_QS,
                            quasistatic=True)
    assert p.tensile_strength == pytest.approx(0.008)
    assert p.failure_strain is None
    assert p.failure_note.startswith("not determined: the stress did not fall below 0.1 of its peak")
    assert p.fracture_energy is None and "did not fail" in p.fracture_energy_note
    # a dynamic run keeps its old reading: failure at the last row
    assert material_properties(head, fit_window=(0.0, 0.004)).failure_strain == pytest.approx(0.005)


def test_the_table_defines_each_quantity_for_its_loading_mode(tmp_path):
    c, th = _quasistatic()
    qs = material_properties(c, fit_window=(0.0, 0.004), thermo=th, crack_length=CRACK_QS, quasistatic=True)
    dyn = material_properties(c, fit_window=(0.0, 0.004), thermo=th, crack_length=CRACK_QS)
    tq = properties_table(qs, provenance(engine="test")).set_index("quantity")
    td = properties_table(dyn, provenance(engine="test")).set_index("quantity")
    assert (tq["definition"] != "").all() and (td["definition"] != "").all()
    assert "work of fracture" in tq.loc["fracture_energy", "definition"]
    assert "released between the peak and failure" in td.loc["fracture_energy", "definition"]
    assert "before the first break" in tq.loc["youngs_modulus", "definition"]
    # a value that exists keeps no other quantity's reason: the intercept beside a determined fit
    assert tq.loc["fit_intercept", "note"] == ""
    assert pd.isna(tq.loc["poissons_ratio", "value"]) and tq.loc["poissons_ratio", "note"].startswith("not determined")


# --- Poisson's ratio --------------------------------------------------------------------------------

def _gripped(nx: int = 40, ny: int = 10):
    return triangular_lattice(LatticeSpec(nx=nx, ny=ny, clamp_columns=2))


def _green(h: np.ndarray) -> np.ndarray:
    f = np.eye(2) + h
    return 0.5 * (f.T @ f - np.eye(2))


def test_poissons_ratio_of_an_affine_deformation_is_exact():
    """Any affine map, with a rotation and a translation, gives back its strains exactly; what the
    grips do outside the middle half does not enter."""
    from imagemech.analysis.properties import middle_strain

    d = _gripped()
    x0 = d.x[:, :2]
    h = np.array([[2e-3, 4e-4], [4e-4, -0.3 * 2e-3]])  # stretch, contraction, shear
    theta = 0.05  # a rigid rotation on top, and a translation
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    x = x0 @ (rot @ (np.eye(2) + h)).T + np.array([3.0, -1.0])
    m = middle_strain(d, x, 3, 4)
    e = _green(h)  # the Green-Lagrange strain does not see the rotation
    assert m.green_axial == pytest.approx(e[0, 0], rel=1e-9) and m.green_transverse == pytest.approx(e[1, 1], rel=1e-9)
    assert m.poissons_ratio == pytest.approx(-e[1, 1] / e[0, 0], rel=1e-9)
    plain = middle_strain(d, x0 @ (np.eye(2) + h).T, 3, 4)
    assert plain.axial_strain == pytest.approx(2e-3, rel=1e-12)  # the engineering strain of the map
    # uniaxial stress of a triangular lattice: diagonals unstretched, nu = 1/3 exactly at any stretch
    stretch = 0.05
    across = np.sqrt((4.0 - (1.0 + stretch) ** 2) / 3.0)
    lattice = middle_strain(d, x0 * np.array([1.0 + stretch, across]), 3, 4)
    assert lattice.poissons_ratio == pytest.approx(1.0 / 3.0, rel=1e-12)
    # disturbing everything outside the middle half (the grips' end effects) changes nothing
    xd = x0 @ (np.eye(2) + h).T
    centre = 0.5 * (x0[d.types == 3, 0].max() + x0[d.types == 4, 0].min())
    half = 0.25 * (x0[d.types == 4, 0].min() - x0[d.types == 3, 0].max())
    outside = np.abs(x0[:, 0] - centre) > half
    xd[outside] += np.random.default_rng(0).normal(0, 1e-2, size=(int(outside.sum()), 2))
    m2 = middle_strain(d, xd, 4, 3)  # the clamp types in either order
    assert m2.poissons_ratio == pytest.approx(plain.poissons_ratio, rel=1e-12)
    assert 0 < m2.particles < 0.6 * d.natoms


def test_poissons_ratio_errors():
    from imagemech.analysis.properties import middle_strain

    d = _gripped()
    with pytest.raises(ValueError, match="not stretched"):
        middle_strain(d, d.x[:, :2].copy(), 3, 4)
    with pytest.raises(ValueError, match="need particles"):
        middle_strain(d, d.x[:, :2], 3, 9)
    with pytest.raises(ValueError, match="middle must be in"):
        middle_strain(d, d.x[:, :2], 3, 4, middle=0.0)


# --- a composite's bounds and the broken springs' energy ------------------------------------------

def test_modulus_bounds_and_their_check():
    from imagemech.analysis.properties import bounds_check, modulus_bounds

    upper, lower = modulus_bounds(6e-4, 1e-5)
    assert upper == pytest.approx(2 * 6e-4 / np.sqrt(3)) and lower == pytest.approx(2 * 1e-5 / np.sqrt(3))
    inside = bounds_check(3e-4, upper, lower)
    assert inside["passed"] and inside["name"] == "modulus_bounds" and "note" not in inside
    above, below = bounds_check(1.01 * upper, upper, lower), bounds_check(0.99 * lower, upper, lower)
    assert not above["passed"] and "above the affine bound" in above["note"]
    assert not below["passed"] and "below the softest phase" in below["note"]
    missing = bounds_check(None, upper, lower, note="not determined: too few rows")
    assert missing["passed"] is False and missing["note"] == "Young's modulus not determined: too few rows"


def test_broken_spring_energy():
    from imagemech.analysis.properties import broken_spring_energy

    d = _gripped(10, 4)
    springs = {1: Spring("leb", 2.0, 1.0, 1.1), 2: Spring("leb", 1.0, 1.0, 1.5), 3: Spring("lecs", 4.0, epsc=0.05)}
    broken = np.zeros(d.nbonds, bool)
    broken[:7] = True
    expect = 0.0
    for t, r in zip(d.bond_types[:7], d.bond_lengths()[:7]):
        s = springs[int(t)]
        expect += 0.5 * s.k * (s.cutoff(r) - s.rest_length(r)) ** 2
    assert broken_spring_energy(d, springs, broken) == pytest.approx(expect, rel=1e-12) and expect > 0
    assert broken_spring_energy(d, springs, np.zeros(d.nbonds, bool)) == 0.0
    with pytest.raises(ValueError, match="shape"):
        broken_spring_energy(d, springs, broken[:-1])
