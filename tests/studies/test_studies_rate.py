"""The rate study at test size: the specimen (discs, notch, grips), the modulus fit and the
convergence table on synthetic curves, one small specimen run quasi-statically and at two
rates (the slower one closer to the quasi-static curve), and the Griffith and rate rules in a
dry run of config/studies.yaml."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from imagemech.pipeline.config import ConfigError
from imagemech.studies import griffith, rate
from imagemech.studies.config import rate_protocols, validate
from imagemech.studies.engine import OK

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


def test_disc_centres_do_not_overlap_and_reach_the_fraction():
    c = rate.disc_centres(40.0, 40.0, 3.0, 0.2, seed=1)
    d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
    assert np.all(d[np.triu_indices(len(c), 1)] >= 7.0 - 1e-12)
    assert len(c) * np.pi * 9.0 >= 0.2 * 1600.0 and np.all((c[:, 1] >= 6.0) & (c[:, 1] <= 34.0))
    np.testing.assert_array_equal(c, rate.disc_centres(40.0, 40.0, 3.0, 0.2, seed=1))


def test_specimen_phases_notch_and_grips():
    st = rate.RateSettings(nx=20, inclusion_radius=2.0)
    plate = rate.specimen(st)
    t = plate.data.types
    assert set(np.unique(t)) == {1, 2, 3, 4} and (t == 2).sum() > 0
    assert np.all(t[plate.row == 0] == 3) and np.all(t[plate.row == plate.spec.ny - 1] == 4)
    spec = plate.spec
    assert spec.edge and len(plate.removed) == int(round(2 * st.notch * spec.width))
    a, b = plate.xy[plate.removed[:, 0]], plate.xy[plate.removed[:, 1]]
    assert griffith.crossing(a, b, spec.crack_y).all() and np.all(0.5 * (a[:, 0] + b[:, 0]) < spec.crack_length)
    # spring types: matrix 1, interface 2, inclusion 3 (a grip counts as matrix)
    assert set(np.unique(plate.data.bond_types)) == {1, 2, 3}
    # FTOL from the smallest breaking force K (RC - R0): the discs' springs, 0.1 x 0.05
    assert sorted(st.spring_types()) == [1, 2, 3] and st.ftol == pytest.approx(1e-5 * 0.1 * 0.05)


def _synthetic(name: str, rate_: float | None, modulus: float, peak: float, eps_p: float) -> tuple[dict, pd.DataFrame]:
    e = np.linspace(0.0, 1.2 * eps_p, 200)
    s = np.where(e <= eps_p, modulus * e, 0.0)
    s[np.argmin(np.abs(e - eps_p))] = peak
    cv = pd.DataFrame({"protocol": name, "strain": e, "stress": s})
    return {"protocol": name, "rate": rate_, "status": OK, "peak_stress": peak, "peak_strain": eps_p}, cv


def test_table_and_convergence_on_synthetic_curves():
    parts = [_synthetic("quasistatic", None, 0.5, 0.004, 0.008), _synthetic("rate1e-04", 1e-4, 0.45, 0.0048, 0.009),
             _synthetic("rate1e-05", 1e-5, 0.495, 0.00408, 0.008), _synthetic("rate1e-06", 1e-6, 0.4995, 0.004008, 0.008)]
    rows, curves = [p[0] for p in parts], pd.concat([p[1] for p in parts], ignore_index=True)
    tab = rate.rate_table(rows, curves, rate.RateSettings())
    assert list(tab["protocol"]) == ["quasistatic", "rate1e-04", "rate1e-05", "rate1e-06"]
    np.testing.assert_allclose(tab["modulus_over_qs"], [1.0, 0.9, 0.99, 0.999], rtol=1e-9)
    np.testing.assert_allclose(tab["peak_over_qs"], [1.0, 1.2, 1.02, 1.002], rtol=1e-9)
    conv = rate.convergence(tab)
    assert conv["modulus_error_falls"] and conv["peak_error_falls"]
    assert conv["peak_error_order"] == pytest.approx(1.0, abs=1e-9)
    chk = rate.checks(tab, tolerance=0.01)
    assert list(chk["passed"]) == [True, True, True, True]
    qs = curves[curves["protocol"] == "quasistatic"]
    assert rate.modulus(qs, 0.0008, 0.004) == pytest.approx(0.5, rel=1e-12)
    assert np.isnan(rate.modulus(qs, 0.0, 1e-9))   # fewer than 3 rows in the window


def test_protocol_names_round_trip():
    cfg = validate({"run": ["rate"]}, {})
    names = rate_protocols(cfg)
    assert names == ["quasistatic", "rate1e-04", "rate1e-05", "rate1e-06"]
    assert [rate.parse_protocol(n) for n in names] == [None, 1e-4, 1e-5, 1e-6]
    with pytest.raises(ConfigError, match=r"^studies\.rate\.fit_window: needs lo < hi"):
        validate({"rate": {"fit_window": [0.5, 0.1]}}, {})
    with pytest.raises(ConfigError, match=r"^studies\.rate\.springs: every phase pair needs a spring"):
        validate({"rate": {"springs": {"1-1": {"k": 1.0, "eps_c": 0.01}}}}, {})


def test_slower_loading_is_closer_to_the_quasi_static_curve(tmp_path, caps):
    """A 20-particle-wide notched composite (480 particles), quasi-statically and at strain rates
    1e-4 and 1e-5. Measured: modulus 0.908 and 1.0013 of the quasi-static one, peak 1.024 and
    1.006 (5 and 44 wave transits to the peak). Claims: both differences smaller at the slower
    rate, and at 1e-5 the modulus within 1% and the peak within 3% (the wave of the grip's
    velocity step, inertia and damping drag all scale with the rate; the quasi-static peak itself
    is resolved to one increment, 1e-5 in strain, 0.15% of its peak strain)."""
    st = rate.RateSettings(nx=20, inclusion_radius=2.0, rates=(1e-4, 1e-5), final_strain=0.012, increments=1200)
    runs = [rate.run_protocol(st, p, tmp_path / p, caps=caps) for p in ("quasistatic", "rate1e-04", "rate1e-05")]
    for row, cv in runs:
        assert row["status"] == OK and len(cv) > 10, row["message"]
    assert runs[0][0]["converged"]
    tab = rate.rate_table([r for r, _ in runs], pd.concat([c for _, c in runs], ignore_index=True), st)
    fast, slow = tab.iloc[1], tab.iloc[2]
    assert slow["modulus_error"] < fast["modulus_error"] and slow["peak_error"] < fast["peak_error"]
    assert slow["modulus_error"] <= 0.01 and slow["peak_error"] <= 0.03, tab.to_string()
    rate.figure(pd.concat([c for _, c in runs], ignore_index=True), tab, tmp_path / "rate.png")
    assert (tmp_path / "rate.png").stat().st_size > 10_000


def test_dry_run_of_the_griffith_and_rate_rules(tmp_path):
    exe = str(SNAKEMAKE) if SNAKEMAKE.exists() else "snakemake"
    res = subprocess.run([exe, "-s", str(REPO / "Snakefile"), "study_griffith", "study_rate", "-n", "--configfile",
                          str(REPO / "config" / "studies.yaml")], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stdout[-3000:]
    counts = dict(re.findall(r"^(study_\w+)\s+(\d+)$", res.stdout, re.MULTILINE))
    assert counts == {"study_griffith_plate": "9", "study_griffith_sizes": "1", "study_griffith_table": "1",
                      "study_rate_run": "5", "study_rate_table": "1", "study_griffith": "1",
                      "study_rate": "1"}, res.stdout[-2000:]


TOY = """
results: results/toy
engine: {{backend: cpu, max_threads: 2, binary: {binary}}}
images:
  uniform: {{kind: uniform, width: 200, height: 100, levels: [1], blur: 0, noise: 0}}
scenes:
  small:
    image: {{generated: uniform}}
    segment: {{method: labels, n_phases: 1}}
    lattice: {{kind: triangular, spacing: 10}}
    springs: [{{phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}}]
    loading: {{axis: x, strain_rate: 1.0e-5, final_strain: 0.03}}
studies:
  run: [griffith, rate]
  griffith: {{nx: 16, cracks: [0.2, 0.4], policies: [one], size_series: [12, 16]}}
  rate: {{nx: 20, inclusion_radius: 2.0, rates: [1.0e-4, 1.0e-5], increments: 1200, tolerance: 0.03}}
report: {{title: toy griffith and rate}}
"""


def test_griffith_and_rate_run_through_the_workflow(tmp_path, culsm_copy):
    """Both studies at toy size through Snakemake to the studies report: their sections, their
    claims among the report's checks (the Griffith K_IC claim fails by design: the lattice's
    first-break toughness is ~1.8 sqrt(E G), docs/studies.md), logs and benchmarks per rule."""
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(TOY.format(binary=culsm_copy))
    exe = str(SNAKEMAKE) if SNAKEMAKE.exists() else "snakemake"
    res = subprocess.run([exe, "-s", str(REPO / "Snakefile"), "studies", "--cores", "2", "--configfile", str(cfg)],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600,
                         check=False)
    assert res.returncode == 0, res.stdout[-6000:]
    out = tmp_path / "results" / "toy"
    page = (out / "report.html").read_text()
    assert "Griffith: centre-cracked plates" in page and "Rate independence" in page
    summary = json.loads((out / "studies_summary.json").read_text())
    checks = {c["name"]: c["passed"] for c in summary["checks"]}
    assert sum("engine peak / linear first break" in n for n in checks) == 2
    assert all(v for n, v in checks.items() if "engine peak / linear first break" in n or n.startswith(("modulus", "peak")))
    assert checks["fitted K_IC / sqrt(E G) (tada)"] is False
    for f in ("griffith/table.csv", "griffith/fits.csv", "griffith/sizes.csv", "griffith/griffith.png", "rate/table.csv",
              "rate/curves.csv", "rate/rate.png"):
        assert (out / f).is_file(), f
    for rule in ("griffith_0.2-one", "griffith_table", "rate_quasistatic", "rate_rate1e-05", "rate_table"):
        assert (tmp_path / "logs" / "studies" / f"{rule}.log").is_file()
        assert (tmp_path / "benchmarks" / "studies" / f"{rule}.tsv").is_file()
