"""A modulus that cannot be measured is "not determined", with its reason, from the properties
step to the report, summary and sweep table: never a number, never NaN. No engine runs: the
thermo tables are written here, on a small lattice the tests build."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pipeline_support import CONFIGS
from imagemech.analysis.properties import DEFAULT_MIN_FIT_R2
from imagemech.pipeline import config as pc
from imagemech.pipeline import curves, model, report, scenes, sweep
from imagemech.pipeline.layout import Layout

NAME = "tiny"


def _strict(text: str) -> dict:
    """JSON that must not hold NaN or infinities (json.loads would accept them)."""
    def refuse(const: str):
        raise AssertionError(f"{const} in a written result")
    return json.loads(text, parse_constant=refuse)


def _scene_cfg(**analysis) -> dict:
    cfg = pc.validate(yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8")))
    s = cfg["scenes"]["composite"]
    s["generator"]["params"].update(lx=200, ly=100, radius=10)
    s["notches"] = [{"kind": "edge", "edge": "bottom", "depth": 20, "width": 20}]
    s["outputs"].update(crack_strain=None, lammps_twin=False, fields={"strains": [], "bins": None, "strain_cutoff": 1.2})
    # dynamic loading: a wave-dominated curve (quasi-static runs: tests/pipeline/test_quasistatic.py)
    s["loading"].update(mode="dynamic", ftol=None, transverse="fixed")
    s["analysis"].update(poisson_strain=None, failure_fraction=0.1)
    s["checks"].update(energy_rel_diff=None, modulus_ratio_tolerance=0.1)
    s["analysis"].update(analysis)
    return s


def _run(tmp_path: Path, stress_of, broken_from: float | None = None, **analysis) -> Layout:
    """Model, scene.json and a CuLSM-like run whose clamp reactions give ``stress_of(strain)``,
    then the properties step, all under a results layout in ``tmp_path``."""
    import img2particle as i2p

    lay = Layout(str(tmp_path / "results"))
    cfg = _scene_cfg(**analysis)
    data = Path(lay.model("model.data", NAME))
    data.parent.mkdir(parents=True)
    i2p.run(i2p.config_from_mapping(model.i2p_mapping(cfg, str(data))), durable=False)
    springs = lay.model("model.springs.json", NAME)
    scenes.scene_step(NAME, cfg, str(data), lay.scene_json(NAME), springs)
    a = scenes.load_analysis(lay.scene_json(NAME))
    run = Path(lay.run("culsm", "run.json", NAME)).parent
    (run / "dumps").mkdir(parents=True)
    steps = np.arange(0, 4001, 100)
    strain = steps * a["strain_per_step"]
    force = stress_of(strain) * a["width"]
    lo, up = a["lower"], a["upper"]
    th = pd.DataFrame({"step": steps, "time": steps.astype(float), "pe": 0.0, "ke": 0.0, "etotal": 0.0,
                       "intact": a["nbonds"],
                       "broken": (strain >= broken_from).astype(int) if broken_from else 0,
                       f"dx_{lo}": -0.5 * strain * a["gauge_length"], f"dx_{up}": 0.5 * strain * a["gauge_length"],
                       f"fx_{lo}": force, f"fx_{up}": -force})
    (run / "thermo.csv").write_text("# culsm test\n" + th.to_csv(index=False), encoding="utf-8")
    (run / "final.data").write_bytes(data.read_bytes())  # nothing broke: no crack
    (run / "run.json").write_text(json.dumps({"provenance": "culsm test", "halted": False, "backend": "cpu",
                                              "wall_s": 1.0}), encoding="utf-8")
    out = {w: lay.stage("properties", w, NAME) for w in
           ("properties.csv", "stress_strain.csv", "stress_strain.png", "crack.png", "properties.json")}
    curves.properties_step(lay.scene_json(NAME), str(run / "thermo.csv"), str(data), str(run / "final.data"),
                           str(run / "dumps"), str(run / "run.json"), *out.values())
    return lay


def _dynamic(strain: np.ndarray) -> np.ndarray:
    """The paper's clamp reaction: the grips' start-up plateau, falling as springs break, with noise."""
    rng = np.random.default_rng(1)
    s = 2e-6 * np.exp(-strain / 5e-3) * (1 + 0.03 * rng.standard_normal(strain.size))
    s[0] = 0.0
    return s


def _properties(lay: Layout) -> dict:
    return _strict(Path(lay.stage("properties", "properties.json", NAME)).read_text(encoding="utf-8"))


def _report(lay: Layout, tmp_path: Path) -> tuple[str, dict]:
    prov = {"git": {"commit": "abc", "modified_files": 0}, "culsm": {"version": "culsm test"},
            "machine": {"hostname": "h", "cpu": "c", "cpus": 2, "memory_gb": 1, "gpus": []},
            "created_utc": "now", "packages": {}, "seeds": {}, "config": {}, "config_sha256": "0" * 64}
    Path(lay.provenance).write_text(json.dumps(prov), encoding="utf-8")
    plan = {"scenes": {NAME: {"kind": "lattice", "description": "", "segmented": False, "twin": False, "fields": []}},
            "bench": False, "sweep": False, "notes": []}
    html_out, summary_out = tmp_path / "report.html", tmp_path / "summary.json"
    report.report_step(None, lay.provenance, str(report.REPORT_TEMPLATE), str(html_out), str(summary_out),
                       lay.results, plan, "test")
    return html_out.read_text(encoding="utf-8"), _strict(summary_out.read_text(encoding="utf-8"))


def test_a_wave_dominated_curve_has_no_modulus_anywhere(tmp_path):
    lay = _run(tmp_path, _dynamic, broken_from=8e-4)
    doc = _properties(lay)
    p = doc["properties"]
    assert p["youngs_modulus"] is None and doc["modulus_ratio"] is None and doc["fit_intercept"] is None
    assert p["modulus_note"].startswith("not determined: the linear fit over strain ")
    assert "slope -" in p["modulus_note"] and "R^2 below 0.9" in p["modulus_note"]
    assert p["fracture_energy"] is None and p["fracture_energy_note"].startswith("not determined: no crack")
    assert p["tensile_strength"] > 0 and p["fit_r2"] < 0.9  # the rest is still measured
    # the configured modulus check fails, saying why; it does not crash and does not pass
    check = doc["check"]
    assert check["name"] == "modulus_ratio" and check["passed"] is False and check["value"] is None
    assert check["note"] == "Young's modulus " + p["modulus_note"]
    # the table: an empty cell and the reason
    text = Path(lay.stage("properties", "properties.csv", NAME)).read_text(encoding="utf-8")
    assert "nan" not in text.lower()
    t = pd.read_csv(lay.stage("properties", "properties.csv", NAME), keep_default_na=False).set_index("quantity")
    assert t.loc["youngs_modulus", "value"] == "" and t.loc["youngs_modulus", "note"] == p["modulus_note"]
    assert Path(lay.stage("properties", "stress_strain.png", NAME)).stat().st_size > 1000

    html, summary = _report(lay, tmp_path)
    s = summary["scenes"][NAME]
    assert s["properties"]["youngs_modulus"] is None and s["modulus_ratio"] is None
    assert s["properties"]["modulus_note"] == p["modulus_note"]
    assert summary["all_checks_passed"] is False and summary["checks"][0]["note"] == check["note"]
    assert "<td>not determined</td>" in html
    assert p["modulus_note"] in html  # the reason, next to the value and in the checks
    assert "Young&#x27;s modulus not determined: the linear fit" in html
    assert "fit E =" not in html


def test_a_clean_curve_keeps_its_modulus_and_passes_the_check(tmp_path):
    ref = 2e-3 / np.sqrt(3.0)  # 2 K11 / sqrt 3 of the composite's stiff springs
    lay = _run(tmp_path, lambda e: 0.97 * ref * e)
    doc = _properties(lay)
    p = doc["properties"]
    assert p["youngs_modulus"] == pytest.approx(0.97 * ref, rel=1e-9) and p["modulus_note"] is None
    assert doc["modulus_ratio"] == pytest.approx(0.97, rel=1e-9)
    assert doc["check"]["passed"] is True and "note" not in doc["check"]
    # but no composite with soft inclusions is that stiff: above the affine bound 2 K_mean / sqrt 3
    bounds = {c["name"]: c for c in doc["checks"]}["modulus_bounds"]
    assert bounds["passed"] is False and "above the affine bound" in bounds["note"]
    html, summary = _report(lay, tmp_path)
    assert summary["all_checks_passed"] is False
    assert [c["passed"] for c in summary["checks"]] == [True, False]
    assert "Young&#x27;s modulus not determined" not in html


def test_a_modulus_between_the_bounds_passes_them(tmp_path):
    lay = _run(tmp_path, lambda e: 4e-4 * e)
    doc = _properties(lay)
    bounds = doc["modulus_bounds"]
    assert bounds["lower"] < 4e-4 < bounds["upper"]
    assert {c["name"]: c for c in doc["checks"]}["modulus_bounds"]["passed"] is True


def test_the_threshold_comes_from_the_scene(tmp_path):
    noisy = lambda e: 1e-3 * e + 1.5e-6 * np.sin(e * 5e3)  # noqa: E731 (R^2 about 0.6)
    assert _properties(_run(tmp_path / "a", noisy))["properties"]["youngs_modulus"] is None
    doc = _properties(_run(tmp_path / "b", noisy, min_fit_r2=0.0))
    assert doc["properties"]["youngs_modulus"] > 0 and doc["properties"]["modulus_note"] is None


def test_an_old_scene_json_gets_the_default_threshold():
    assert curves.min_fit_r2({}) == DEFAULT_MIN_FIT_R2
    assert curves.min_fit_r2({"min_fit_r2": 0.5}) == 0.5


# --- the config key -------------------------------------------------------------------------------

def test_the_schema_default_is_the_code_default():
    cfg = pc.validate(yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8")))
    lattice = [s for s in cfg["scenes"].values() if s["kind"] == "lattice"]
    assert {s["analysis"]["min_fit_r2"] for s in lattice} == {DEFAULT_MIN_FIT_R2}


@pytest.mark.parametrize("value, message", [
    ("high", "'high' is not of type 'number'"),
    (True, "True is not of type 'number'"),
    (1.5, "1.5 is greater than the maximum of 1"),
    (-0.1, "-0.1 is less than the minimum of 0"),
    (float("nan"), "needs a finite number, got nan"),
])
def test_min_fit_r2_is_validated(value, message):
    cfg = yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8"))
    cfg["scenes"]["elastic"]["analysis"]["min_fit_r2"] = value
    with pytest.raises(pc.ConfigError) as err:
        pc.validate(cfg)
        pc.check(cfg, cfg["scenes"])
    assert str(err.value) == f"scenes.elastic.analysis.min_fit_r2: {message}"


@pytest.mark.parametrize("path, value", [
    (("scenes", "elastic", "loading", "strain_rate"), float("nan")),
    (("scenes", "elastic", "springs", 0, "K"), float("inf")),
    (("scenes", "elastic", "analysis", "startup_transits"), float("-inf")),
])
def test_a_non_finite_number_anywhere_is_refused_naming_its_key(path, value):
    """.nan satisfies every JSON-schema range (it compares false), .inf every minimum."""
    cfg = yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8"))
    node = cfg
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    with pytest.raises(pc.ConfigError) as err:
        pc.validate(cfg)
    assert str(err.value) == f"{pc.key_path(path)}: needs a finite number, got {value}"


# --- the sweep table ------------------------------------------------------------------------------

def test_sweep_table_writes_no_nan(tmp_path):
    lay = Layout(str(tmp_path))
    points, paths = {}, []
    for k, E in enumerate([1e-3, None, 2e-3]):
        name = f"grid_ks{k}"
        folder = Path(lay.stage("properties", "properties.json", name)).parent
        folder.mkdir(parents=True)
        props = {p: float(k + 1) for p in sweep.PROPERTIES} | {"youngs_modulus": E, "fracture_energy": None,
                                                               "modulus_note": None if E else "not determined: x"}
        (folder / "properties.json").write_text(json.dumps(
            {"properties": props, "modulus_ratio": E and E / 1.1547e-3, "natoms": 100, "broken_final": 3,
             "halted": False, "final_strain": 0.02}))
        points[name] = {"ks": k, "prec": "float64"}
        paths.append(str(folder / "properties.json"))
    sweep.sweep_step(points, ["ks", "prec"], paths, lay.sweep("table.csv"), lay.sweep("sweep.png"))
    text = Path(lay.sweep("table.csv")).read_text(encoding="utf-8")
    assert "nan" not in text.lower()
    t = pd.read_csv(lay.sweep("table.csv"), keep_default_na=False)
    assert list(t["youngs_modulus"].astype(str)) == ["0.001", "", "0.002"]
    assert list(t["modulus_ratio"].astype(str).str[:4]) == ["0.86", "", "1.73"]
    assert list(t["modulus_note"]) == ["", "not determined: x", ""]
    assert Path(lay.sweep("sweep.png")).stat().st_size > 1000
    summary: dict = {}
    report.sweep_section(lay, summary)
    rows = _strict(json.dumps(report._nulls(summary), allow_nan=False))["sweep"]
    assert rows[1]["youngs_modulus"] is None and rows[1]["modulus_ratio"] is None
    assert rows[0]["youngs_modulus"] == 1e-3


def test_sweep_figure_with_no_modulus_at_all(tmp_path):
    df = pd.DataFrame({"ks": [1, 2], "youngs_modulus": [None, None], "tensile_strength": [1.0, 2.0],
                       "toughness": [1.0, 2.0]})
    sweep.sweep_figure(df, ["ks"], str(tmp_path / "s.png"))
    assert (tmp_path / "s.png").stat().st_size > 1000
