"""config/paper.yaml's quasi-static composites: the config validates, the seven scenes match the
dynamic ones' geometry, and a dry run plans them and the figure against the area ratio."""

from __future__ import annotations

import json

import pandas as pd
import yaml

from imagemech.pipeline import config as pipeline_config
from imagemech.pipeline.sweep import area_ratio_points, area_ratio_step
from pipeline_support import CONFIGS, snakemake
from test_pipeline_workflow import job_counts, planned_jobs

RHOS = ("1.0", "1.5", "2.0", "2.5", "3.0", "3.5", "4.0")


def _plan():
    cfg = pipeline_config.validate(yaml.safe_load(CONFIGS["paper"].read_text(encoding="utf-8")))
    return pipeline_config.make_plan(cfg)


def test_paper_config_validates_with_seven_quasistatic_composites():
    plan = _plan()
    points = area_ratio_points(plan.scenes)
    assert sorted(points) == [f"poisson_qs_rho{r}" for r in RHOS]
    assert sorted(p["rho_A"] for p in points.values()) == [float(r) for r in RHOS]
    for rho in RHOS:
        qs, dyn = plan.scenes[f"poisson_qs_rho{rho}"], plan.scenes[f"poisson_rho{rho}"]
        for key in ("generator", "lattice", "notches", "springs", "model", "clamps"):
            assert qs[key] == dyn[key], (rho, key)  # same geometry, springs and seed
        load = qs["loading"]
        assert load["mode"] == "quasistatic" and load["transverse"] == "free"
        assert load["strain_step"] == 5.0e-4 and load["halt_failure"] < qs["analysis"]["failure_fraction"]
        assert pipeline_config.is_quasistatic(qs) and not pipeline_config.is_quasistatic(dyn)
        assert f"poisson_qs_rho{rho}" not in plan.twins  # the twins are the dynamic scenes'
    assert not area_ratio_points({n: s for n, s in plan.scenes.items() if "_qs_" not in n})  # dynamic: none


def test_paper_dry_run_plans_quasistatic_scenes_and_figure(tmp_path):
    res = snakemake(["-n", "--configfile", str(CONFIGS["paper"])], tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    counts = job_counts(res.output)
    assert counts.get("area_ratio") == 1 and counts.get("report") == 1, counts
    culsm = {w.get("scene") for rule, w in planned_jobs(res.output) if rule == "culsm"}
    assert {f"poisson_qs_rho{r}" for r in RHOS} <= culsm
    assert "results/paper/sweep/area_ratio.png" in res.output
    assert "results/paper/sweep/area_ratio.csv" in res.output


def test_area_ratio_step_table_and_figure(tmp_path):
    points, results = {}, []
    for i, rho in enumerate((2.0, 1.0)):
        name = f"c_rho{rho}"
        d = tmp_path / "scenes" / name / "properties"
        d.mkdir(parents=True)
        props = {"youngs_modulus": 1e-3 * (1 + i), "tensile_strength": 2e-6, "fracture_energy": None if i else 3e-7}
        (d / "properties.json").write_text(json.dumps({
            "properties": props, "modulus_ratio": None, "natoms": 100, "broken_final": 5, "halted": True,
            "final_strain": 0.01}), encoding="utf-8")
        points[name] = {"rho_A": rho, "series": "c"}
        results.append(str(d / "properties.json"))
    area_ratio_step(points, results, str(tmp_path / "t.csv"), str(tmp_path / "f.png"))
    df = pd.read_csv(tmp_path / "t.csv")
    assert list(df["rho_A"]) == [1.0, 2.0] and (tmp_path / "f.png").stat().st_size > 1000
