"""The hard cases at CI size: each runs correctly (CuLSM against LAMMPS, to round-off, plus the
case's own physics check) or stops with the instability message, and nothing non-finite is ever
written. One case is a known engine defect (docs/studies.md, "Findings")."""

from __future__ import annotations

import pytest

from imagemech.studies import hardcases

KNOWN_ENGINE_DEFECT = {
    "through_crack_dt_1.2": "engine finding: at 1.05-1.2 x 2/omega_max the blow-up is arrested by the springs it "
                            "breaks, no particle outruns the cutoff, and the run ends with exit 0 (only the "
                            "pre-run DT warning); see docs/studies.md",
}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=KNOWN_ENGINE_DEFECT[n])) if n in KNOWN_ENGINE_DEFECT
    else n for n in hardcases.CASES])
def test_hard_case(tmp_path, caps, name):
    case = hardcases.build_case(name, tmp_path, ci=True)
    doc = hardcases.run_case(case, tmp_path, caps=caps)
    assert doc["nonfinite_count"] == 0, doc["nonfinite"]
    assert doc["passed"], doc["verdict"] + f": {doc.get('agreement')} {doc.get('check')} {doc['message']}"
    if case.expect == "agree":
        a = doc["agreement"]
        assert a["counts_equal"] and a["broken_sets_equal"]
        assert a["positions"] <= max(hardcases.AGREEMENT_TOL, a["positions_twin"])


def test_every_case_is_in_the_schema():
    import yaml

    from imagemech.studies.config import SCHEMA

    schema = yaml.safe_load(SCHEMA.read_text())
    cases = schema["properties"]["hardcases"]["properties"]["cases"]
    assert cases["items"]["enum"] == list(hardcases.CASES) == cases["default"]
    assert set(hardcases.CI_SIZES) == set(hardcases.CASES)
