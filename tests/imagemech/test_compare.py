"""Comparison metrics: 1 (agreements) or 0 (differences) on identical inputs, and monotone in the
size of a perturbation.  Each comparison also returns a figure, saved under its paper name."""

from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imagemech.analysis.compare import (FIGURE_NAMES, compare_energies, compare_fields, compare_fracture,
                                        compare_stress_strain, save_figure)
from imagemech.analysis.fields import grid_field
from imagemech.analysis.fracture import fracture_metrics, hausdorff, jaccard, spring_keys
from imagemech.analysis.properties import StressStrainCurve
from imagemech.io import read_data

matplotlib.use("Agg")

SIZES = (0.0, 1e-6, 1e-3, 1e-1)


def _thermo(eps: float = 0.0) -> pd.DataFrame:
    step = np.arange(0, 2001, 50)
    t = step * 0.05
    pe = 0.01 * np.sin(t / 20.0) ** 2 - 0.002
    ke = 0.005 * (1 - np.cos(t / 15.0))
    broken = np.where(step >= 1200, (step - 1150) // 50, 0)
    return pd.DataFrame({"step": step, "pe": pe * (1 + eps * np.cos(t)), "ke": ke * (1 + eps * np.sin(t)),
                         "broken": broken})


def test_energy_comparison(tmp_path):
    base = _thermo()
    res, fig = compare_energies(base, base)
    assert res.max_rel_pe == 0 and res.max_rel_ke == 0 and res.agreement == 1.0
    assert res.first_break_step == 1200 and res.n_steps == len(base)
    path = save_figure(fig, tmp_path, "energies")
    assert path.name == "fig4b_energies.png" and path.stat().st_size > 0
    prev = None
    for eps in SIZES[1:]:
        r, fig = compare_energies(_thermo(eps), base)
        matplotlib.pyplot.close(fig)
        assert 0 < r.max_rel_pe <= 2 * eps and r.agreement < 1
        if prev is not None:
            assert r.max_rel_pe > prev.max_rel_pe and r.agreement < prev.agreement
        prev = r
    # before-break numbers only look at steps before 1200
    late = base.copy()
    late.loc[late["step"] >= 1200, "pe"] += 1.0
    r, _ = compare_energies(late, base)
    assert r.max_rel_pe_before_break == 0 and r.max_rel_pe > 1
    with pytest.raises(ValueError, match="share no steps"):
        compare_energies(base.assign(step=base["step"] + 1), base)


def _field(eps: float = 0.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 10, size=(400, 2))
    vals = np.column_stack([np.sin(pos[:, 0]), np.cos(pos[:, 1]), pos[:, 0] * 0.1])
    vals = vals * (1 + eps * rng.standard_normal(vals.shape))
    return grid_field(pos, vals, ("a", "b", "c"), (5, 4), extent=(0, 10, 0, 10), local_volume="bin area")


def test_field_comparison(tmp_path):
    base = _field()
    res, fig = compare_fields(base, base)
    assert res.rel_l2 == (0.0, 0.0, 0.0) and res.max_rel == (0.0, 0.0, 0.0) and res.agreement == 1.0
    assert save_figure(fig, tmp_path, "fields", suffix="stress").name == "fig6_stress_strain_fields_stress.png"
    prev = None
    for eps in SIZES[1:]:
        r, fig = compare_fields(_field(eps), base)
        matplotlib.pyplot.close(fig)
        assert all(v > 0 for v in r.rel_l2) and r.agreement < 1
        if prev is not None:
            assert all(a > b for a, b in zip(r.rel_l2, prev.rel_l2))
            assert all(a > b for a, b in zip(r.max_rel, prev.max_rel))
        prev = r
    other = grid_field(np.zeros((1, 2)), np.zeros((1, 3)), ("a", "b", "c"), (3, 3), extent=(0, 10, 0, 10))
    with pytest.raises(ValueError, match="share grid"):
        compare_fields(base, other)


@pytest.fixture(scope="module")
def data(notched_data):
    return read_data(notched_data)


def _crack(data, x0: float) -> np.ndarray:
    """Springs crossing the vertical line x = x0 (a straight crack), as a broken mask."""
    bi = data.bond_indices()
    xa, xb = data.x[bi[:, 0], 0], data.x[bi[:, 1], 0]
    return (np.minimum(xa, xb) < x0) & (np.maximum(xa, xb) > x0)


def test_fracture_comparison(tmp_path, data):
    a = _crack(data, 4.25)
    res, fig = compare_fracture(data, a, a)
    assert res.jaccard == 1.0 and res.hausdorff == 0.0 and res.broken_fraction_ratio == 1.0
    assert res.n_broken_a == res.n_broken_b == a.sum() > 10
    assert save_figure(fig, tmp_path, "fracture").name == "fig5_fracture_patterns.png"
    # the same crack moved further and further away: Jaccard falls to 0, Hausdorff grows
    prev = res
    for shift in (1.0, 3.0, 6.0):
        r = fracture_metrics(data, _crack(data, 4.25 + shift), a)
        assert r.jaccard < prev.jaccard or r.jaccard == 0.0
        assert r.hausdorff > prev.hausdorff
        assert r.hausdorff == pytest.approx(shift, abs=0.51)  # midpoints sit on a 0.5 grid in x
        prev = r
    # a partial crack: fewer broken springs, lower ratio
    half = a & (data.x[data.bond_indices()[:, 0], 1] < 6)
    r = fracture_metrics(data, half, a)
    assert 0 < r.broken_fraction_ratio < 1 and r.jaccard == pytest.approx(half.sum() / a.sum())
    none = np.zeros_like(a)
    assert fracture_metrics(data, none, none).jaccard == 1.0
    assert fracture_metrics(data, none, none).hausdorff == 0.0
    assert fracture_metrics(data, none, a).hausdorff == float("inf")


@settings(max_examples=50, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=60), st.lists(st.booleans(), min_size=1, max_size=60))
def test_jaccard_properties(xs, ys):
    n = min(len(xs), len(ys))
    a, b = np.array(xs[:n]), np.array(ys[:n])
    j = jaccard(a, b)
    assert 0.0 <= j <= 1.0 and j == jaccard(b, a)
    assert (j == 1.0) == (np.array_equal(a, b) or not (a | b).any())


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=1, max_value=30), st.floats(min_value=0.0, max_value=10.0))
def test_hausdorff_of_a_translated_set(n, dx):
    rng = np.random.default_rng(n)
    p = rng.uniform(0, 1, size=(n, 2))
    assert hausdorff(p, p) == 0.0
    # every point moved by dx along x: the distance is at most dx (exactly dx for one point)
    h = hausdorff(p, p + [dx, 0.0])
    assert h <= dx + 1e-12 and (n > 1 or h == pytest.approx(dx))


def test_spring_keys_ignore_order_and_renumbering():
    assert spring_keys(np.array([[3, 7]]))[0] == spring_keys(np.array([[7, 3]]))[0]
    k = spring_keys(np.array([[1, 2], [2, 3], [1, 3]]))
    assert len(set(k.tolist())) == 3


def _curve(scale: float = 1.0, noise: float = 0.0) -> StressStrainCurve:
    e = np.linspace(0, 0.05, 101)
    s = np.where(e < 0.03, 1.1547 * e, np.maximum(0.0346 - 3.0 * (e - 0.03), 0.0)) * scale
    s = s + noise * np.sin(e * 400)
    return StressStrainCurve(np.arange(e.size) * 100, e, s, 28.5, 13.86, "x")


def test_stress_strain_comparison(tmp_path):
    res, fig = compare_stress_strain(_curve(), _curve(), fit_window=(0.002, 0.02))
    assert res.rel_l2_stress == 0.0 and res.agreement == 1.0
    assert res.rel_diff("youngs_modulus") == 0.0 and res.rel_diff("tensile_strength") == 0.0
    assert save_figure(fig, tmp_path, "stress_strain").name == FIGURE_NAMES["stress_strain"] + ".png"
    prev = res
    for scale in (1.001, 1.01, 1.1):
        r, fig = compare_stress_strain(_curve(scale), _curve(), fit_window=(0.002, 0.02))
        matplotlib.pyplot.close(fig)
        assert r.rel_l2_stress > prev.rel_l2_stress
        assert r.rel_diff("youngs_modulus") == pytest.approx(scale - 1, rel=1e-9)
        prev = r


def test_a_modulus_not_determined_has_no_relative_difference(tmp_path):
    falling = StressStrainCurve(np.arange(101) * 100, np.linspace(0, 0.05, 101), np.linspace(1.0, 0.5, 101),
                                28.5, 13.86, "x")
    res, fig = compare_stress_strain(falling, _curve(), fit_window=(0.002, 0.02))
    assert res.properties_a.youngs_modulus is None and res.properties_b.youngs_modulus is not None
    assert np.isnan(res.rel_diff("youngs_modulus")) and np.isfinite(res.rel_diff("tensile_strength"))
    assert "CuLSM (E not determined)" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    matplotlib.pyplot.close(fig)
