"""The malformed-input corpus: every case fails with its documented exit code and message, writes
nothing, and trips no sanitizer. Run it against the ASan/UBSan build with CULSM_BIN=build-asan/bin/culsm
(the Makefile's `test` target does)."""
from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

CORPUS = Path(__file__).with_name("malformed")
SANITIZER_MARKS = ("AddressSanitizer", "UndefinedBehaviorSanitizer", "runtime error:", "LeakSanitizer")


@dataclass(frozen=True)
class Case:
    name: str
    exit_code: int
    error: str | None  # the whole message after "culsm: error: "
    contains: str | None


def load_case(path: Path) -> Case:
    fields: dict[str, str] = {}
    for line in path.read_text().splitlines():
        if line.startswith("# expect-"):
            key, _, value = line[len("# expect-"):].partition(":")
            fields[key.strip()] = value.strip()
    assert "exit" in fields, f"{path.name}: no '# expect-exit:' line"
    return Case(path.name, int(fields["exit"]), fields.get("error"), fields.get("error-contains"))


CASES = sorted(CORPUS.glob("*.in"))


def run(culsm: Path, cwd: Path, args: list[str], stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    return subprocess.run([str(culsm), "--quiet", *args], cwd=cwd, input=stdin, capture_output=True, text=True,
                          timeout=120, env=env)


@pytest.fixture
def corpus_copy(tmp_path: Path) -> Path:
    work = tmp_path / "corpus"
    shutil.copytree(CORPUS, work)
    (work / "out").mkdir()
    return work


def test_corpus_is_large_enough() -> None:
    assert len(CASES) >= 20


def test_baseline_scene_is_valid(culsm_bin: Path, corpus_copy: Path) -> None:
    # Each data case is good.data with one defect, so good.data itself must run.
    (corpus_copy / "ok.in").write_text("read_data data/good.data\nbond 1 leb 1e-3 10 10.1\nthermo 5 out/t.csv\nrun 1 10\n")
    res = run(culsm_bin, corpus_copy, ["ok.in"])
    assert res.returncode == 0, res.stderr
    assert (corpus_copy / "out" / "t.csv").is_file()


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_malformed_input(culsm_bin: Path, corpus_copy: Path, path: Path) -> None:
    case = load_case(path)
    before = {p.relative_to(corpus_copy) for p in corpus_copy.rglob("*")}
    res = run(culsm_bin, corpus_copy, [case.name])
    for mark in SANITIZER_MARKS:
        assert mark not in res.stderr, res.stderr
    assert res.returncode == case.exit_code, res.stderr
    lines = res.stderr.strip().splitlines()
    assert lines, "no message on stderr"
    message = lines[-1]
    assert message.startswith("culsm: error: "), message
    if case.error is not None:
        assert message == "culsm: error: " + case.error
    if case.contains is not None:
        assert case.contains in message
    # Nothing half-written: no new file at all, outputs and temporaries alike, except the
    # thermo of the unstable case, which is complete up to the last finite step.
    after = {p.relative_to(corpus_copy) for p in corpus_copy.rglob("*")} - before
    allowed = {Path("out/thermo.csv")} if case.exit_code == 3 else set()
    assert after <= allowed, sorted(map(str, after))


def test_script_on_stdin_names_stdin(culsm_bin: Path, corpus_copy: Path) -> None:
    res = run(culsm_bin, corpus_copy, [], stdin="read_data data/good.data\nfrobnicate\n")
    assert res.returncode == 2
    assert res.stderr.strip().splitlines()[-1] == "culsm: error: <stdin>:2: unknown command 'frobnicate'"
