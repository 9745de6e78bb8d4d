"""Two culsm processes writing the same output names in one folder: the reference run and a
smaller lattice started a little later, which overtakes it, so each writes some of the files
last. Both must succeed, and every file must be, byte for byte, the whole output of one of them,
never a mix or a part."""

from __future__ import annotations

import random
import time
from dataclasses import replace
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import (PulledLattice, Reference, crashed, culsm, fresh_dir, own_files, start_culsm,
                            temporaries)

ROUNDS = 4
INPUTS = {"lattice.data", "other.data", "in.fresh", "in.other"}


def other_scene(ref: Reference) -> PulledLattice:
    """A quarter of the reference lattice (about four times faster), same outputs."""
    return replace(ref.scene, nx=ref.scene.nx // 2, ny=ref.scene.ny // 2)


@pytest.fixture(scope="module")
def other(reference: Reference, culsm_bin: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    """The files of the other scene, written alone."""
    folder = fresh_dir(tmp_path_factory.mktemp("other"))
    other_scene(reference).write_data(folder / "other.data")
    (folder / "in.other").write_text(other_scene(reference).fresh_script("other.data"), encoding="utf-8")
    res = culsm(culsm_bin, "--threads", "1", "in.other", cwd=folder)
    assert res.returncode == 0, res.stderr
    return own_files(folder, INPUTS)


def test_two_writers_of_the_same_outputs_never_mix(culsm_bin: Path, reference: Reference, other: dict[str, bytes],
                                                    tmp_path: Path, record_property: RecordProperty) -> None:
    assert set(other) == set(reference.files)
    differ = {k for k in other if other[k] != reference.files[k]}
    assert differ == set(other)  # every file tells which run wrote it
    rng = random.Random(8)
    problems, crashes, mixed_rounds = [], 0, 0
    for rnd in range(ROUNDS):
        work = reference.seed_folder(tmp_path / f"round{rnd}")
        other_scene(reference).write_data(work / "other.data")
        (work / "in.other").write_text(other_scene(reference).fresh_script("other.data"), encoding="utf-8")
        a = start_culsm(culsm_bin, "--threads", "1", "in.fresh", cwd=work)
        time.sleep(rng.uniform(0.05, 0.3) * reference.seconds)
        b = start_culsm(culsm_bin, "--threads", "1", "in.other", cwd=work)
        for proc in (a, b):
            _, err = proc.communicate(timeout=120)
            crashes += crashed(proc.returncode, err.decode())
            if proc.returncode != 0:
                problems.append(f"round {rnd}: exit {proc.returncode}: {err.decode()[-300:]}")
        files = own_files(work, INPUTS)
        if set(files) != set(reference.files):
            problems.append(f"round {rnd}: files {sorted(set(files) ^ set(reference.files))} missing or extra")
        mixed = [k for k, v in files.items() if v not in (reference.files.get(k), other.get(k))]
        if mixed:
            problems.append(f"round {rnd}: neither run's version: {mixed}")
        mixed_rounds += 0 < sum(v == other.get(k) for k, v in files.items()) < len(files)
        if temporaries(work):
            problems.append(f"round {rnd}: temporaries left: {temporaries(work)}")
    tally(record_property, "concurrent writers",
          "two culsm runs with different loading writing the same thermo, dump, checkpoint and data file names "
          "in one folder; every file must be one run's whole version", cases=ROUNDS, crashes=crashes,
          data_lost=len(problems))
    assert not problems, "\n".join(problems)
    assert mixed_rounds > 0, "one run wrote every file last in every round: the writers did not overlap"
