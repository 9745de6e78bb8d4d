"""Small versions of the stability studies check their claims: the measured blow-up dt is
2/omega_max of the assembled stiffness matrix (the issue asks for 10%; the detection resolves it
to ~1e-4, see imagemech.studies.stability), the engine's estimate is a stable dt below it, and
long NVE runs have a bounded, second-order energy error."""

from __future__ import annotations

import pytest

from imagemech.studies import stability
from imagemech.studies.engine import OK, UNSUPPORTED

ISSUE_TOLERANCE = 0.1   # |measured / (2/omega_max) - 1| <= 10%, the issue's acceptance claim
# The bracket must contain 2/omega_max up to the detection's own resolution: (ln(growth n_dof) /
# (4 steps))^2 / 2 ~ 1e-6 above, 1 / (2 growth n_dof) ~ 1e-7 below (module docstring); 1e-5 covers both.
DETECTION = 1e-5

SCENES = [
    stability.StabilityScene("homogeneous", nx=14, ny=8),
    stability.StabilityScene("light", nx=14, ny=8, inclusion_radius=2.0, masses={2: 0.01},
                             stiffness={(1, 1): 1.0, (1, 2): 1.0, (2, 2): 1.0}),
    stability.StabilityScene("contrast", nx=14, ny=8, inclusion_radius=2.5,
                             stiffness={(1, 1): 1.0, (1, 2): 1e-2, (2, 2): 1e-4}),
]


@pytest.mark.parametrize("scene", SCENES, ids=lambda s: s.name)
def test_measured_threshold_is_two_over_omega_max(tmp_path, caps, scene):
    doc = stability.threshold_study(scene, tmp_path, caps=caps, steps=4000, growth=1e4, rtol=1e-4)
    assert abs(doc["measured_over_eigsh"] - 1.0) <= ISSUE_TOLERANCE
    lo, hi = doc["bracket"]
    assert lo * (1 - DETECTION) <= doc["dt_eigsh"] <= hi * (1 + DETECTION), doc
    # the engine's warning: a bound (stable, below the truth), and the numpy Gershgorin bound
    assert doc["engine_stable"] and doc["dt_engine"] < doc["dt_measured"]
    assert doc["dt_engine"] == pytest.approx(doc["dt_gershgorin_numpy"], rel=5e-6)
    assert doc["nonfinite"] == 0


@pytest.fixture(scope="module")
def drift_runs(tmp_path_factory, caps):
    s = stability.StabilityScene("drift", nx=10, ny=6, velocity=1e-3)
    tmp = tmp_path_factory.mktemp("drift")
    return {f: stability.nve_run(s, f, tmp / f"f{f}", caps=caps, precision="float64", steps=100_000, every=100)
            for f in (0.08, 0.04)}


def test_nve_energy_error_is_second_order(drift_runs):
    """Halving dt divides the energy error by 4 (within 10%: the order of the mean offset of the
    Verlet energy, 2 log2(ratio) = order; measured 4.00-4.02). A first-order error (e.g. KE from
    half-step velocities) would give 2."""
    coarse, fine = (drift_runs[f]["thermo"]["etotal"].to_numpy() for f in (0.08, 0.04))
    ratio = (abs(coarse - coarse[0]).mean()) / (abs(fine - fine[0]).mean())
    assert 4.0 * 0.9 <= ratio <= 4.0 * 1.1, ratio


def test_nve_energy_error_does_not_grow(drift_runs):
    """A symplectic integrator's energy error stays bounded: the largest error over the last tenth
    of 1e5 steps is within 25% of that over the first tenth (measured 0.96-1.04; statistical
    variation of the maximum of a quasi-periodic signal over equal windows)."""
    for doc in drift_runs.values():
        assert doc["status"] == OK and doc["nonfinite"] == 0
        assert doc["late_max"] <= 1.25 * doc["early_max"], doc


def test_mixed_precision_is_run_or_recorded(tmp_path, caps):
    s = stability.StabilityScene("drift", nx=8, ny=5, velocity=1e-3)
    doc = stability.nve_run(s, 0.04, tmp_path, caps=caps, precision="mixed", steps=2000, every=100)
    assert doc["status"] == (OK if caps.precisions["mixed"] else UNSUPPORTED)
    assert ("thermo" in doc) == caps.precisions["mixed"]
