"""The step modules' pure parts: dump planning, loading, oscillator, images, adaptor, report."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import yaml

from pipeline_support import CONFIGS
from imagemech.analysis.properties import lattice_cross_section
from imagemech.io.datafile import read_data
from imagemech.pipeline import bench, images, model, oscillator, report, runs, scenes, smk
from imagemech.pipeline import config as pc


def default_cfg() -> dict:
    return pc.validate(yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8")))


# --- dump planning and loading --------------------------------------------------------------------

def test_dump_interval_is_the_gcd_of_the_needed_steps():
    assert scenes.dump_interval([10000, 37500], 40000, None) == 2500
    assert scenes.dump_interval([], 40000, None) is None
    assert scenes.dump_interval([0], 40000, None) is None
    assert scenes.dump_interval([7, 11], 100000, None) == 100000 // scenes.MAX_DUMPS  # not every step
    assert scenes.dump_interval([10000], 40000, 1000) == 1000


def test_steps_and_nearest_dumps():
    assert scenes.step_at(0.02, 2e-6, 40000) == 10000
    assert scenes.step_at(0.5, 2e-6, 40000) == 40000  # clipped to the run
    assert scenes.nearest_dump(10400, 1000, 40000) == 10000
    assert scenes.nearest_dump(39900, 1000, 39500) == 39000


def test_gauge_length_and_cross_section():
    x = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 8.66], [100.0, 0.0], [110.0, 8.66]])
    types = np.array([3, 3, 1, 4, 4])
    assert scenes.gauge_length(x, types, 3, 4, 0) == pytest.approx(90.0)
    with pytest.raises(ValueError):
        scenes.gauge_length(x, types, 3, 5, 0)
    lattice = SimpleNamespace(x=x)  # the spacing is given: no springs needed
    assert lattice_cross_section(lattice, "x", 10.0, "triangular") == pytest.approx(8.66 + 10 * math.sqrt(3) / 2)
    assert lattice_cross_section(lattice, "y", 10.0, "triangular") == pytest.approx(110.0 + 10.0)
    assert lattice_cross_section(lattice, "x", 10.0, "square") == pytest.approx(8.66 + 10.0)


def test_dump_columns_add_stress_only_for_fields():
    assert scenes.dump_columns([], False) == ("id", "type", "x", "y")
    assert scenes.dump_columns(["vx"], True) == ("id", "type", "x", "y", "vx", "sxx", "syy", "sxy")


def test_lattice_scene_moves_the_clamps_at_the_strain_rate(tmp_path):
    import img2particle as i2p

    cfg = default_cfg()["scenes"]["composite"]
    cfg["generator"]["params"].update(lx=200, ly=100, radius=10)
    cfg["notches"] = [{"kind": "edge", "edge": "bottom", "depth": 20, "width": 20}]
    # dynamic loading, the composite's former outputs (tests/pipeline/test_quasistatic.py: quasi-static)
    cfg["loading"].update(mode="dynamic", ftol=None, transverse="fixed")
    cfg["analysis"].update(poisson_strain=None)
    cfg["outputs"].update(crack_strain=0.075, fields={"strains": [0.02], "bins": None, "strain_cutoff": 1.2})
    data = tmp_path / "m.data"
    mapping = model.i2p_mapping(cfg, str(data))
    i2p.run(i2p.config_from_mapping(mapping), durable=False)
    doc = scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))
    a, s = doc["analysis"], doc["scene"]
    v = cfg["loading"]["strain_rate"] * a["gauge_length"] / 2
    assert [c["velocity"] for c in s["clamps"]] == [[-v, 0.0, None], [v, 0.0, None]]
    assert s["steps"] == pc.steps_of(cfg) and a["strain_per_step"] == pytest.approx(2e-6)
    assert s["dumps"][0]["every"] == 2500 and "sxx" in s["dumps"][0]["columns"]
    assert a["field_steps"] == {"0.02": 10000} and a["crack_step"] == 37500
    assert a["k11"] == 1e-3 and {sp["style"] for sp in s["springs"].values()} == {"leb"}
    # the width validate.py measures from the springs, not a second formula
    assert a["width"] == pytest.approx(lattice_cross_section(read_data(data), "x"))
    scene = scenes.load_scene(doc)  # the imagemech Scene accepts it
    assert scene.clamp_types == (a["lower"], a["upper"])
    # the peak search skips one transit of the matrix's (K = 1e-3, m = 1, a = 10) longitudinal wave
    assert a["wave_speed"] == pytest.approx(10 * math.sqrt(9 * 1e-3 / 8), rel=1e-12)
    assert a["startup_steps"] == math.ceil(a["gauge_length"] / a["wave_speed"] / cfg["dt"])
    cfg["analysis"]["startup_transits"] = 0
    assert scenes.lattice_scene("tiny", cfg, str(data), str(tmp_path / "m.springs.json"))["analysis"]["startup_steps"] == 0


def test_oscillator_scene_holds_type_2(tmp_path):
    cfg = default_cfg()["scenes"]["oscillator"]
    data = tmp_path / "osc.data"
    model.oscillator_step(cfg, str(data))
    d = read_data(data)
    assert d.natoms == 2 and d.nbonds == 1
    assert d.x[d.types == 1, 0][0] == 15.0 and d.x[d.types == 2, 0][0] == 0.0
    doc = scenes.oscillator_scene("osc", cfg, str(data))
    scene = scenes.load_scene(doc)
    assert scene.steps == 1000 and scene.clamp_types == (2,)
    assert scene.springs[1].rc > 15.0


# --- oscillator ---------------------------------------------------------------------------------

def test_oscillator_analytic_solution_and_error():
    osc = {"mass": 1.0, "k": 1e-4, "r0": 10.0, "x0": 15.0, "dt": 1.0, "duration": 1000.0}
    t = np.arange(0, 1001, 10.0)
    x = oscillator.analytic_x(t, osc)
    assert x[0] == 15.0 and x.min() >= 5.0 - 1e-12 and x.max() == 15.0
    traj = pd.DataFrame({"step": t.astype(int), "time": t, "x": x, "vx": 0.0})
    res = oscillator.compare(traj, osc)
    assert res["max_rel_error"] == 0.0 and res["amplitude"] == 5.0
    assert oscillator.verlet_phase_error_bound(osc) == pytest.approx(10 * 1e-4 / 24)


# --- images ---------------------------------------------------------------------------------------

def _spec(kind: str, **kw) -> dict:
    spec = {"kind": kind, "width": 64, "height": 48, "seed": 1, "levels": [40, 210, 130], "blur": 1.0,
            "noise": 5.0, "area_fraction": 0.3, "correlation": 4.0, "params": {}}
    spec.update(kw)
    return spec


def test_images_are_seeded():
    a, b = images.draw(_spec("blobs")), images.draw(_spec("blobs"))
    assert a.dtype == np.uint8 and a.shape == (48, 64) and np.array_equal(a, b)
    assert not np.array_equal(a, images.draw(_spec("blobs", seed=2)))


def test_blobs_area_fraction_and_uniform_level():
    labels = images.labels_of(_spec("blobs", width=200, height=200), np.random.default_rng(0))
    assert labels.mean() == pytest.approx(0.3, abs=0.01)
    flat = images.draw(_spec("uniform", levels=[1], noise=0.0, blur=0.0))
    assert np.all(flat == 1)


def test_ct_bone_image_has_three_levels(tmp_path):
    spec = _spec("ct-bone", width=200, height=160, noise=0.0, blur=0.0,
                 params={"shell_thickness": 16, "foam_depth": 20, "foam_cells": 10, "n_struts": 2, "strut_width": 8})
    images.image_step(spec, str(tmp_path / "b.png"), str(tmp_path / "b.json"))
    import cv2

    img = cv2.imread(str(tmp_path / "b.png"), cv2.IMREAD_GRAYSCALE)
    assert set(np.unique(img)) <= {40, 210, 130} and {40, 210} <= set(np.unique(img))
    assert json.loads((tmp_path / "b.json").read_text())["seed"] == 1


# --- img2particle mapping ---------------------------------------------------------------------------

def test_i2p_mapping_generator_and_labels():
    cfg = default_cfg()["scenes"]
    gen = model.i2p_mapping(cfg["composite"], "m.data")
    assert gen["generator"]["name"] == "poisson-composite" and gen["clamps"]["axis"] == "x"
    assert all("style" not in sp and None not in sp.values() for sp in gen["springs"])
    lab = model.i2p_mapping(cfg["bone"], "m.data", labels="p.png", segment_info={"extent": [600, 400], "n_phases": 2})
    assert lab["image"] == {"path": "p.png", "size": [600, 400]}
    assert lab["segment"] == {"method": "labels", "n_phases": 2} and "springs" not in lab
    with pytest.raises(ValueError):
        model.i2p_mapping(cfg["bone"], "m.data")


# --- adaptor, runs, bench, report -------------------------------------------------------------------

class _Named(dict):
    def items(self):  # Snakemake's Namedlist.items() yields the named entries
        return super().items()


def _job(**named) -> SimpleNamespace:
    return SimpleNamespace(input=_Named(a="in.txt"), output=_Named(b="out.txt"), params=_Named(**named),
                           threads=3, rule="r", log=[], wildcards=_Named())


def test_adaptor_passes_named_arguments():
    def step(a, b, c, threads):
        return (a, b, c, threads)

    assert smk.call(_job(c=1), step) == ("in.txt", "out.txt", 1, 3)
    with pytest.raises(TypeError, match="takes no argument"):
        smk.keyword_arguments(_job(c=1, d=2), step)
    with pytest.raises(TypeError, match="named twice"):
        smk.keyword_arguments(_job(a=1), step)


def test_adaptor_logs_to_the_rule_log(tmp_path):
    log = tmp_path / "r.log"
    job = _job(c=1)
    job.log = [str(log)]

    def step(a, b, c):
        print("hello from the step")

    smk.call(job, step)
    text = log.read_text()
    assert "hello from the step" in text and "rule r" in text


def test_engine_provenance_line():
    p = runs.parse_provenance("# culsm 0.1.0 commit 3b0cf273f410 backend cpu threads 1 precision float64")
    assert p == {"version": "0.1.0", "commit": "3b0cf273f410", "backend": "cpu", "threads": "1", "precision": "float64",
                 "step": "two-pass"}
    g = runs.parse_provenance("# culsm 0.1.0 commit 3b0cf273f410 backend cuda device 0 (NVIDIA H100 80GB HBM3) fused "
                              "precision float64")
    assert g == {"version": "0.1.0", "commit": "3b0cf273f410", "backend": "cuda", "device": "0",
                 "gpu": "NVIDIA H100 80GB HBM3", "step": "fused", "precision": "float64"}
    assert runs.parse_provenance("# culsm 0.1.0 commit x backend cpu threads 4 fused precision float64")["step"] == "fused"
    p = runs.parse_provenance("# culsm 0.1.0 commit x backend cuda device 1 (NVIDIA H200) fused persistent precision mixed")
    assert (p["backend"], p["device"], p["gpu"], p["step"], p["precision"]) == ("cuda", "1", "NVIDIA H200", "persistent", "mixed")
    r = runs.parse_provenance("# culsm 0.1.0 commit x backend cuda device 0 (NVIDIA H100) fused persistent resident "
                              "precision float64")
    assert (r["gpu"], r["step"]) == ("NVIDIA H100", "resident")
    c = runs.parse_provenance("# culsm 0.1.0 commit x backend cuda device 0 (NVIDIA H100) fused persistent cluster "
                              "precision float64")
    assert (c["gpu"], c["step"]) == ("NVIDIA H100", "cluster")
    assert runs.parse_provenance("nonsense") == {}


def test_bench_variants():
    assert bench.parse_variant("culsm-cuda") == ("culsm", "cuda")
    assert bench.parse_variant("lammps-4") == ("lammps", 4)
    with pytest.raises(ValueError):
        bench.parse_variant("lammps-x")


def test_report_table_marks_checks():
    html = report.table([{"name": "a", "value": 1e-7, "passed": True}, {"name": "b", "value": 2.0, "passed": False}])
    assert 'class="pass"' in html and 'class="fail"' in html and "1e-07" in html
    assert report.fmt(float("nan")) == "–" and report.fmt(True) == "yes"
    assert "missing figure" in report.img(Path("/nonexistent.png"), "x")


def test_sweep_table_and_figure(tmp_path):
    from imagemech.pipeline import sweep

    points, paths = {}, []
    for k, (af, prec) in enumerate([(0.1, "float64"), (0.3, "float64")]):
        name = f"grid_af{af}"
        folder = tmp_path / "scenes" / name / "properties"
        folder.mkdir(parents=True)
        props = {p: float(k + 1) for p in sweep.PROPERTIES}
        (folder / "properties.json").write_text(json.dumps(
            {"properties": props, "modulus_ratio": 0.5, "natoms": 100, "broken_final": 3, "halted": False,
             "final_strain": 0.02}))
        points[name] = {"af": af, "prec": prec}
        paths.append(str(folder / "properties.json"))
    sweep.sweep_step(points, ["af", "prec"], paths, str(tmp_path / "t.csv"), str(tmp_path / "s.png"))
    table = pd.read_csv(tmp_path / "t.csv")
    assert list(table["scene"]) == ["grid_af0.1", "grid_af0.3"] and list(table["youngs_modulus"]) == [1.0, 2.0]
    assert (tmp_path / "s.png").stat().st_size > 1000


def test_a_variant_wider_than_the_job_is_not_timed(tmp_path):
    # 4 MPI ranks in a job Snakemake gave 2 cores would time the oversubscription: the result
    # says so and nothing runs (no binary, no LAMMPS is needed to get there).
    cfg = default_cfg()["scenes"]["oscillator"]
    model.oscillator_step(cfg, str(tmp_path / "osc.data"))
    scene_json = tmp_path / "scene.json"
    scene_json.write_text(json.dumps(scenes.oscillator_scene("osc", cfg, str(tmp_path / "osc.data"))))
    out = tmp_path / "lammps-4.json"
    bench.bench_step(str(scene_json), "lammps-4", str(out), binary="/nonexistent/culsm", threads=2)
    doc = json.loads(out.read_text())
    assert doc["status"] == "not timed: needs 4 cores, the job had 2 (--cores)" and "wall_s" not in doc
    timed = tmp_path / "culsm-cpu.json"
    timed.write_text(json.dumps({**{k: doc[k] for k in ("scene", "natoms", "nbonds", "steps")},
                                 "variant": "culsm-cpu", "wall_s": 0.5, "status": "ok"}))
    bench.bench_table_step([str(out), str(timed)], str(tmp_path / "w.csv"), str(tmp_path / "w.png"))
    table = pd.read_csv(tmp_path / "w.csv")
    assert list(table["status"]) == ["ok", doc["status"]] and table["wall_s"].isna().tolist() == [False, True]


def test_bench_table_and_figure(tmp_path):
    rows = [("a", "culsm-cpu", 100, 0.1), ("a", "lammps-1", 100, 1.0), ("b", "culsm-cpu", 400, 0.3),
            ("b", "lammps-1", 400, 3.0), ("b", "lammps-2", 400, 2.0)]
    paths = []
    for scene, variant, n, wall in rows:
        p = tmp_path / f"{scene}_{variant}.json"
        p.write_text(json.dumps({"scene": scene, "variant": variant, "natoms": n, "steps": 1000, "wall_s": wall}))
        paths.append(str(p))
    bench.bench_table_step(paths, str(tmp_path / "w.csv"), str(tmp_path / "w.png"))
    df = pd.read_csv(tmp_path / "w.csv")
    assert df.loc[df["variant"] == "culsm-cpu", "particle_steps_per_s"].tolist() == [1e6, 400 * 1000 / 0.3]
    assert bench.variant_label("lammps-2") == "LAMMPS 2 ranks" and bench.variant_label("culsm-cuda").endswith("GPU")


def test_an_energy_difference_that_cannot_be_measured_fails_its_check():
    from imagemech.pipeline.compare import energy_check

    value, check = energy_check(3e-11, 1e-6)
    assert value == 3e-11 and check["passed"] and "note" not in check
    assert not energy_check(2e-6, 1e-6)[1]["passed"]
    # fracture before the first shared thermo row: nothing to compare, so null and a failed check
    value, check = energy_check(float("nan"), 1e-6)
    assert value is None and check["value"] is None and check["passed"] is False
    assert "before the first break" in check["note"]
    json.dumps(check, allow_nan=False)
    assert energy_check(float("nan"), None) == (None, None)
