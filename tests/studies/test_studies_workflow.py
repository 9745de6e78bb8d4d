"""The studies as the workflow runs them: config validation and its messages, the studies config
beside the paper's, lint, a dry run of config/studies.yaml, and one run of every study at toy
size through Snakemake (report and summary with every claim checked)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from imagemech.pipeline.config import ConfigError
from imagemech.pipeline.config import validate as validate_config
from imagemech.studies.config import validate

REPO = Path(__file__).resolve().parents[2]
STUDIES = REPO / "config" / "studies.yaml"
SNAKEMAKE = Path(sys.executable).with_name("snakemake")
LATTICE = {"kind": "lattice"}


def snakemake(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    exe = str(SNAKEMAKE) if SNAKEMAKE.exists() else "snakemake"
    return subprocess.run([exe, "-s", str(REPO / "Snakefile"), *args], cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout, check=False)


def test_defaults_are_filled_and_nothing_runs_by_default():
    cfg = validate({}, {})
    assert cfg["run"] == [] and cfg["accuracy"]["refinement"] == 8 and cfg["fig7"]["steps"] == 1000
    assert cfg["accuracy"]["precisions"] == ["float64", "mixed"] and cfg["accuracy"]["backends"] == ["cpu", "cuda"]


@pytest.mark.parametrize("section, scenes, message", [
    ({"accuracy": {"thermo_tim": 1}}, {}, "studies.accuracy: Additional properties are not allowed ('thermo_tim'"),
    ({"run": ["accuracy"], "accuracy": {"scenes": ["nope"]}}, {}, "studies.accuracy.scenes[0]: no scene 'nope'"),
    ({"run": ["fig7"], "fig7": {"scenes": ["osc"]}}, {"osc": {"kind": "oscillator"}},
     "studies.fig7.scenes[0]: 'osc' is not a lattice scene"),
    ({"run": ["accuracy"], "accuracy": {"scenes": []}}, {}, "studies.accuracy.scenes: the study is in studies.run"),
    ({"accuracy": {"cadences": {"odd": 150}}}, {}, "studies.accuracy: cadence odd: 150.0 is not a multiple"),
    ({"accuracy": {"precisions": ["float32"]}}, {}, "studies.accuracy.precisions[0]: 'float32' is not one of"),
    ({"fig7": {"variants": ["lammps-r2-paper10"]}}, {}, "studies.fig7.variants[0]: 'lammps-r2-paper10' does not match"),
    ({"stability": {"scenes": {"s": {"stiffness": {"2-2": 1.0}}}}}, {}, "studies.stability.scenes.s.stiffness: phase 2"),
    ({"run": ["dirft"]}, {}, "studies.run[0]: 'dirft' is not one of"),
])
def test_errors_name_the_key(section, scenes, message):
    with pytest.raises(ConfigError) as err:
        validate(section, scenes)
    assert str(err.value).startswith(message), str(err.value)


def test_the_main_schema_takes_a_studies_section_and_older_configs_unchanged():
    for name in ("config", "paper", "sweep", "studies"):
        cfg = yaml.safe_load((REPO / "config" / f"{name}.yaml").read_text())
        validate_config(cfg)
        assert isinstance(cfg["studies"], dict)
    with pytest.raises(ConfigError, match="studies: 3 is not of type 'object'"):
        validate_config({"studies": 3})


def test_fig7_composites_are_the_papers():
    paper = yaml.safe_load((REPO / "config" / "paper.yaml").read_text())["scenes"]
    studies = yaml.safe_load(STUDIES.read_text())
    names = studies["studies"]["fig7"]["scenes"]
    assert len(names) == 7 and all(studies["scenes"][n] == paper[n] for n in names)
    assert names == yaml.safe_load((REPO / "config" / "paper.yaml").read_text())["bench"]["scenes"]


def test_lint_and_dry_run_of_the_studies_config(tmp_path):
    res = snakemake(["--lint", "--configfile", str(STUDIES)], tmp_path)
    assert res.returncode == 0 and "Congratulations" in res.stdout, res.stdout[-3000:]
    res = snakemake(["studies", "-n", "--configfile", str(STUDIES)], tmp_path)
    assert res.returncode == 0, res.stdout[-3000:]
    counts = dict(re.findall(r"^(study_\w+|studies_report)\s+(\d+)$", res.stdout, re.MULTILINE))
    assert counts == {"study_accuracy": "3", "study_accuracy_table": "1", "study_stability": "1", "study_drift": "2",
                      "study_drift_table": "1", "study_hardcase": "8", "study_hardcases_table": "1",
                      "study_fig7": "7", "study_fig7_table": "1", "study_griffith_plate": "9",
                      "study_griffith_sizes": "1", "study_griffith_table": "1", "study_rate_run": "5",
                      "study_rate_table": "1", "studies_report": "1"}, res.stdout[-2000:]
    assert "lammps " not in res.stdout and "rule culsm:" not in res.stdout  # only the scenes' scene.json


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
    notches: [{{kind: edge, edge: bottom, depth: 30, width: 20}}]
    springs: [{{phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}}]
    loading: {{axis: x, strain_rate: 1.0e-5, final_strain: 0.03}}
studies:
  run: [accuracy, stability, drift, hardcases, fig7]
  accuracy: {{scenes: [small], dt_fractions: [1.4, 0.35, 0.17, 0.085], threads: [1, 2], repeats: 1,
             cadences: {{none: null, paper: 1000}}}}
  stability: {{scenes: {{h: {{nx: 12, ny: 8}}}}}}
  drift: {{nx: 10, ny: 6, steps: 20000, every: 100}}
  hardcases: {{cases: [mass_breaking, contrast_1e4_soft_dt]}}
  fig7: {{scenes: [small], variants: [culsm-cpu-t1, culsm-cuda, lammps-r1-paper4], steps: 200, repeats: 1}}
report: {{title: toy studies}}
"""


def test_every_study_runs_through_the_workflow(tmp_path, culsm_copy):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(TOY.format(binary=culsm_copy))
    res = snakemake(["studies", "--cores", "2", "--configfile", str(cfg)], tmp_path)
    assert res.returncode == 0, res.stdout[-6000:]
    out = tmp_path / "results" / "toy"
    page = (out / "report.html").read_text()
    for section in ("Run time against error", "Stability", "Hard cases", "Fig. 7, measured", "Recommended settings"):
        assert section in page
    summary = json.loads((out / "studies_summary.json").read_text())
    names = [c["name"] for c in summary["checks"]]
    assert any("position error order" in n for n in names) and any("blow-up" in n for n in names)
    assert all(c["passed"] for c in summary["checks"]), summary["checks"]
    fig = summary["fig7"]["table"]
    assert {r["variant"]: r["status"] for r in fig}["culsm-cuda"] in ("ok", "no GPU here")
    for rule in ("accuracy_small", "stability", "fig7_small", "report"):  # every rule logs and is benchmarked
        assert (tmp_path / "logs" / "studies" / f"{rule}.log").is_file()
        assert (tmp_path / "benchmarks" / "studies" / f"{rule}.tsv").is_file()
    again = snakemake(["studies", "-n", "--cores", "2", "--configfile", str(cfg)], tmp_path)
    assert "Nothing to be done" in again.stdout  # a finished study does not rerun
