"""The command line and the run-time safety features, through the real executable."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

GOOD = Path(__file__).with_name("malformed") / "data" / "good.data"


def culsm(binary: Path, *args: str, cwd: Path | None = None, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(binary), *args], cwd=cwd, input=stdin, capture_output=True, text=True, timeout=120)


def test_version_and_help(culsm_bin: Path) -> None:
    v = culsm(culsm_bin, "--version")
    assert v.returncode == 0 and v.stdout.startswith("culsm ") and "backends: cpu" in v.stdout
    h = culsm(culsm_bin, "--help")
    assert h.returncode == 0 and "--backend auto|cpu|cuda" in h.stdout and "exit codes" in h.stdout


@pytest.mark.parametrize("args", [["--bogus"], ["--backend", "gpu", "x.in"], ["--threads", "0x"], ["a.in", "b.in"],
                                  ["--step", "fast", "x.in"], ["--ensemble", "list", "x.in"], ["--ensemble"],
                                  ["--precision", "half", "x.in"], ["--precision", "mixed", "--step", "two-pass", "x.in"],
                                  ["--lanes", "3", "x.in"], ["--lanes"]])
def test_usage_errors_exit_1(culsm_bin: Path, args: list[str]) -> None:
    res = culsm(culsm_bin, *args)
    assert res.returncode == 1, res.stderr
    assert "see culsm --help" in res.stderr


def test_cuda_backend_without_gpu_is_a_usage_error(culsm_bin: Path, tmp_path: Path) -> None:
    version = culsm(culsm_bin, "--version").stdout
    if "cuda devices:" in version and "cuda devices: 0" not in version:
        pytest.skip("a GPU is present: --backend cuda is valid here (tests/culsm/test_gpu.cpp)")
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nrun 1 10\n")
    res = culsm(culsm_bin, "--backend", "cuda", str(script))
    assert res.returncode == 1
    expected = "no CUDA device is available" if "cuda" in version.split("backends:")[1] else "built without CUDA"
    assert expected in res.stderr, res.stderr


def test_stability_warning_names_the_estimate(culsm_bin: Path, tmp_path: Path) -> None:
    # K = 1e-3, m = 1: the bound is omega_max^2 <= 2 springs * 2 K / m = 4e-3, dt_max = 2/omega = 31.6;
    # the free three-particle chain's top eigenvalue is 3 K / m, so the sharp limit is 36.5148 and
    # DT 37 is refused.
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nrun 30 1\nrun 33 1\nrun 37 1\n")
    res = culsm(culsm_bin, "--quiet", str(script))
    assert res.returncode == 3, res.stderr
    warnings = [line for line in res.stderr.splitlines() if line.startswith("culsm: warning")]
    assert warnings == [f"culsm: warning: {script}:4: DT 33 exceeds the stability estimate 2/omega_max = 31.6228 "
                        "(Gershgorin bound) but is 9.63% below the sharp limit 2/omega_max = 36.5148 (Lanczos, "
                        "3 iterations)"]
    assert res.stderr.splitlines()[-1] == (
        f"culsm: error: {script}:5: run: DT 37 exceeds the stability limit of velocity Verlet, 2/omega_max = 36.5148 "
        "(Lanczos, 3 iterations; Gershgorin bound 2/omega_max = 31.6228): the run is unstable; refused before the "
        "first step")


def test_progress_bar_on_request(culsm_bin: Path, tmp_path: Path) -> None:
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nrun 1 2000\n")
    res = culsm(culsm_bin, "--progress", "--quiet", str(script))
    assert res.returncode == 0
    assert "ETA" in res.stderr and "100.0%" in res.stderr
    silent = culsm(culsm_bin, "--quiet", str(script))
    assert "ETA" not in silent.stderr  # stderr is not a terminal here


def test_halt_failure_stops_a_broken_specimen(culsm_bin: Path, tmp_path: Path) -> None:
    # A chain 1-2-3 with the ends clamped, pulled apart at 1e-3 per step: the springs reach
    # RC = 10.1 (stretch 0.1 each, 0.2 in total) near step 200 and the load drops to zero.
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nfix 1 0 0 0\nfix 2 1e-3 0 0\n"
                      "thermo 10 thermo.csv\nhalt failure 0.5\nrun 1 100000\n")
    res = culsm(culsm_bin, "--quiet", "in.s", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    rows = [line.split(",") for line in (tmp_path / "thermo.csv").read_text().splitlines()[2:]]
    steps = [int(r[0]) for r in rows]
    assert steps[-1] < 1000, "the run went on after the specimen broke"
    assert int(rows[-1][6]) >= 1  # broken count
    assert rows[-1][0] == str(steps[-1])


def test_thermo_is_reported_in_the_table_on_stdout(culsm_bin: Path, tmp_path: Path) -> None:
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nthermo 5\nrun 1 10\n")
    res = culsm(culsm_bin, str(script))
    assert res.returncode == 0
    header = next(line for line in res.stdout.splitlines() if "step" in line and "pe" in line)
    assert header.split()[:3] == ["step", "time", "pe"]
    assert "Loop time of" in res.stdout


def test_ensemble_reports_each_failed_scene_and_exits_with_the_first_code(culsm_bin: Path, tmp_path: Path) -> None:
    # Three scenes: one good, one with a bad line (exit 2), one unstable (exit 3); the good one's
    # thermo must equal its run alone, and the errors come in list order.
    good = f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nfix 1 0 0 0\nfix 2 1e-4 0 0\nthermo 10 {{out}}\nrun 1 200\n"
    (tmp_path / "a.in").write_text(good.format(out="a.csv"))
    (tmp_path / "b.in").write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nmass 7 1\nrun 1 10\n")
    (tmp_path / "c.in").write_text(f"read_data {GOOD}\nbond 1 cut 1e-3 10 10.1\nfix 2 1e-4 0 0\nrun 1e6 100\n")
    (tmp_path / "alone.in").write_text(good.format(out="alone.csv"))
    (tmp_path / "list").write_text("# sweep\na.in\nb.in\n\nc.in\n")
    res = culsm(culsm_bin, "--ensemble", "list", cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    errors = [line for line in res.stderr.splitlines() if line.startswith("culsm: error: scene")]
    assert [e.split()[3].rstrip(":") for e in errors] == ["b.in", "c.in"], res.stderr
    assert "b.in:3:" in errors[0] and "unstable" in errors[1]
    assert culsm(culsm_bin, "--quiet", "alone.in", cwd=tmp_path).returncode == 0
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "alone.csv").read_text()
    missing = culsm(culsm_bin, "--ensemble", "nolist", cwd=tmp_path)
    assert missing.returncode == 2 and "nolist: cannot open ensemble list" in missing.stderr


def test_a_run_refused_at_once_exits_while_cuda_comes_up(culsm_bin: Path, tmp_path: Path) -> None:
    """The CUDA context is created on a thread while the script is read; a script refused within
    milliseconds must still exit (on an H100, before the exit waited for that thread, about half
    of such runs hung in the CUDA runtime's teardown). Without a GPU this runs the same path to
    an immediate driver error, so it passes trivially there; the device run is the real check."""
    script = tmp_path / "in.s"
    script.write_text(f"read_data {GOOD}\nbond 1 leb 1e-3 10 10.1\nrun 37 1\n")
    for _ in range(12):
        res = subprocess.run([str(culsm_bin), "--quiet", str(script)], capture_output=True, text=True, timeout=30)
        assert res.returncode == 3 and "refused before the first step" in res.stderr, res.stderr
