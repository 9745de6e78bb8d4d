"""Quasi-static loading through the workflow: the config keys and their errors, the scene.json
both engines run, the properties step on a synthetic quasi-static run (exact answers), and one
small scene through the pipeline functions and the engine."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pipeline_support import CONFIGS
from imagemech.pipeline import config as pc
from imagemech.pipeline import curves, images, model, report, runs, scenes
from imagemech.pipeline.layout import Layout


def load(name: str = "config") -> dict:
    return yaml.safe_load(CONFIGS[name].read_text(encoding="utf-8"))


def validated(name: str = "config") -> dict:
    return pc.validate(load(name))


# --- config ------------------------------------------------------------------------------------------

def test_the_default_scenes_that_report_properties_are_quasistatic_and_old_configs_dynamic():
    cfg = validated()
    modes = {n: s["loading"]["mode"] for n, s in cfg["scenes"].items() if s["kind"] == "lattice"}
    assert modes == {"composite": "quasistatic", "bone": "quasistatic", "elastic": "quasistatic"}
    for name in ("paper", "sweep"):  # scenes that do not name the mode keep dynamic loading
        c = validated(name)
        scenes_ = {n: s for n, s in c["scenes"].items() if s.get("kind", "lattice") == "lattice"}
        if c["sweep"]:
            scenes_["sweep base"] = c["sweep"]["base"]
        quasistatic = {n for n, s in scenes_.items() if s["loading"]["mode"] == "quasistatic"}
        # the paper's quasi-static variant of its seven composites names the mode; the rest do not
        assert quasistatic == ({f"poisson_qs_rho{r:.1f}" for r in (1, 1.5, 2, 2.5, 3, 3.5, 4)} if name == "paper" else set())
    load_ = cfg["scenes"]["elastic"]["loading"]
    assert (load_["maxiter"], load_["break_policy"], load_["ftol"]) == (100000, "one", None)


def test_increments_and_strain_per_increment():
    s = validated()["scenes"]["composite"]
    assert pc.is_quasistatic(s) and pc.strain_per_step(s) == 5e-4
    assert pc.steps_of(s) == 160  # ceil(0.08 / 5e-4), not 161 from 160.00000000000003
    s["loading"].update(final_strain=0.0801)
    assert pc.steps_of(s) == 161  # the last increment reaches final_strain
    s["loading"].update(steps=7)
    assert pc.steps_of(s) == 7
    assert pc.dynamic_steps(s) == round(7 * 5e-4 / 2e-6)  # the time loop a benchmark runs
    s["loading"].update(mode="dynamic", steps=None, final_strain=0.08)
    assert pc.steps_of(s) == round(0.08 / 2e-6) and pc.strain_per_step(s) == 2e-6


@pytest.mark.parametrize("key, value, message", [
    ("mode", "static", "scenes.composite.loading.mode: 'static' is not one of ['dynamic', 'quasistatic']"),
    ("strain_step", 0, "scenes.composite.loading.strain_step: 0 is less than or equal to the minimum of 0"),
    ("strain_step", "fine", "scenes.composite.loading.strain_step: 'fine' is not of type 'number'"),
    ("ftol", -1e-9, "scenes.composite.loading.ftol: -1e-09 is less than or equal to the minimum of 0"),
    ("maxiter", 0, "scenes.composite.loading.maxiter: 0 is less than the minimum of 1"),
    ("maxiter", 1.5, "scenes.composite.loading.maxiter: 1.5 is not of type 'integer'"),
    ("break_policy", "some", "scenes.composite.loading.break_policy: 'some' is not one of ['one', 'all']"),
    ("strain_step", float("inf"), "scenes.composite.loading.strain_step: needs a finite number, got inf"),
])
def test_the_new_loading_keys_are_validated(key, value, message):
    cfg = load()
    cfg["scenes"]["composite"]["loading"][key] = value
    with pytest.raises(pc.ConfigError) as err:
        pc.validate(cfg)
    assert str(err.value) == message


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s["loading"].update(halt_failure=0.2),
     "scenes.composite.loading.halt_failure: 0.2 stops the run before the stress falls below "
     "analysis.failure_fraction 0.2 of the peak, so no failure strain could be read; choose halt_failure < "
     "failure_fraction"),
    (lambda s: s["analysis"].update(poisson_strain=0.09),
     "scenes.composite.analysis.poisson_strain: 0.09 is beyond the run's last grip strain 0.08"),
    (lambda s: s["loading"].update(steps=4),  # 4 increments of 5e-4 end at 0.002, before 0.0025
     "scenes.composite.analysis.poisson_strain: 0.0025 is beyond the run's last grip strain 0.002"),
    (lambda s: s["loading"].update(mode="dynamic", ftol=1.0e-8),
     "scenes.composite.loading.ftol: only quasi-static loading has it (loading.mode: quasistatic)"),
    (lambda s: (s["loading"].update(mode="dynamic", ftol=None)),
     "scenes.composite.analysis.poisson_strain: only quasi-static loading has it (loading.mode: quasistatic)"),
])
def test_quasistatic_cross_key_errors_name_the_key(mutate, message):
    cfg = validated()
    mutate(cfg["scenes"]["composite"])
    with pytest.raises(pc.ConfigError) as err:
        pc.make_plan(cfg)
    assert str(err.value) == message


# --- scene.json -----------------------------------------------------------------------------------

def _tiny_composite(tmp_path: Path, **loading) -> tuple[dict, Path]:
    """The default composite, shrunk to 200 x 100 (no twin, no fields), and its img2particle model."""
    import img2particle as i2p

    cfg = validated()["scenes"]["composite"]
    cfg["generator"]["params"].update(lx=200, ly=100, radius=10)
    cfg["notches"] = [{"kind": "edge", "edge": "bottom", "depth": 20, "width": 20}]
    cfg["outputs"].update(lammps_twin=False, fields={"strains": [], "bins": None, "strain_cutoff": 1.2})
    cfg["checks"].update(energy_rel_diff=None)
    cfg["loading"].update(loading)
    data = tmp_path / "m.data"
    i2p.run(i2p.config_from_mapping(model.i2p_mapping(cfg, str(data))), durable=False)
    return cfg, data


def test_scene_json_of_a_quasistatic_scene(tmp_path):
    from imagemech.scene import to_culsm_script

    cfg, data = _tiny_composite(tmp_path, ftol=None)
    cfg["outputs"]["fields"]["strains"] = [0.005]
    doc = scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))
    s, a = doc["scene"], doc["analysis"]
    rate, step = cfg["loading"]["strain_rate"], cfg["loading"]["strain_step"]
    qs = s["quasistatic"]
    # one increment moves the clamps by DLOAD times their (unchanged) velocities: strain_step of grip strain
    assert qs["dload"] == pytest.approx(step / rate, rel=1e-15) and qs["increments"] == s["steps"] == 160
    v = rate * a["gauge_length"] / 2
    assert [c["velocity"] for c in s["clamps"]] == [[-v, None, None], [v, None, None]]  # transverse: free
    assert 2 * v * qs["dload"] / a["gauge_length"] == pytest.approx(step, rel=1e-12)
    assert (qs["maxiter"], qs["policy"], qs["etol"]) == (100000, "one", 0.0)
    # the default FTOL: 0.01 pi K_mean a^2 strain_step / L0
    assert qs["ftol"] == pytest.approx(0.01 * math.pi * a["k_mean"] * 10.0**2 * step / a["gauge_length"], rel=1e-12)
    assert a["k_min"] == 1e-5 and a["k_max"] == 1e-3 and a["k_min"] < a["k_mean"] < a["k_max"]
    # no damping, a thermo row per increment, no start-up transient; dumps and fields on increments
    assert s["damping"] == 0.0 and s["thermo_every"] == 1 and a["startup_steps"] == 0
    assert a["loading"] == "quasistatic" and a["strain_per_step"] == step and a["transverse"] == "free"
    assert s["dumps"][0]["every"] == 5 and a["field_steps"] == {"0.005": 10} and a["poisson_step"] == 5
    assert a["dynamic_steps"] == round(0.08 / rate)
    scene = scenes.load_scene(doc)  # the Scene both engines run
    assert scene.quasistatic is not None and scene.quasistatic.increments == 160
    script = to_culsm_script(scene)
    assert "min_modify break one\n" in script and f"quasistatic {qs['dload']!r} 160 " in script
    assert "damp " not in script and "\nrun " not in script
    # the configured FTOL wins; the policy passes through
    cfg["loading"].update(ftol=3e-9, break_policy="all")
    qs2 = scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))["scene"]["quasistatic"]
    assert (qs2["ftol"], qs2["policy"]) == (3e-9, "all")


def test_a_dynamic_scene_json_is_as_before(tmp_path):
    cfg, data = _tiny_composite(tmp_path, mode="dynamic", ftol=None, transverse="fixed")
    cfg["analysis"]["poisson_strain"] = None
    doc = scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))
    assert "quasistatic" not in doc["scene"] and doc["analysis"]["poisson_step"] is None
    assert doc["scene"]["dumps"] == [] and doc["analysis"]["loading"] == "dynamic"
    assert doc["analysis"]["startup_steps"] > 0


# --- the properties step on a synthetic quasi-static run ------------------------------------------

NAME = "qs"
E_TRUE, NU_TRUE = 4.0e-4, 0.3


def _write_dump(path: Path, step: int, ids: np.ndarray, types: np.ndarray, x: np.ndarray) -> None:
    lo, hi = (x.min(axis=0) - 1).tolist(), (x.max(axis=0) + 1).tolist()
    rows = "\n".join(f"{i} {t} {a!r} {b!r}" for i, t, (a, b) in zip(ids.tolist(), types.tolist(), x.tolist()))
    path.write_text(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(ids)}\nITEM: BOX BOUNDS ss ss pp\n"
                    f"{lo[0]!r} {hi[0]!r}\n{lo[1]!r} {hi[1]!r}\n-0.5 0.5\nITEM: ATOMS id type x y\n{rows}\n",
                    encoding="utf-8")


def _synthetic_run(tmp_path: Path, transverse: str = "free", poisson_strain: float = 0.0025) -> Layout:
    """A quasi-static run of the tiny composite written here: linear at E_TRUE to increment 6, a
    break that halves the secant at increment 7, then none left at 9; the dump at the Poisson
    increment an affine uniaxial deformation with Poisson's ratio NU_TRUE."""
    from imagemech.io.datafile import read_data

    lay = Layout(str(tmp_path / "results"))
    cfg, data0 = _tiny_composite(tmp_path, transverse=transverse)
    cfg["checks"]["modulus_ratio_tolerance"] = 0.7
    cfg["analysis"]["poisson_strain"] = poisson_strain
    data = Path(lay.model("model.data", NAME))
    data.parent.mkdir(parents=True)
    data.write_bytes(data0.read_bytes())
    springs = lay.model("model.springs.json", NAME)
    Path(springs).write_bytes((tmp_path / "m.springs.json").read_bytes())
    scenes.scene_step(NAME, cfg, str(data), lay.scene_json(NAME), springs)
    a = scenes.load_analysis(lay.scene_json(NAME))
    run = Path(lay.run("culsm", "run.json", NAME)).parent
    (run / "dumps").mkdir(parents=True)
    n = 10
    strain = np.arange(n) * a["strain_per_step"]
    secant = np.array([E_TRUE] * 7 + [E_TRUE / 2] * 2 + [0.0])
    stress = secant * strain
    breaks = np.array([0] * 7 + [4, 0, 6])
    force = stress * a["width"]
    lo, up = a["lower"], a["upper"]
    th = pd.DataFrame({"step": np.arange(n), "time": np.arange(n) * 250.0,
                       "pe": 0.5 * stress * strain * a["width"] * a["gauge_length"], "ke": 0.0,
                       "etotal": 0.5 * stress * strain * a["width"] * a["gauge_length"],
                       "intact": a["nbonds"] - np.cumsum(breaks), "broken": np.cumsum(breaks),
                       f"dx_{lo}": -0.5 * strain * a["gauge_length"], f"fx_{lo}": force,
                       f"dx_{up}": 0.5 * strain * a["gauge_length"], f"fx_{up}": -force,
                       "iterations": 100, "breaks": breaks, "fmax": 1e-10, "converged": 1})
    (run / "thermo.csv").write_text("# culsm test\n" + th.to_csv(index=False), encoding="utf-8")
    d = read_data(data)
    cut = np.zeros(d.nbonds, bool)
    mid = 0.5 * (d.x[d.bond_indices()[:, 0], 0] + d.x[d.bond_indices()[:, 1], 0])
    cut[np.argsort(np.abs(mid - mid.mean()))[:10]] = True  # ten springs near the middle broke
    from imagemech.io import write_data

    final = copy.deepcopy(d)
    keep = ~cut
    final.bond_ids, final.bond_types, final.bonds = d.bond_ids[keep], d.bond_types[keep], d.bonds[keep]
    write_data(run / "final.data", final)
    for k in sorted({0, a["poisson_step"], *range(0, n, a["dump_every"])}):
        e = strain[k]
        x = d.x[:, :2] * np.array([1 + e, 1 - NU_TRUE * e])
        _write_dump(run / "dumps" / f"dump.{k}", k, d.ids, d.types, x)
    (run / "run.json").write_text(json.dumps({"provenance": "culsm test", "halted": True, "backend": "cpu",
                                              "wall_s": 1.0}), encoding="utf-8")
    out = {w: lay.stage("properties", w, NAME) for w in
           ("properties.csv", "stress_strain.csv", "stress_strain.png", "crack.png", "properties.json")}
    curves.properties_step(lay.scene_json(NAME), str(run / "thermo.csv"), str(data), str(run / "final.data"),
                           str(run / "dumps"), str(run / "run.json"), *out.values())
    return lay


def _doc(lay: Layout) -> dict:
    return json.loads(Path(lay.stage("properties", "properties.json", NAME)).read_text(encoding="utf-8"))


def test_properties_of_a_synthetic_quasistatic_run(tmp_path):
    lay = _synthetic_run(tmp_path)
    doc = _doc(lay)
    p, a = doc["properties"], scenes.load_analysis(lay.scene_json(NAME))
    de = a["strain_per_step"]
    assert doc["loading"] == "quasistatic" and p["loading"] == "quasistatic"
    # the initial linear branch: 0 to the last increment before the first break (6)
    assert doc["fit_window"] == pytest.approx([0.0, 6 * de])
    assert p["youngs_modulus"] == pytest.approx(E_TRUE, rel=1e-9) and abs(p["fit_intercept"]) < 1e-12 * E_TRUE
    assert p["tensile_strength"] == pytest.approx(E_TRUE * 6 * de) and p["strain_at_peak"] == pytest.approx(6 * de)
    # failure at 20% of the peak (the composite's failure_fraction): the last row, stress 0
    assert p["failure_strain"] == pytest.approx(9 * de)
    # Poisson's ratio of the affine dump (of its Green-Lagrange strain), and the modulus of the
    # middle half at the same increment
    e5 = 5 * de
    assert p["poissons_ratio"] == pytest.approx((1 - (1 - NU_TRUE * e5) ** 2) / ((1 + e5) ** 2 - 1), rel=1e-9)
    assert p["poisson_note"] is None
    assert p["youngs_modulus_middle"] == pytest.approx(E_TRUE, rel=1e-9)
    assert doc["poisson"]["poisson_step"] == a["poisson_step"] == 5
    # the work of fracture: what the breaks released at increments 7 and 9, per crack length
    area = a["width"] * a["gauge_length"]
    released = 0.5 * (E_TRUE - E_TRUE / 2) * (7 * de) ** 2 * area + 0.5 * (E_TRUE / 2) * (9 * de) ** 2 * area
    assert p["fracture_energy"] * doc["crack_length"] == pytest.approx(released, rel=1e-9)
    assert p["fracture_energy_springs"] > 0 and doc["broken_final"] == 10
    # the composite's bounds check; and the modulus ratio check configured here
    checks = {c["name"]: c for c in doc["checks"]}
    bounds = doc["modulus_bounds"]
    assert bounds["upper"] == pytest.approx(2 * a["k_mean"] / math.sqrt(3))
    assert bounds["lower"] == pytest.approx(2 * a["k_min"] / math.sqrt(3))
    assert checks["modulus_bounds"]["passed"] is True and checks["modulus_ratio"]["passed"] is True
    assert doc["relaxation"] == {"increments": 9, "fire_iterations": 900, "unconverged_increments": 0,
                                 "largest_residual_force": 1e-10}
    t = pd.read_csv(lay.stage("properties", "properties.csv", NAME), keep_default_na=False).set_index("quantity")
    assert (t["definition"] != "").all() and t.loc["poissons_ratio", "note"] == ""


def test_fixed_transverse_grips_leave_poissons_ratio_not_determined(tmp_path):
    doc = _doc(_synthetic_run(tmp_path, transverse="fixed"))
    p = doc["properties"]
    assert p["poissons_ratio"] is None
    assert p["poisson_note"].startswith("not determined: the grips hold the transverse motion (loading.transverse: "
                                        "fixed)")
    assert p["youngs_modulus_middle"] == pytest.approx(E_TRUE, rel=1e-9)  # measured all the same


def test_a_poisson_dump_past_the_first_break_is_not_used(tmp_path):
    p = _doc(_synthetic_run(tmp_path, poisson_strain=0.004))["properties"]  # increment 8: 4 springs broken
    assert p["poissons_ratio"] is None and p["youngs_modulus_middle"] is None
    assert p["poisson_note"] == ("not determined: 4 springs had broken by increment 8 (grip strain 0.004), so its "
                                 "dump is past the elastic branch; a smaller analysis.poisson_strain")
    assert p["youngs_modulus"] == pytest.approx(E_TRUE, rel=1e-9)  # the rest is still measured


def test_the_report_shows_definitions_and_quasistatic_rows(tmp_path):
    lay = _synthetic_run(tmp_path)
    prov = {"git": {"commit": "abc", "modified_files": 0}, "culsm": {"version": "culsm test"},
            "machine": {"hostname": "h", "cpu": "c", "cpus": 2, "memory_gb": 1, "gpus": []},
            "created_utc": "now", "packages": {}, "seeds": {}, "config": {}, "config_sha256": "0" * 64}
    Path(lay.provenance).write_text(json.dumps(prov), encoding="utf-8")
    plan = {"scenes": {NAME: {"kind": "lattice", "description": "", "segmented": False, "twin": False, "fields": []}},
            "bench": False, "sweep": False, "notes": []}
    html_out, summary_out = tmp_path / "report.html", tmp_path / "summary.json"
    report.report_step(None, lay.provenance, str(report.REPORT_TEMPLATE), str(html_out), str(summary_out),
                       lay.results, plan, "test")
    html = html_out.read_text(encoding="utf-8")
    summary = json.loads(summary_out.read_text(encoding="utf-8"))
    assert "<th>definition</th>" in html and "poissons ratio" in html and "work of fracture" in html
    assert "affine upper bound 2 K_mean / sqrt 3" in html and "increments run" in html
    s = summary["scenes"][NAME]
    assert s["loading"] == "quasistatic" and {c["name"] for c in s["checks"]} == {"modulus_ratio", "modulus_bounds"}
    assert summary["all_checks_passed"] is True


def test_a_benchmark_times_a_quasistatic_scene_as_its_dynamic_loop(tmp_path):
    from imagemech.pipeline import bench

    cfg, data = _tiny_composite(tmp_path)
    doc = scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))
    scene = scenes.load_scene(doc)
    timed = bench.timing_scene(scene, None, doc["analysis"]["dynamic_steps"])
    assert timed.quasistatic is None and timed.steps == doc["analysis"]["dynamic_steps"]
    assert bench.timing_scene(scene, 2000).steps == 2000 and runs.loading_of(scene) == "quasistatic"


# --- one small scene through the pipeline functions and the engine ---------------------------------

def test_a_homogeneous_strip_has_the_analytic_modulus_and_poissons_ratio(tmp_path, culsm_bin):
    """A 3000 x 40 strip (5 rows of 300 particles, spacing 10, K = 1e-3) with transverse-free
    grips, four increments of 5e-4, through the workflow's functions: image, segmentation,
    lattice, scene.json, CuLSM, properties (about 3 s).

    Tolerances. E within 0.2% of 2K/sqrt(3): a triangular lattice in uniaxial stress is exactly
    linear (its diagonal springs stay unstretched at the exact lateral contraction), so what
    remains is the rigid grips' end effect, which the static (linear, sparse-solver) solution of
    this very specimen puts at -0.11% (the strip deforms as if its gauge were about 3.2 length
    units longer than the 2965 between the clamps' inner faces), and the relaxation's residual:
    FTOL 1e-10, a fifth of the default, bounds it at 0.2% of the first increment's stress
    (docs/validation.md) and it measures +0.07% there, +0.02% on the fit (E = 0.9991 of 2K/sqrt 3).
    nu within 1% of 1/3: the middle half of a strip this long is in the affine state (static
    solution: 1/3 to 1e-13), and the ratio of Green-Lagrange strains is 1/3 at any stretch for this
    lattice (the diagonals stay unstretched), so only the residual remains: measured +0.007%. The
    middle half's modulus has no end effect: within 0.2% as well (measured +0.08%, the residual).
    """
    lay = Layout(str(tmp_path / "results"))
    cfg = validated()["scenes"]["elastic"]
    cfg["loading"].update(strain_step=5e-4, final_strain=2e-3, halt_failure=None, ftol=1e-10)
    cfg["analysis"].update(poisson_strain=1e-3)
    cfg["checks"].update(modulus_ratio_tolerance=0.002)
    spec = dict(validated()["images"]["uniform"], width=3000, height=40)
    png, labels = tmp_path / "uniform.png", tmp_path / "phases.png"
    images.image_step(spec, str(png), str(tmp_path / "uniform.json"))
    model.segment_step(cfg, str(png), str(labels), str(tmp_path / "seg.png"), str(tmp_path / "seg.json"))
    data, springs = lay.model("model.data", "strip"), lay.model("model.springs.json", "strip")
    Path(data).parent.mkdir(parents=True)
    model.lattice_step(cfg, data, springs, lay.model("model.meta.json", "strip"), lay.model("phases.png", "strip"),
                       lay.model("model.png", "strip"), labels=str(labels), segment_info=str(tmp_path / "seg.json"))
    scenes.scene_step("strip", cfg, data, lay.scene_json("strip"), springs, images={"uniform": spec})
    out = {k: lay.run("culsm", f, "strip") for k, f in
           (("thermo", "thermo.csv"), ("final", "final.data"), ("dumps", "dumps"), ("run", "run.json"))}
    runs.culsm_step(lay.scene_json("strip"), str(culsm_bin), backend="cpu", precision="float64", **out)
    props = {w: lay.stage("properties", w, "strip") for w in
             ("properties.csv", "stress_strain.csv", "stress_strain.png", "crack.png", "properties.json")}
    Path(props["properties.json"]).parent.mkdir(parents=True, exist_ok=True)
    curves.properties_step(lay.scene_json("strip"), out["thermo"], data, out["final"], out["dumps"], out["run"],
                           *props.values())
    doc = json.loads(Path(props["properties.json"]).read_text(encoding="utf-8"))
    p = doc["properties"]
    run_doc = json.loads(Path(out["run"]).read_text(encoding="utf-8"))
    assert run_doc["loading"] == "quasistatic" and run_doc["unconverged_increments"] == 0
    assert doc["relaxation"]["increments"] == 4 and doc["broken_final"] == 0
    ref = 2 * 1e-3 / math.sqrt(3)
    assert abs(p["youngs_modulus"] / ref - 1) < 0.002, p["youngs_modulus"] / ref
    assert doc["check"]["passed"] is True and p["fit_r2"] > 0.999999
    assert abs(p["fit_intercept"]) < 1e-3 * p["tensile_strength"]  # no start-up lag: ~0
    assert abs(p["poissons_ratio"] * 3 - 1) < 0.01, p["poissons_ratio"]
    assert abs(p["youngs_modulus_middle"] / ref - 1) < 0.002  # without the end effect
