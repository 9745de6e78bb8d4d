"""SIGKILL at random moments of a run, each time resumed from a checkpoint, until the run
completes: its final outputs (thermo CSV, every dump, every checkpoint, the final data file) must
be byte for byte those of the uninterrupted run, and after every kill each file under its final
name must be one the uninterrupted run also wrote (the thermo CSV: a prefix of its rows)."""

from __future__ import annotations

import random
import subprocess
import time
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import (Reference, checkpoints, crashed, is_line_prefix, own_files, start_culsm,
                            temporaries)

SEEDS = range(6)
KILLS_PER_SEED = 3
INPUTS = {"lattice.data", "in.fresh", "in.resume"}
# Kill points stop this many steps short of the end, so that the run is still alive when the
# poller sees the target row (25 steps between rows take ~3 ms here, the poll period is 0.5 ms).
END_MARGIN = 300


def last_row_step(folder: Path, pid: int) -> int | None:
    """The step of the last complete row of the thermo CSV that process ``pid`` is writing (None
    before its first row)."""
    try:
        data = next(folder.glob(f"thermo.csv.tmp-{pid}-*[0-9]")).read_bytes()
    except (StopIteration, FileNotFoundError):
        return None
    rows = data[: data.rfind(b"\n")].rsplit(b"\n", 1)[-1]
    head = rows.split(b",", 1)[0]
    return int(head) if head.isdigit() else None


def kill_at_step(proc: subprocess.Popen[bytes], folder: Path, step: int | None, rng: random.Random) -> bool:
    """SIGKILL once the run has written its thermo row of ``step`` (None: during start-up), a
    random 0-4 ms later, so that kills land in steps, dumps and checkpoint writes alike.
    False when the run ended first."""
    while proc.poll() is None:
        seen = last_row_step(folder, proc.pid)
        if step is None or (seen is not None and seen >= step):
            time.sleep(rng.uniform(0.0, 0.004 if step is not None else 0.01))
            proc.kill()
            proc.communicate()
            return True
        time.sleep(0.0005)
    return False


def damaged(folder: Path, ref: Reference) -> list[str]:
    """Final-named files that the uninterrupted run did not write exactly so."""
    bad = []
    for name, data in own_files(folder, INPUTS).items():
        want = ref.files.get(name)
        ok = want is not None and (is_line_prefix(data, want) if name == "thermo.csv" else data == want)
        if not ok:
            bad.append(name)
    return bad


@pytest.mark.parametrize("seed", SEEDS)
def test_killed_run_resumes_to_the_uninterrupted_bits(seed: int, culsm_bin: Path, reference: Reference,
                                                     tmp_path: Path, record_property: RecordProperty) -> None:
    rng = random.Random(seed)
    work = reference.seed_folder(tmp_path / "run")
    crashes, lost = 0, 0
    problems: list[str] = []
    for attempt in range(KILLS_PER_SEED + 1):
        done = checkpoints(work)
        script = "in.fresh"
        if done:
            # Mostly the newest checkpoint; sometimes an older one, so that the thermo CSV on disk
            # has rows past it that the resumed run must drop and write again.
            chosen = done[-1] if len(done) == 1 or rng.random() < 0.75 else rng.choice(done[:-1])
            (work / "in.resume").write_text(reference.scene.resume_script(chosen.name), encoding="utf-8")
            script = "in.resume"
        proc = start_culsm(culsm_bin, "--threads", "1", script, cwd=work)
        if attempt < KILLS_PER_SEED:
            first = int(chosen.suffix[1:]) + 1 if done else 1
            last = reference.scene.steps - END_MARGIN
            target = rng.randint(first, last) if first <= last and rng.random() < 0.9 else None
            if not kill_at_step(proc, work, target, rng):
                err = proc.stderr.read().decode() if proc.stderr else ""
                crashes += crashed(proc.returncode, err)
                problems.append(f"attempt {attempt}: ended (exit {proc.returncode}) before its kill point "
                                f"(step {target}): {err[-300:]}")
        else:
            _, err = proc.communicate(timeout=120)
            if proc.returncode != 0:
                problems.append(f"last attempt ({script}): exit {proc.returncode}: {err.decode()[-500:]}")
                crashes += crashed(proc.returncode, err.decode())
        bad = damaged(work, reference)
        if bad:
            lost += 1
            problems.append(f"after attempt {attempt} ({script}): wrong or truncated under final names: {bad}")
    final = own_files(work, INPUTS)
    if final != reference.files:
        lost += 1
        differ = sorted(k for k in set(final) | set(reference.files) if final.get(k) != reference.files.get(k))
        problems.append(f"final outputs differ from the uninterrupted run: {differ}")
    tally(record_property, "kill and resume",
          "SIGKILL at a random moment of the run, resumed from the newest or an older checkpoint "
          "(`read_restart`, `run N upto`); final thermo, dumps, checkpoints and data file compared byte for byte",
          cases=KILLS_PER_SEED, crashes=crashes, data_lost=lost)
    assert not problems, "\n".join(problems)
    # What the kills leave: only temporaries, never under a final name.
    assert all(".tmp-" in t for t in temporaries(work))
