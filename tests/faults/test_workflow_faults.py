"""The workflow under faults, with the project's Snakefile and a two-point sweep: a second run in
the same folder is refused by Snakemake's lock while the first runs; the first is then killed
(SIGKILL to Snakemake and all its jobs, as a lost node does) while one scene's CuLSM job is in the
engine and the other scene is finished. Snakemake must then refuse the killed job's outputs as
incomplete, and ``--unlock`` + ``--rerun-incomplete`` must finish the sweep without recomputing
the finished scene."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from fault_tally import RecordProperty, tally
from faults_support import REPO

from imagemech.io.thermo import read_culsm_thermo

SNAKEMAKE = Path(sys.executable).with_name("snakemake")
SCENES = ("grid_seed0", "grid_seed1")
RESULTS = "results/sweep"


def sweep_config(binary: Path) -> dict[str, object]:
    """Two small notched composites; ~25000 steps, so the engine runs long enough to be caught."""
    return {
        "results": RESULTS,
        "engine": {"backend": "cpu", "threads": 1, "max_threads": 1, "binary": str(binary)},
        "scenes": {}, "bench": {"scenes": []},
        "sweep": {"name": "grid",
                  "base": {"description": "fault-test sweep point",
                           "generator": {"name": "poisson-composite",
                                         "params": {"lx": 300, "ly": 150, "radius": 15, "area_fraction": 0.2,
                                                    "seed": 0}},
                           "lattice": {"kind": "triangular", "spacing": 10},
                           "loading": {"axis": "x", "strain_rate": 2.0e-6, "final_strain": 0.05},
                           "thermo_every": 100},
                  "grid": {"seed": {"path": "generator.params.seed", "values": [0, 1]}}},
    }


def run_json(work: Path, scene: str) -> Path:
    return work / RESULTS / "scenes" / scene / "culsm" / "run.json"


def smk(work: Path, *args: str) -> list[str]:
    return [str(SNAKEMAKE), "-s", str(REPO / "Snakefile"), "--configfile", str(work / "config.yaml"), *args]


def finish(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300,
                          check=False)


def descendants(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids = [int(k) for k in (task / "children").read_text().split()]
        except OSError:
            continue
        for kid in kids:
            out += [kid, *descendants(kid)]
    return out


def kill_everything(proc: subprocess.Popen[str]) -> None:
    """SIGKILL to Snakemake and every process it started, as a lost node or a cancelled batch job
    does. They are stopped first, until no new one appears, so none can start another meanwhile."""
    stopped: list[int] = []
    while new := [p for p in [proc.pid, *descendants(proc.pid)] if p not in stopped]:
        for pid in new:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGSTOP)
        stopped += new
    for pid in stopped:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    proc.wait()


def working_in(folder: Path) -> list[int]:
    """Processes whose working directory is under ``folder``."""
    found = []
    for cwd in Path("/proc").glob("[0-9]*/cwd"):
        with contextlib.suppress(OSError):
            if Path(os.readlink(cwd)).is_relative_to(folder):
                found.append(int(cwd.parent.name))
    return found


def jobs_run(log: str, rule: str) -> list[str]:
    """The scenes of the ``rule`` jobs a Snakemake log reports as started."""
    scenes, current = [], None
    for line in log.splitlines():
        if line.strip().endswith(":") and line.split()[0] in ("rule", "localrule"):
            current = line.split()[1].rstrip(":")
        elif current == rule and line.strip().startswith("wildcards:"):
            scenes.append(line.split("scene=")[1].split(",")[0].strip())
            current = None
    return scenes


def culsm_in_engine(work: Path, scene: str) -> bool:
    """The scene's engine has started writing (its thermo temporary exists)."""
    return any((work / RESULTS / "scenes" / scene / "culsm").glob("thermo.csv.tmp-*"))


@pytest.mark.skipif(not SNAKEMAKE.exists(), reason="no snakemake next to this Python")
def test_killed_sweep_resumes_without_recomputing(culsm_bin: Path, tmp_path: Path,
                                                  record_property: RecordProperty) -> None:
    work = tmp_path
    binary = work / "culsm"
    shutil.copy(culsm_bin, binary)  # a fixed mtime: the resumed run must not see a newer engine
    (work / "config.yaml").write_text(yaml.safe_dump(sweep_config(binary)), encoding="utf-8")
    targets = [str(run_json(work, s).relative_to(work)) for s in SCENES]
    problems: list[str] = []
    second: subprocess.Popen[str] | None = None
    finished = killed = ""
    with open(work / "first.log", "w", encoding="utf-8") as log:
        first = subprocess.Popen(smk(work, "--cores", "1", *targets), cwd=work, stdout=log, stderr=subprocess.STDOUT,
                                 text=True)
        deadline = time.monotonic() + 240
        while first.poll() is None and time.monotonic() < deadline:
            locks = work / ".snakemake" / "locks"
            if second is None and locks.is_dir() and any(locks.iterdir()):
                # --rerun-incomplete, so that only the lock can stop it from redoing the running jobs.
                second = subprocess.Popen(smk(work, "--cores", "1", "--rerun-incomplete", *targets), cwd=work,
                                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            done = [s for s in SCENES if run_json(work, s).is_file()]
            running = [s for s in SCENES if s not in done and culsm_in_engine(work, s)]
            if done and running:
                finished, killed = done[0], running[0]
                break
            time.sleep(0.01)
        kill_everything(first)
    first_log = (work / "first.log").read_text()
    assert killed, f"never caught one scene finished and the other in the engine:\n{first_log[-3000:]}"
    assert second is not None
    lock_out, _ = second.communicate(timeout=300)
    assert not working_in(work), "processes of the killed run are still at work"
    locked = second.returncode != 0 and "LockException" in lock_out
    tally(record_property, "workflow lock", "a second `snakemake --rerun-incomplete` in the folder of a running one",
          cases=1, crashes=0, data_lost=0 if locked else 1)
    if not locked:
        problems.append(f"second run not refused by the lock (exit {second.returncode}):\n{lock_out[-2000:]}")

    before = {p: (p.read_bytes(), p.stat().st_mtime_ns)
              for p in (work / RESULTS / "scenes" / finished).rglob("*") if p.is_file()}
    plain = finish(smk(work, "--cores", "1", *targets), work)
    incomplete = plain.stdout.split("Incomplete files:")[-1] if "IncompleteFilesException" in plain.stdout else ""
    if f"scenes/{killed}/culsm/" not in incomplete or f"scenes/{finished}/" in incomplete:
        problems.append(f"the killed job's outputs were not refused as incomplete:\n{plain.stdout[-2000:]}")
    unlock = finish(smk(work, "--unlock"), work)
    resumed = finish(smk(work, "--cores", "1", "--rerun-incomplete", *targets), work)
    if unlock.returncode != 0 or resumed.returncode != 0:
        problems.append(f"unlock/rerun failed:\n{unlock.stdout[-1500:]}\n{resumed.stdout[-3000:]}")
    if jobs_run(resumed.stdout, "culsm") != [killed]:
        problems.append(f"culsm jobs rerun: {jobs_run(resumed.stdout, 'culsm')}, expected only {killed}")
    after = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in before}
    if after != before:
        problems.append(f"the finished scene {finished} was rewritten")
    thermo = read_culsm_thermo(work / RESULTS / "scenes" / killed / "culsm" / "thermo.csv")
    steps = json.loads(run_json(work, killed).read_text())["steps"]
    if int(thermo["step"].iloc[-1]) != steps:
        problems.append(f"the resumed scene's thermo ends at step {thermo['step'].iloc[-1]} of {steps}")
    tally(record_property, "killed workflow",
          "SIGKILL to Snakemake and its jobs while a sweep scene is in the engine; `--unlock`, "
          "`--rerun-incomplete`", cases=1, crashes=0, data_lost=len(problems) - (not locked))
    assert not problems, "\n\n".join(problems)
