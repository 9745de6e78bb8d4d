"""A small accuracy sweep checks its own claims: every requested configuration is in the table
(run, or recorded as unsupported / no GPU here), repeats are bitwise identical, and the position
and energy errors fall with dt at the integrator's order."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from imagemech.analysis.properties import gauge_length
from imagemech.io.datafile import write_data
from imagemech.scene import Clamp, Scene, Spring
from imagemech.studies import accuracy, lattices
from imagemech.studies.engine import NO_GPU, OK, REFUSED, UNSTABLE, UNSUPPORTED

# Velocity Verlet is second order; the claim is a log-log slope within 10% of 2. The fit
# uses dt <= 0.5 x 2/omega_max, where the leading error term dominates (measured here: 2.00-2.02).
ORDER_TOLERANCE = 0.1


@pytest.fixture(scope="module")
def sweep(tmp_path_factory, caps):
    tmp = tmp_path_factory.mktemp("accuracy")
    h = math.sqrt(3.0) / 2.0
    spec = lattices.LatticeSpec(nx=30, ny=12, clamp_columns=1, cut=lattices.vertical_cut(14.75, 3 * h))
    data = lattices.build(spec)
    path = write_data(tmp / "notched.data", data)
    scene = Scene(data_file=path, springs={1: Spring("leb", 1.0, 1.0, 1.02)}, dt=1.0, steps=80,
                  clamps=(Clamp(spec.left_type, (-0.005, 0.0, None)), Clamp(spec.right_type, (0.005, 0.0, None))),
                  thermo_every=1)
    analysis = {"name": "notched", "lower": spec.left_type, "upper": spec.right_type, "axis": "x",
                "gauge_length": gauge_length(data.x, data.types, spec.left_type, spec.right_type, 0),
                "width": float(np.ptp(data.x[:, 1])) + h, "k11": 1.0, "fit_window": None}
    settings = accuracy.Settings(thermo_time=2.0, dt_fractions=(2.0, 0.4, 0.2, 0.1, 0.05), refinement=8,
                                 precisions=("float64", "mixed"), backends=("cpu", "cuda"), threads=(1,),
                                 cadences={"none": None, "dumps": 20.0}, repeats=2)
    df, meta = accuracy.accuracy_scene(scene, analysis, settings, tmp / "work", caps=caps)
    return df, meta, settings


def test_every_configuration_has_a_row_with_an_honest_status(sweep, caps):
    df, meta, st = sweep
    ns = accuracy.steps_per_interval(st.dt_fractions, meta["dt_engine_estimate"], st.thermo_time)
    expected = {(n, p, b, t, c) for n, p, b, t, c in itertools.product(ns, st.precisions, st.backends, st.threads,
                                                                       st.cadences)}
    got = list(zip(df["n"], df["precision"], df["backend"], df["threads"], df["cadence"]))
    assert sorted(got) == sorted(expected)
    for _, r in df.iterrows():
        why = caps.unavailable(r["backend"], r["precision"])
        assert r["status"] == why if why else r["status"] in (OK, UNSTABLE, REFUSED)
        if r["status"] in (UNSUPPORTED, NO_GPU):
            assert not np.isfinite(r.get("wall_s", np.nan)) and not np.isfinite(r.get("position", np.nan))
    ran = df[df["status"] == OK]
    assert ran["deterministic"].all()  # repeat 2 wrote the same final state as repeat 1


def test_the_reference_is_the_finest_dt_over_eight(sweep):
    df, meta, st = sweep
    assert meta["reference_dt"] == pytest.approx(df["dt"].min() / st.refinement, rel=1e-12)
    assert meta["dt_engine_estimate"] < meta["dt_critical_eigsh"]
    assert 0 < meta["t_position"] < meta["first_break_reference"]


@pytest.mark.parametrize("metric", ["position", "energy"])
def test_errors_fall_at_second_order(sweep, metric):
    df, _, st = sweep
    fit = accuracy.order_of_accuracy(accuracy.base_rows(df, st), metric, st.asymptotic_limit)
    assert fit.points >= 3
    assert abs(fit.slope - 2.0) <= 2.0 * ORDER_TOLERANCE, fit


def test_cadence_changes_time_not_results(sweep):
    df, _, _ = sweep
    ran = df[(df["status"] == OK) & (df["precision"] == "float64")]
    for n, g in ran.groupby("n"):
        assert g["position"].nunique() == 1 and g["broken_final"].nunique() == 1, n


def test_above_the_limit_is_recorded_not_hidden(sweep):
    df, _, _ = sweep
    above = df[(df["dt_over_critical"] > 1.0) & (df["backend"] == "cpu") & (df["precision"] == "float64")]
    assert len(above) == 2  # both cadences
    # the engine refuses a DT above its sharp limit before the first step (it used to run some to
    # the end with exit 0 and a shattered lattice); the row says so and carries no numbers
    for _, r in above.iterrows():
        assert r["status"] == REFUSED, r["message"]
        assert "refused before the first step" in r["message"] and not np.isfinite(r.get("position", np.nan))


def _paired_rows(mixed_wall: float, mixed_position: float) -> pd.DataFrame:
    rows = []
    for frac, err in ((0.1, 1e-4), (0.5, 5e-3)):
        for prec, wall, pos in (("float64", 1.0, err), ("mixed", mixed_wall, err if frac > 0.1 else mixed_position)):
            rows.append({"scene": "s", "dt": frac * 10, "dt_over_estimate": frac, "backend": "cpu", "threads": 1,
                         "cadence": "none", "precision": prec, "status": OK, "wall_s": wall,
                         "position": pos, "energy": 0.0})
    return pd.DataFrame(rows)


def test_precision_recommendation_compares_mixed_with_float64_up_to_the_chosen_dt():
    targets = {"position": 1e-3, "energy": 1e-3}
    # The 0.5 row misses the targets in both precisions: it must not count against mixed.
    fast = accuracy.precision_recommendation(_paired_rows(0.5, 1e-4), 0.1, targets)
    assert fast["value"] == "mixed" and "meets the targets up to the recommended dt" in fast["reason"]
    assert "at most 0" in fast["reason"]
    assert accuracy.precision_recommendation(_paired_rows(2.0, 1e-4), 0.1, targets)["value"] == "float64"
    off = accuracy.precision_recommendation(_paired_rows(0.5, 2e-3), 0.1, targets)
    assert off["value"] == "float64" and "misses" in off["reason"] and "0.0019" in off["reason"]
