"""Writes that fail for lack of space: a per-file size limit (``ulimit -f``, EFBIG) at sizes that
stop the run in its thermo CSV, a dump, a checkpoint or the final data file, and a small tmpfs
(ENOSPC) where the mount namespace allows one. Each run must stop with exit code 4 and one line
naming the file and the errno text, leave no temporary behind, and leave under final names only
files that the unlimited run wrote identically (the thermo CSV: a prefix of its rows)."""

from __future__ import annotations

import math
import random
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import (Reference, crashed, culsm, file_size_limit, is_line_prefix, own_files,
                            temporaries)

INPUTS = {"lattice.data", "in.fresh", "in.thermo"}
ERROR = re.compile(r"^culsm: error: (?P<path>\S+): (write failed|cannot create|cannot rename to final name): "
                   r"(?P<errno>.+)$")
SEEDS = range(4)


def thermo_only(ref: Reference) -> str:
    """The reference script without dumps and checkpoints: the limit then falls on the thermo CSV
    or the final data file."""
    return "".join(ln for ln in ref.scene.fresh_script().splitlines(keepends=True)
                   if not ln.startswith(("dump ", "restart ")))


def check(folder: Path, ref: Reference, res: subprocess.CompletedProcess[str], errno_text: str) -> list[str]:
    """What is wrong with a run that ran out of space ([] when nothing)."""
    problems = []
    lines = res.stderr.strip().splitlines()
    m = ERROR.match(lines[-1]) if lines else None
    if res.returncode != 4 or m is None or m["errno"] != errno_text:
        problems.append(f"exit {res.returncode}, stderr {res.stderr.strip()[-300:]!r}")
    for name, data in own_files(folder, INPUTS).items():
        want = ref.files.get(name)
        if want is None or not (is_line_prefix(data, want) if name == "thermo.csv" else data == want):
            problems.append(f"{name}: not what the unlimited run wrote (truncated?)")
    if temporaries(folder):
        problems.append(f"temporaries left: {temporaries(folder)}")
    return problems


@pytest.mark.parametrize("seed", SEEDS)
def test_file_size_limit_fails_cleanly(seed: int, culsm_bin: Path, reference: Reference, tmp_path: Path,
                                       record_property: RecordProperty) -> None:
    rng = random.Random(seed)
    work = reference.seed_folder(tmp_path / "run")
    (work / "in.thermo").write_text(thermo_only(reference), encoding="utf-8")
    largest = {"in.fresh": max(len(v) for v in reference.files.values()),
               "in.thermo": len(reference.files["final.data"])}
    problems, crashes, cases = [], 0, 0
    for script in ("in.fresh", "in.thermo"):
        # Log-uniform from one thermo row to just below the largest file: every output kind is hit.
        limit = int(2 ** rng.uniform(9, math.log2(largest[script] - 4096)))
        for p in list(work.rglob("*")):  # outputs of the previous case
            if p.is_file() and p.name not in INPUTS | {"lattice.data"}:
                p.unlink()
        res = culsm(culsm_bin, "--threads", "1", script, cwd=work, preexec=file_size_limit(limit))
        cases += 1
        crashes += crashed(res.returncode, res.stderr)
        problems += [f"{script}, ulimit -f {limit} bytes: {p}" for p in check(work, reference, res, "File too large")]
    tally(record_property, "disk full",
          "`ulimit -f` (EFBIG) at a random size, so the write that fails is a thermo row, a dump, "
          "a checkpoint or the final data file", cases=cases, crashes=crashes, data_lost=len(problems))
    assert not problems, "\n".join(problems)


def mount_namespace() -> tuple[list[str], str]:
    """The unshare(1) command that can mount a tmpfs here (root: a mount namespace; others: with a
    user namespace too), or [] and why none can."""
    if shutil.which("unshare") is None:
        return [], "no unshare(1)"
    why = ""
    for cmd in (["unshare", "--mount"], ["unshare", "--user", "--map-root-user", "--mount"]):
        probe = subprocess.run([*cmd, "sh", "-c", "mount -t tmpfs -o size=64k none /mnt"], capture_output=True,
                               text=True, check=False)
        if probe.returncode == 0:
            return cmd, ""
        why = probe.stderr.strip()[:80]
    return [], f"no mount namespace ({why})"


TMPFS_KIB = (420, 900, 2600, 7000)  # from during the first dump to well into the checkpoints


def test_full_tmpfs_fails_cleanly(culsm_bin: Path, reference: Reference, tmp_path: Path,
                                  record_property: RecordProperty) -> None:
    tried = ("a tmpfs of 0.4-7 MB (ENOSPC) mounted in a private mount namespace, holding the inputs "
             "and every output")
    unshare, why_not = mount_namespace()
    if not unshare:
        tally(record_property, "disk full (tmpfs)", tried, cases=0, skipped=why_not)
        pytest.skip(why_not)
    src = reference.seed_folder(tmp_path / "inputs")
    problems, crashes = [], 0
    for kib in TMPFS_KIB:
        out = tmp_path / f"tmpfs{kib}"
        out.mkdir()
        # The tmpfs exists only inside the namespace: run there, then copy what it holds out.
        script = ('mount -t tmpfs -o size="$1"k none "$2" && cp "$3"/lattice.data "$3"/in.fresh "$2"/ && '
                  'mkdir "$2"/dumps && cd "$2" && "$4" --quiet --threads 1 in.fresh 2>"$5"/stderr; '
                  'echo $? >"$5"/rc; cp -a "$2"/. "$5"/')
        mnt = tmp_path / "mnt"
        mnt.mkdir(exist_ok=True)
        subprocess.run([*unshare, "sh", "-c", script, "sh", str(kib), str(mnt), str(src), str(culsm_bin), str(out)],
                       check=True, timeout=120)
        rc, stderr = int((out / "rc").read_text()), (out / "stderr").read_text()
        for name in ("rc", "stderr"):
            (out / name).unlink()
        crashes += crashed(rc, stderr)
        res = subprocess.CompletedProcess([], rc, "", stderr)
        problems += [f"tmpfs of {kib} KiB: {p}" for p in check(out, reference, res, "No space left on device")]
    tally(record_property, "disk full (tmpfs)", tried, cases=len(TMPFS_KIB), crashes=crashes, data_lost=len(problems))
    assert not problems, "\n".join(problems)
