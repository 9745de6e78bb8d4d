"""The hard cases at CI size: each runs correctly (CuLSM against LAMMPS, to round-off, plus the
case's own physics check) or stops with exit 3, and nothing non-finite is ever written. The cases
with a DT beyond 2/omega_max are refused before the first step by the engine's sharp stability
check (docs/studies.md, "Findings": through_crack_dt_1.2 used to end with exit 0 and a shattered
lattice)."""

from __future__ import annotations

import pytest

from imagemech.studies import hardcases
from imagemech.studies.engine import REFUSED


@pytest.mark.parametrize("name", list(hardcases.CASES))
def test_hard_case(tmp_path, caps, name):
    case = hardcases.build_case(name, tmp_path, ci=True)
    doc = hardcases.run_case(case, tmp_path, caps=caps)
    assert doc["nonfinite_count"] == 0, doc["nonfinite"]
    assert doc["passed"], doc["verdict"] + f": {doc.get('agreement')} {doc.get('check')} {doc['message']}"
    if case.expect == "agree":
        a = doc["agreement"]
        assert a["counts_equal"] and a["broken_sets_equal"]
        assert a["positions"] <= max(hardcases.AGREEMENT_TOL, a["positions_twin"])


def test_through_crack_at_1_2_is_refused_naming_dt_and_the_sharp_limit(tmp_path, caps):
    """The former engine finding: 1.2 x 2/omega_max (eigsh) is refused, and the sharp limit the
    engine names is that 2/omega_max (to its six printed digits)."""
    case = hardcases.build_case("through_crack_dt_1.2", tmp_path, ci=True)
    doc = hardcases.run_case(case, tmp_path, caps=caps)
    assert doc["expect"] == "unstable" and doc["status"] == REFUSED, doc["message"]
    msg = doc["message"]
    assert f"DT {case.scene.dt:g} exceeds the stability limit of velocity Verlet, 2/omega_max " in msg, msg
    assert "Gershgorin bound 2/omega_max = " in msg and "the run is unstable; refused before the first step" in msg
    dt_critical = case.scene.dt / case.info["dt_over_critical"]
    lo, hi = doc["sharp_limit"]["dt_lo"], doc["sharp_limit"]["dt_hi"]
    assert lo * (1 - 1e-5) <= dt_critical <= hi * (1 + 1e-5), (lo, hi, dt_critical)
    assert doc["written"] == []


def test_every_case_is_in_the_schema():
    import yaml

    from imagemech.studies.config import SCHEMA

    schema = yaml.safe_load(SCHEMA.read_text())
    cases = schema["properties"]["hardcases"]["properties"]["cases"]
    assert cases["items"]["enum"] == list(hardcases.CASES) == cases["default"]
    assert set(hardcases.CI_SIZES) == set(hardcases.CASES)
