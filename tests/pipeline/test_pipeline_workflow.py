"""The Snakemake workflow as a user runs it: lint, dry runs, config errors, one full run of the
default config (shared by the tests below), reruns."""

from __future__ import annotations

import json
import os
import re

import pytest
import yaml

from imagemech.pipeline.runs import gpu_name
from pipeline_support import CONFIGS, snakemake, write_config

GPU = gpu_name() is not None  # bench also times culsm-cuda where nvidia-smi lists a GPU


def planned_jobs(output: str) -> list[tuple[str, dict[str, str]]]:
    """(rule, wildcards) of every job a dry run lists."""
    jobs: list[tuple[str, dict[str, str]]] = []
    for line in output.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line.strip())
        if m:
            jobs.append((m.group(1), {}))
        elif jobs and line.strip().startswith("wildcards:"):
            pairs = line.strip()[len("wildcards:"):].split(",")
            jobs[-1][1].update(p.strip().split("=", 1) for p in pairs if "=" in p)
    return jobs


def job_counts(output: str) -> dict[str, int]:
    counts: dict[str, int] = {}
    for rule, _ in planned_jobs(output):
        counts[rule] = counts.get(rule, 0) + 1
    return counts


# --- without running anything ------------------------------------------------------------------

@pytest.mark.parametrize("name", list(CONFIGS))
def test_lint_is_clean(name, tmp_path):
    res = snakemake(["--lint", "--configfile", str(CONFIGS[name])], tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    assert "Congratulations, your workflow is in a good condition" in res.output


@pytest.mark.parametrize("name, expected", [
    ("config", {"culsm": 4, "lammps": 1, "compare": 1, "fields": 1, "oscillator": 1, "properties": 3,
                "segment": 2, "image": 2, "bench": 3 * (4 if GPU else 3), "report": 1}),
    ("paper", {"culsm": 15, "lammps": 7, "compare": 7, "fields": 7, "oscillator": 1, "properties": 14,
               "bench": 7 * (5 if GPU else 4), "report": 1}),
    ("sweep", {"culsm": 72, "properties": 72, "sweep_table": 1, "report": 1}),
])
def test_dry_runs(name, expected, tmp_path):
    res = snakemake(["-n", "--configfile", str(CONFIGS[name])], tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    counts = job_counts(res.output)
    for rule, n in expected.items():
        assert counts.get(rule, 0) == n, (rule, counts)
    if name != "config":
        assert "segment" not in counts  # no image scene: no segmentation
    if name == "sweep":
        assert "lammps" not in counts and "fields" not in counts  # not asked for


def test_build_rule_without_binary(tmp_path):
    cfg = write_config(tmp_path / "c.yaml", CONFIGS["config"], engine={"build_dir": str(tmp_path / "engine")})
    res = snakemake(["-n", "--configfile", str(cfg)], tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    assert job_counts(res.output).get("build_engine") == 1
    assert str(tmp_path / "engine" / "bin" / "culsm") in res.output


@pytest.mark.parametrize("mutate, message", [
    (lambda c: c["scenes"]["composite"].update(loadin={"axis": "x"}),
     "scenes.composite: Additional properties are not allowed ('loadin' was unexpected)"),
    (lambda c: c["scenes"]["composite"]["loading"].update(strain_rate=-1),
     "scenes.composite.loading.strain_rate: -1 is less than or equal to the minimum of 0"),
    (lambda c: c["scenes"]["bone"]["image"].update(generated="missing"),
     "scenes.bone.image.generated: no image 'missing'"),
    (lambda c: c["scenes"]["elastic"]["analysis"].update(min_fit_r2="high"),
     "scenes.elastic.analysis.min_fit_r2: 'high' is not of type 'number'"),
])
def test_config_error_stops_at_once_naming_the_key(mutate, message, tmp_path):
    cfg = yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8"))
    mutate(cfg)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg), encoding="utf-8")
    res = snakemake(["-n", "--configfile", str(path)], tmp_path)
    assert res.returncode != 0
    assert f"{path}: {message}" in res.output, res.output[-3000:]
    assert "Job stats" not in res.output  # stopped before planning any job


def test_a_bad_sweep_value_is_named_by_its_grid_key(tmp_path):
    cfg = yaml.safe_load(CONFIGS["sweep"].read_text(encoding="utf-8"))
    cfg["sweep"]["grid"]["ks"]["values"] = [1.0e-5, "x"]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    res = snakemake(["-n", "--configfile", str(path)], tmp_path)
    assert res.returncode != 0
    assert f"{path}: sweep.grid.ks: value 'x' for springs.1.K: 'x' is not of type 'number'\n" in res.output, \
        res.output[-3000:]


# --- the full default run (once per session) ------------------------------------------------------

def test_default_run_finishes_within_budget(default_run):
    assert "steps (100%) done" in default_run.result.output
    # the default run is a few minutes on 2 cores; leave room for a busy CI machine
    assert default_run.result.seconds < 600


def test_report_exists_and_numbers_are_within_tolerance(default_run):
    html = (default_run.results / "report" / "report.html").read_text(encoding="utf-8")
    summary = json.loads((default_run.results / "report" / "summary.json").read_text(encoding="utf-8"))
    assert html.startswith("<!DOCTYPE html>") and "data:image/png;base64," in html
    assert "http://" not in html.replace("http://www.w3.org", "")  # self-contained
    checks = {(c["scene"], c["name"]): c for c in summary["checks"]}
    osc = checks[("oscillator", "oscillator_error")]
    assert osc["passed"] and osc["value"] < 1e-3
    energy = checks[("composite", "energy_rel_diff")]
    assert energy["passed"] and energy["value"] < 1e-8  # the twin runs the same protocol, predictor included
    modulus = checks[("elastic", "modulus_ratio")]
    assert modulus["passed"] and abs(modulus["value"] - 1.0) < 0.005
    for name in ("composite", "bone"):  # a composite's modulus between its bounds
        assert checks[(name, "modulus_bounds")]["passed"]
    # the default scenes are quasi-static and every property of theirs is determined
    for name in ("composite", "bone", "elastic"):
        s = summary["scenes"][name]
        assert s["loading"] == "quasistatic" and s["relaxation"]["unconverged_increments"] == 0
        for quantity in ("youngs_modulus", "fit_r2", "fit_intercept", "poissons_ratio", "youngs_modulus_middle",
                         "tensile_strength", "strain_at_peak", "toughness", "failure_strain", "fracture_energy",
                         "fracture_energy_springs"):
            assert s["properties"][quantity] is not None, (name, quantity)
    assert "not determined" not in html
    assert summary["all_checks_passed"]
    for c in checks.values():
        assert f"{c['value']:.4g}" in html  # the report shows the numbers it was judged by
    assert summary["scenes"]["composite"]["backend"] == "cpu"


def test_outputs_skip_what_a_scene_does_not_need(default_run):
    scenes = default_run.results / "scenes"
    assert (scenes / "composite" / "lammps" / "run.json").exists()
    for name in ("oscillator", "bone", "elastic"):
        assert not (scenes / name / "lammps").exists()
    assert not (scenes / "bone" / "fields").exists() and not (scenes / "elastic" / "fields").exists()
    # the elastic scene dumps only for Poisson's ratio (at 0.01): every 10th increment
    steps = sorted(int(f.name.split(".")[1]) for f in (scenes / "elastic" / "culsm" / "dumps").glob("dump.*"))
    assert steps and all(s % 10 == 0 for s in steps)
    bone = json.loads((scenes / "bone" / "properties" / "properties.json").read_text())
    run = json.loads((scenes / "bone" / "culsm" / "run.json").read_text())
    assert run["steps_run"] <= run["steps"] and bone["halted"] == run["halted"]
    header = (scenes / "composite" / "culsm" / "dumps" / "dump.0").read_text().splitlines()[8]
    assert header.split()[2:] == ["id", "type", "x", "y", "sxx", "syy", "sxy"]  # stress for the fields


def test_every_job_has_a_log_and_a_benchmark(default_run):
    logs = default_run.workdir / "logs"
    bench = default_run.workdir / "benchmarks"
    for rule, name in (("culsm", "composite"), ("lammps", "composite"), ("lattice", "bone"),
                       ("segment", "bone"), ("properties", "elastic"), ("oscillator", "oscillator")):
        assert (logs / rule / f"{name}.log").stat().st_size > 0
        assert (bench / rule / f"{name}.tsv").exists()


def test_provenance_records_versions_commit_and_seeds(default_run):
    prov = json.loads((default_run.results / "provenance.json").read_text())
    assert prov["packages"]["snakemake"] and prov["packages"]["numpy"]
    assert prov["culsm"]["version"].startswith("culsm ")
    assert "commit" in prov["git"] and prov["machine"]["cpus"] >= 1
    assert prov["seeds"]["composite"] == {"generator": 1}
    assert prov["seeds"]["bone"] == {"image": 3}
    assert prov["runs"]["composite/lammps"]["ranks"] == 1


def test_snakemake_report(default_run):
    out = default_run.workdir / "snakemake_report.html"
    res = snakemake(["--configfile", str(default_run.config), "--report", str(out)], default_run.workdir)
    assert res.returncode == 0, res.output[-3000:]
    assert out.stat().st_size > 10000


def test_rerun_after_a_finished_run_does_nothing(default_run):
    res = snakemake(["-n", "--configfile", str(default_run.config)], default_run.workdir)
    assert res.returncode == 0
    assert "Nothing to be done" in res.output, res.output[-3000:]


def test_a_rebuilt_engine_reruns_the_culsm_jobs_and_not_the_lammps_ones(default_run):
    binary = default_run.workdir / "culsm"  # this run's engine.binary (a prebuilt engine)
    before, original = binary.stat(), binary.read_bytes()
    # "rebuilt" 1000 s later, with other bytes: a CPU-only build is under Snakemake's 1 MB checksum
    # limit, so a new time stamp alone (same content) would rightly rerun nothing
    binary.write_bytes(original + b"\0")
    os.utime(binary, ns=(before.st_atime_ns, before.st_mtime_ns + 10**12))
    try:
        res = snakemake(["-n", "--configfile", str(default_run.config)], default_run.workdir)
    finally:
        binary.write_bytes(original)
        os.utime(binary, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert res.returncode == 0, res.output[-3000:]
    jobs = planned_jobs(res.output)
    rules = {r for r, _ in jobs}
    assert {"culsm", "compare", "properties", "report"} <= rules, jobs
    assert not rules & {"image", "segment", "lattice", "scene", "lammps"}, jobs
    benched = {w["variant"] for r, w in jobs if r == "bench"}
    assert benched and all(v.startswith("culsm-") for v in benched), benched


def test_changing_one_scenes_input_reruns_only_that_scene(default_run):
    """Last in this module: it changes the run folder."""
    image = default_run.results / "images" / "uniform.png"  # the input of scene 'elastic' only
    image.touch()  # a new time stamp alone: same content, Snakemake's checksum says up to date
    res = snakemake(["-n", "--configfile", str(default_run.config)], default_run.workdir)
    assert "Nothing to be done" in res.output, res.output[-3000:]

    import cv2

    pixels = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
    cv2.imwrite(str(image), pixels, [cv2.IMWRITE_PNG_COMPRESSION, 0])  # new bytes, same picture
    res = snakemake(["-n", "--configfile", str(default_run.config)], default_run.workdir)
    jobs = planned_jobs(res.output)
    per_scene = {w["scene"] for _, w in jobs if "scene" in w}
    assert per_scene == {"elastic"}, jobs
    assert {r for r, w in jobs if "scene" not in w} <= {"bench_table", "provenance", "report", "all"}
    assert {"segment", "lattice", "culsm", "properties"} <= {r for r, _ in jobs}

    res = snakemake(["--configfile", str(default_run.config), "--cores", "2"], default_run.workdir)
    assert res.returncode == 0, res.output[-3000:]
    again = snakemake(["-n", "--configfile", str(default_run.config)], default_run.workdir)
    assert "Nothing to be done" in again.output
