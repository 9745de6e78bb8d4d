"""The one-call validation (imagemech.validate): both engines, CSV tables with units and
provenance, and figures named after the paper's figures."""

from __future__ import annotations

import hashlib

import pandas as pd
import pytest
import yaml
from scenes import pull_scene

from imagemech.validate import ValidationSpec, main, run_validation, spec_from_mapping

TOL = 1e-9  # the engine agreement of test_culsm_vs_lammps.py


@pytest.fixture(scope="module")
def report(notched_data, culsm_bin, tmp_path_factory):
    # slow, damped pull (strain rate 1.4e-4 per time unit, ~1/25 of the wave transit rate):
    # a linear elastic part before the notch tip and the interfaces let go
    scene = pull_scene(notched_data, speed=0.002, steps=6000, every=200, damping=0.05)
    return run_validation(scene, ValidationSpec(left=3, right=4, fit_window=(0.002, 0.008)),
                          tmp_path_factory.mktemp("validation"))


def test_outputs_are_named_after_the_paper_figures(report):
    names = {p.name for p in report.files.values()}
    assert {"fig4b_energies.png", "fig5_fracture_patterns.png", "fig6_stress_strain_fields_stress.png",
            "fig6_stress_strain_fields_strain.png", "stress_strain_curves.png", "energies.csv", "metrics.csv",
            "properties.csv"} <= names
    for p in report.files.values():
        assert p.is_file() and p.stat().st_size > 0 and p.parent == report.outdir


def test_tables_carry_units_and_provenance(report, notched_data):
    sha = hashlib.sha256(notched_data.read_bytes()).hexdigest()
    for name in ("energies.csv", "metrics.csv", "properties.csv"):
        t = pd.read_csv(report.outdir / name)
        assert "unit" in t.columns and t["unit"].notna().all(), name
        for col in ("culsm", "lammps", "imagemech", "numpy", "python", "machine", "data_sha256", "seed"):
            assert col in t.columns, (name, col)
        assert (t["data_sha256"] == sha).all()
        assert t["culsm"].str.startswith("culsm ").all() and t["lammps"].str.contains("Jul 2025").all()
    e = pd.read_csv(report.outdir / "energies.csv")
    assert set(e["engine"]) == {"CuLSM", "LAMMPS"} and set(e["quantity"]) == {"pe", "ke", "etotal"}
    assert (e["unit"] == "energy (lj)").all()


def test_metrics_show_the_matched_engines_agree(report):
    m = report.metric
    assert m("first_break_step") > 0
    assert m("energy_max_rel_pe_before_break") < TOL and m("energy_max_rel_ke_before_break") < TOL
    # the matched style keeps agreeing through fracture (see docs/lammps-matching.md)
    assert m("energy_max_rel_pe") < TOL and m("fracture_jaccard") == 1.0 and m("fracture_hausdorff") == 0.0
    assert m("broken_fraction_culsm") > 0.01 and m("broken_fraction_ratio") == 1.0
    assert m("stress_strain_rel_l2") < TOL
    assert m("field_step") < m("first_break_step")
    for name in ("sigma_xx", "sigma_yy", "sigma_xy", "exx", "eyy", "exy"):
        assert m(f"field_{name}_rel_l2") < TOL and m(f"field_{name}_max_rel") < TOL, name
    with pytest.raises(KeyError, match="no metric"):
        m("nonsense")


def test_properties_of_both_engines(report):
    p = report.properties.pivot(index="quantity", columns="engine", values="value")
    assert (p.loc["youngs_modulus"] > 0).all() and (p.loc["tensile_strength"] > 0).all()
    assert (p.loc["fracture_energy"] > 0).all()
    # A quantity is determined by both engines or by neither (Poisson's ratio and the middle-half
    # modulus need a dump of the quasi-static protocol, which this dynamic scene has not).
    missing = p.isna()
    assert (missing["CuLSM"] == missing["LAMMPS"]).all(), p
    p = p[~missing["CuLSM"]]
    rel = (p["CuLSM"] - p["LAMMPS"]).abs() / p["LAMMPS"].abs()
    assert (rel < 1e-6).all(), rel


def test_command_line(tmp_path, notched_data, culsm_bin, capsys):
    cfg = {"data_file": str(notched_data), "dt": 0.05, "steps": 400, "thermo_every": 100,
           "springs": {1: {"style": "leb", "k": 1.0, "r0": 1.0, "rc": 1.02},
                       2: {"style": "lecs", "k": 0.5, "epsc": 0.03},
                       3: {"style": "cut", "k": 0.3, "r0": 1.0, "rc": 1.015}},
           "clamps": [{"type": 3, "velocity": [-0.005, 0.0, None]}, {"type": 4, "velocity": [0.005, 0.0, None]}],
           "dumps": [{"pattern": "dump.%d.txt", "every": 100,
                      "columns": ["id", "type", "x", "y", "z", "sxx", "syy", "sxy"]}],
           "validation": {"left": 3, "right": 4, "fit_window": [0.0, 0.004], "bins": [6, 3]}}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert main([str(path), str(tmp_path / "out")]) == 0
    assert "energy_max_rel_pe" in capsys.readouterr().out
    assert (tmp_path / "out" / "metrics.csv").is_file()
    cfg["validation"]["colour"] = "red"
    path.write_text(yaml.safe_dump(cfg))
    assert main([str(path), str(tmp_path / "out2")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"{path}: unknown validation keys: ['colour']"


def test_spec_errors():
    with pytest.raises(ValueError, match="lacks required key 'fit_window'"):
        spec_from_mapping({"left": 3, "right": 4})


def test_the_peak_search_and_fit_settings_reach_both_engines_properties(notched_data, culsm_bin, tmp_path):
    """startup_steps and min_fit_r2 of the validation mapping are those the properties use: a
    transient longer than the run leaves no strength for either engine, with the reason."""
    spec = spec_from_mapping({"left": 3, "right": 4, "fit_window": [0.002, 0.008], "min_fit_r2": 1.0,
                              "startup_steps": 10_000})
    assert spec.min_fit_r2 == 1.0 and spec.startup_steps == 10_000
    scene = pull_scene(notched_data, speed=0.002, steps=2000, every=200, damping=0.05)
    props = run_validation(scene, spec, tmp_path).properties.set_index(["engine", "quantity"])
    for engine in ("CuLSM", "LAMMPS"):
        assert pd.isna(props.loc[(engine, "tensile_strength"), "value"])
        assert props.loc[(engine, "tensile_strength"), "note"].startswith("not determined: the run ends within")
        assert pd.isna(props.loc[(engine, "youngs_modulus"), "value"])  # R^2 >= 1: only an exactly linear curve
