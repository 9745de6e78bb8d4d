"""The workflow on a real Slurm cluster, through the project's profile (profiles/slurm).

tests/slurm/run.sh starts a one-node cluster on localhost and runs this file; anywhere else it
skips. Four Snakemake runs, in this order, each in its own working directory:

  local   tests/slurm/sweep.yaml on this machine (--cores 2), for reference
  slurm   the same sweep with --profile profiles/slurm: every job but the local rules is an
          sbatch job; compared with the local run file by file
  gpu     a copy of the slurm run, its CuLSM jobs forced again with the profile's own
          engine.gpu: present: the node has no GPU, so sbatch refuses the GPU request and the
          plugin reports the command it built
  broken  tests/slurm/broken.yaml: an image scene whose image is not one; its job fails on Slurm

The test-only executor settings: job states from squeue (no slurmdbd; MinJobAge is an hour),
kept Slurm logs of successful jobs, and status checks from 5-8 s on instead of the plugin's 40 s.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
SNAKEMAKE = REPO / ".venv" / "bin" / "snakemake"
PROFILE = REPO / "profiles" / "slurm"
SWEEP = HERE / "sweep.yaml"
BROKEN = HERE / "broken.yaml"

# The Snakefile's localrules that this sweep runs: the only jobs that stay on the submitting side.
LOCAL_RULES = {"all", "provenance", "sweep_table", "report"}
# The jobs of one sweep point with a LAMMPS twin; each must be one Slurm job.
CLUSTER_RULES = {"lattice", "scene", "culsm", "lammps", "properties", "compare"}
SLURM_TEST_ARGS = ["--profile", str(PROFILE), "--slurm-status-command", "squeue",
                   "--slurm-keep-successful-logs"]
# What sbatch says of a GPU request on a cluster that has no GPU (no GresTypes).
NO_GRES = "Invalid generic resource (gres) specification"
SUBMITTED = re.compile(r"Job (\d+) has been submitted with SLURM jobid (\d+) \(log: (\S+)\)\.")
SLURM_LOG = re.compile(r"/rule_(\w+)/([^/]+)/(\d+)\.log$")


def _cluster_problem() -> str | None:
    """Why this cluster cannot run the test, or None."""
    if shutil.which("sbatch") is None or shutil.which("squeue") is None:
        return "Slurm is not installed; tests/slurm/run.sh (as root) installs and starts a test cluster"
    if not os.environ.get("IMAGEMECH_SLURM_WORK"):
        return "no test cluster is running; tests/slurm/run.sh (as root) starts one and runs this test"
    try:
        import snakemake_executor_plugin_slurm  # noqa: F401
    except ImportError:
        return "snakemake-executor-plugin-slurm is not installed in .venv (make setup installs it)"
    out = subprocess.run(["sinfo", "-h", "-n", "localhost", "-o", "%T"], capture_output=True,
                         text=True, timeout=30, check=False)
    if out.stdout.strip() != "idle":
        return f"test node localhost is not idle: {out.stdout.strip() or out.stderr.strip()}"
    return None


@pytest.fixture(scope="module", autouse=True)
def cluster() -> None:
    problem = _cluster_problem()
    if problem is None:
        return
    if os.environ.get("IMAGEMECH_SLURM_REQUIRED") == "1":  # under run.sh: a problem is a failure
        pytest.fail(problem, pytrace=False)
    pytest.skip(problem)


@dataclass(frozen=True)
class Run:
    workdir: Path
    returncode: int
    output: str     # Snakemake's stdout and stderr together, as a user sees them
    seconds: float


@dataclass(frozen=True)
class Submission:
    rule: str
    scene: str
    slurm_id: str
    log: Path


def work_root() -> Path:
    return Path(os.environ["IMAGEMECH_SLURM_WORK"])


def fresh_dir(name: str) -> Path:
    path = work_root() / name
    shutil.rmtree(path, ignore_errors=True)
    path.mkdir(parents=True)
    return path


def polling(seconds: int) -> list[str]:
    """Status checks S s after submission, then 2S + 10, 3S + 30, ... (the plugin adds 10 s each
    time nothing finished, and restarts at S when something did). The plugin's S = 40 s suits a
    busy cluster; here a job takes 10-25 s, so S = 8 catches most at the second check."""
    return ["--seconds-between-status-checks", str(seconds),
            "--slurm-init-seconds-before-status-checks", str(seconds)]


def snakemake(label: str, workdir: Path, args: list[str], timeout_s: int) -> Run:
    cmd = [str(SNAKEMAKE), "--snakefile", str(REPO / "Snakefile"), *args]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=timeout_s, check=False)
    run = Run(workdir, proc.returncode, proc.stdout, time.monotonic() - t0)
    (workdir / "snakemake.out").write_text(f"$ {shlex.join(cmd)}\n{run.output}", encoding="utf-8")
    with open(work_root() / "durations.txt", "a", encoding="utf-8") as fh:
        fh.write(f"{label:6s} {run.seconds:6.1f} s  exit {run.returncode}\n")
    return run


def submissions(output: str) -> list[Submission]:
    """Every job the plugin submitted, as its log lines name them."""
    subs = []
    for _, slurm_id, log in SUBMITTED.findall(output):
        m = SLURM_LOG.search(log)
        assert m and m.group(3) == slurm_id, f"unexpected Slurm log path {log}"
        subs.append(Submission(m.group(1), m.group(2), slurm_id, Path(log)))
    return subs


def slurm_jobs(ids: list[str]) -> dict[str, dict[str, str]]:
    """State, partition and comment of finished or running jobs, as Slurm itself records them."""
    out = subprocess.run(["squeue", "-h", "--states=all", "--jobs", ",".join(ids), "-o", "%i|%T|%P|%k"],
                         capture_output=True, text=True, timeout=30, check=True).stdout
    rows = (line.split("|", 3) for line in out.splitlines())
    return {r[0]: {"state": r[1], "partition": r[2], "comment": r[3]} for r in rows}


def sweep_points() -> list[str]:
    cfg = yaml.safe_load(SWEEP.read_text(encoding="utf-8"))
    (axis, spec), = cfg["sweep"]["grid"].items()
    return [f"{cfg['sweep']['name']}_{axis}{v}" for v in spec["values"]]


def profile() -> dict[str, Any]:
    return yaml.safe_load((PROFILE / "config.yaml").read_text(encoding="utf-8"))


def partition_of(rule: str) -> str:
    p = profile()
    default = p["default-resources"]["slurm_partition"]
    return p.get("set-resources", {}).get(rule, {}).get("slurm_partition", default)


def result_files(results: Path) -> Iterator[Path]:
    """Files of the sweep to compare: everything but Snakemake's markers and the records of when
    and how fast things ran (provenance, report: creation time and wall times; log.lammps:
    LAMMPS's timing breakdown). run.json is compared without its wall time."""
    for path in sorted(results.rglob("*")):
        rel = path.relative_to(results)
        if not path.is_file() or path.name.startswith(".snakemake"):
            continue
        if rel.parts[0] in {"report", "provenance.json"} or path.name == "log.lammps":
            continue
        yield rel


def comparable(path: Path) -> bytes:
    if path.name != "run.json":
        return path.read_bytes()
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc.pop("wall_s")
    return json.dumps(doc, sort_keys=True).encode()


# --- the runs (module fixtures, so each runs once, in the order the tests need them) ------------

SWEEP_DIR = "sweep"   # local and Slurm runs use the same path, so paths inside files agree
# The local and Slurm runs get the same config; only the executor differs. The test node has no
# GPU: engine.gpu absent, as on a CPU-only cluster (it replaces the profile's --config line).
NO_GPU = ["--config", "engine={gpu: absent}"]


@pytest.fixture(scope="module")
def engine_yaml(culsm_bin: Path) -> Path:
    """The prebuilt engine for every run (no build job), as a config file so that the profile's
    own --config line (engine.gpu) still applies where a run passes none. The binary is copied:
    all runs must use the same bytes, even if build/ is rebuilt meanwhile."""
    (work_root() / "durations.txt").unlink(missing_ok=True)
    binary = work_root() / "culsm"
    shutil.copy2(culsm_bin, binary)
    path = work_root() / "engine.yaml"
    path.write_text(yaml.safe_dump({"engine": {"binary": str(binary)}}), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def local_run(engine_yaml: Path) -> Run:
    workdir = fresh_dir(SWEEP_DIR)
    run = snakemake("local", workdir, ["--cores", "2", *NO_GPU, "--configfile", str(SWEEP), str(engine_yaml)],
                    600)
    assert run.returncode == 0, run.output[-3000:]
    moved = work_root() / "local"
    shutil.rmtree(moved, ignore_errors=True)
    workdir.rename(moved)
    return Run(moved, run.returncode, run.output, run.seconds)


@pytest.fixture(scope="module")
def slurm_run(local_run: Run, engine_yaml: Path) -> Run:
    workdir = fresh_dir(SWEEP_DIR)
    run = snakemake("slurm", workdir, [*SLURM_TEST_ARGS, *polling(8), *NO_GPU,
                                       "--configfile", str(SWEEP), str(engine_yaml)], 600)
    assert run.returncode == 0, run.output[-3000:]
    return run


@pytest.fixture(scope="module")
def gpu_run(slurm_run: Run, engine_yaml: Path) -> Run:
    workdir = work_root() / "gpu"
    shutil.rmtree(workdir, ignore_errors=True)
    shutil.copytree(slurm_run.workdir, workdir, symlinks=True)
    # No --config: the profile's own engine.gpu: present makes every CuLSM job request a GPU.
    return snakemake("gpu", workdir, [*SLURM_TEST_ARGS, *polling(5), "--configfile", str(SWEEP),
                                      str(engine_yaml), "--forcerun", "culsm", "--until", "culsm"], 300)


@pytest.fixture(scope="module")
def broken_run(engine_yaml: Path) -> Run:
    workdir = fresh_dir("broken")
    (workdir / "not-an-image.png").write_text("a text file, not a PNG\n", encoding="utf-8")
    # --retries 0: the profile's one retry would only submit the same failing job again. One job
    # of ~12 s alone: polling(5) sees it fail at 20 s, and the run ends one interval (25 s) later.
    return snakemake("broken", workdir, [*SLURM_TEST_ARGS, *polling(5), "--retries", "0", *NO_GPU,
                                         "--configfile", str(BROKEN), str(engine_yaml)], 300)


# --- the checks --------------------------------------------------------------------------------

def test_slurm_sweep_is_bit_for_bit_the_local_one(local_run: Run, slurm_run: Run) -> None:
    local, remote = local_run.workdir / "results", slurm_run.workdir / "results"
    names = list(result_files(local))
    assert names == list(result_files(remote)), "the two runs wrote different files"
    for scene in sweep_points():
        for part in ("culsm/thermo.csv", "culsm/final.data", "lammps/thermo.csv", "lammps/final.data",
                     "properties/properties.json", "compare/compare.json"):
            assert Path("scenes", scene, part) in names, f"{scene}/{part} was not produced"
    differ = [str(n) for n in names if comparable(local / n) != comparable(remote / n)]
    assert not differ, f"Slurm and local results differ in: {', '.join(differ)}"
    assert (remote / "report" / "report.html").is_file()


def test_every_cluster_job_ran_as_a_slurm_job(slurm_run: Run) -> None:
    subs = submissions(slurm_run.output)
    points = sweep_points()
    expected = sorted((rule, scene) for rule in CLUSTER_RULES for scene in points)
    assert sorted((s.rule, s.scene) for s in subs) == expected
    # The CuLSM and LAMMPS jobs in particular: one per sweep point each.
    for rule in ("culsm", "lammps"):
        assert sum(s.rule == rule for s in subs) == len(points) == 2
    local = set(re.findall(r"^localrule (\w+):", slurm_run.output, re.M))
    assert local == LOCAL_RULES, f"jobs run on the submitting machine: {sorted(local)}"

    jobs = slurm_jobs([s.slurm_id for s in subs])
    for s in subs:
        job = jobs[s.slurm_id]
        assert job["state"] == "COMPLETED", (s, job)
        assert job["comment"] == f"rule_{s.rule}_wildcards_{s.scene}", (s, job)
        assert job["partition"] == partition_of(s.rule), (s, job)
        text = s.log.read_text(encoding="utf-8")   # the job step's own Snakemake, inside Slurm
        assert f"rule {s.rule}:" in text and f"wildcards: scene={s.scene}" in text, s.log
        assert "1 of 1 steps (100%) done" in text, s.log


def test_profile_gpu_request_reaches_sbatch(gpu_run: Run) -> None:
    assert gpu_run.returncode != 0, "a GPU job was accepted by a cluster without GPUs"
    assert not submissions(gpu_run.output), "a job was submitted although none can run here"
    calls = re.findall(r"sbatch call:\s*\n\s*(sbatch .+)", gpu_run.output)
    tries = Counter(a[a.index("--comment") + 1] for a in map(shlex.split, calls))
    # Every CuLSM job, and nothing else, was tried: once, and again for each of the profile's retries.
    attempts = 1 + profile()["retries"]
    assert tries == {f"rule_culsm_wildcards_{p}": attempts for p in sweep_points()}, calls
    assert NO_GRES in gpu_run.output   # sbatch itself read the request and refused it
    account = profile()["default-resources"]["slurm_account"]
    for args in map(shlex.split, calls):
        assert "--gpus=1" in args, args
        assert args[args.index("-p") + 1] == partition_of("culsm") == "gpu", args
        assert args[args.index("-A") + 1] == account, args
        assert not any(a.startswith("--ntasks") for a in args), args   # GPU jobs: no task geometry
        assert "--cpus-per-task=1" in args, args


def test_failed_slurm_job_is_reported_with_its_logs(broken_run: Run) -> None:
    assert broken_run.returncode != 0
    (sub,) = submissions(broken_run.output)
    assert (sub.rule, sub.scene) == ("segment", "broken")
    assert slurm_jobs([sub.slurm_id])[sub.slurm_id]["state"] == "FAILED"
    error = broken_run.output[broken_run.output.index("Error in rule segment:"):]
    rule_log = "logs/segment/broken.log"
    assert f"log: {rule_log}, {sub.log} (check log file(s) for error details)" in error, error[:2000]
    assert f"SLURM-job '{sub.slurm_id}' failed" in error
    assert "not a readable image" in (broken_run.workdir / rule_log).read_text(encoding="utf-8")
    assert "Error in rule segment:" in sub.log.read_text(encoding="utf-8")   # the job's own account
