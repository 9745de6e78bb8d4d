"""imagemech.culsm: locating the binary, and exit codes mapped to exceptions.

The mapping tests use stand-in executables (shell scripts) so they run without the engine; the
test against the real engine's input errors needs the built binary.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from imagemech import culsm
from imagemech.culsm import (CulsmError, CulsmInputError, CulsmInstabilityError, CulsmIOError,
                             CulsmNotFoundError, CulsmResourceError, CulsmTimeoutError, CulsmUsageError,
                             find_culsm, run_culsm)


def _fake(tmp_path: Path, body: str) -> Path:
    exe = tmp_path / "fake-culsm"
    exe.write_text("#!/bin/sh\n" + body + "\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def test_env_variable_wins_and_must_point_to_an_executable(tmp_path, monkeypatch):
    exe = _fake(tmp_path, "exit 0")
    monkeypatch.setenv("CULSM_BIN", str(exe))
    assert find_culsm() == exe
    monkeypatch.setenv("CULSM_BIN", str(tmp_path / "missing"))
    with pytest.raises(CulsmNotFoundError, match="CULSM_BIN"):
        find_culsm()


def test_default_location_is_build_bin_of_the_repository(monkeypatch):
    monkeypatch.delenv("CULSM_BIN", raising=False)
    assert culsm.DEFAULT_BINARY == culsm.REPO_ROOT / "build" / "bin" / "culsm"
    assert (culsm.REPO_ROOT / "imagemech" / "culsm.py").is_file()


@pytest.mark.parametrize("code,exc", [(1, CulsmUsageError), (2, CulsmInputError), (3, CulsmInstabilityError),
                                      (4, CulsmIOError), (5, CulsmResourceError), (9, CulsmError)])
def test_exit_codes_become_exceptions_with_the_last_stderr_line(tmp_path, code, exc):
    exe = _fake(tmp_path, f'echo "culsm: warning: ignore me" >&2; echo "in.culsm:3: boom {code}" >&2; exit {code}')
    with pytest.raises(exc) as err:
        run_culsm("run 1 1\n", tmp_path / "w", binary=exe)
    assert err.value.exit_code == code
    assert str(err.value) == f"culsm exit code {code}: in.culsm:3: boom {code}"


def test_script_is_written_and_run_in_the_workdir(tmp_path):
    exe = _fake(tmp_path, 'pwd; echo "$@"; for a; do last=$a; done; cat "$last"')
    res = run_culsm("mass 1 1.0\n", tmp_path / "w", binary=exe, threads=2)
    lines = res.stdout.splitlines()
    assert lines[0] == str((tmp_path / "w").resolve())
    assert lines[1] == "--quiet --backend cpu --threads 2 in.culsm"
    assert lines[2] == "mass 1 1.0"


def test_timeout(tmp_path):
    exe = _fake(tmp_path, "sleep 5")
    with pytest.raises(CulsmTimeoutError, match="within 0.2 s"):
        run_culsm("", tmp_path / "w", binary=exe, timeout_s=0.2)


def test_real_engine_reports_file_line_and_exit_code_2(tmp_path, culsm_bin, notched_data):
    script = f"read_data {notched_data}\nbond 1 leb 1.0 1.0 0.5\nrun 0.05 10\n"
    with pytest.raises(CulsmInputError) as err:
        run_culsm(script, tmp_path, binary=culsm_bin)
    assert err.value.exit_code == 2
    assert "in.culsm:2:" in str(err.value)


def test_real_engine_missing_data_file_is_an_input_or_io_error(tmp_path, culsm_bin):
    with pytest.raises((CulsmInputError, CulsmIOError)) as err:
        run_culsm("read_data nope.data\n", tmp_path, binary=culsm_bin)
    assert "nope.data" in str(err.value)
    assert os.path.exists(tmp_path / "in.culsm")


def test_run_culsm_verbose_passes_arguments_and_environment(tmp_path, culsm_bin, notched_data):
    # quiet=False keeps the Loop time line; extra_args reach the engine; env replaces the environment.
    import os

    script = f"read_data {notched_data}\nbond 1 leb 1 1 1.5\nbond 2 leb 1 1 1.5\nbond 3 cut 1 1 1.5\nrun 0.05 5\n"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    res = run_culsm(script, tmp_path, binary=culsm_bin, quiet=False, extra_args=["--progress"], env=env)
    assert "Loop time of" in res.stdout
    assert "ETA" in res.stderr
