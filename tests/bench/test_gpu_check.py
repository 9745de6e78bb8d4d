"""bench/gpu_check.sh and its device call, dry-run without a GPU.

A device call costs scarce GPU time and often no machine comes at all, so the script's shell logic
is checked here on every CI run: fake `cmake`, `nvcc` and `nvidia-smi` on PATH, where the fake
cmake "builds" wrappers that run the CPU build of culsm (`--backend cuda` becomes cpu, `--step`
and `--precision` are dropped, the steps of a script file are cut by 100) and log how each was
called. The rates are meaningless; what is checked is which binary and which step every variant
runs, that each FLAGS_NAME build gets its flags and its GPU tests, and what lands in $OUT.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DEVICE_CALL = Path("bench/results/2026-12-18-ninth/device-call.sh")
OUT_FILE_LIMIT = 8  # the device tool returns at most 8 files from $OUT

FAKE_CMAKE = r"""#!/usr/bin/env bash
echo "$*" >>"$FAKE_LOG.cmake"
if [ "$1" = --build ]; then
  mkdir -p "$2/bin" "$2/tests/culsm"
  for b in culsm culsm_cuda_startup culsm_paper_scheme culsm_step_latency; do
    printf '#!/usr/bin/env bash\nexec "%s" "%s" "$0" "$@"\n' "$FAKE_DIR/engine" "$b" >"$2/bin/$b"
    chmod +x "$2/bin/$b"
  done
  printf '#!/usr/bin/env bash\necho "[==========] $0 $*"\necho "[  PASSED  ] 1 test."\n' >"$2/tests/culsm/culsm_tests"
  chmod +x "$2/tests/culsm/culsm_tests"
  exit 0
fi
while [ $# -gt 0 ]; do [ "$1" = -B ] && mkdir -p "$2"; shift; done
"""

# The CPU engine behind every fake binary: it logs "BINARY ARGS" and runs the script on the CPU.
FAKE_ENGINE = r"""#!/usr/bin/env bash
role=$1 self=$2; shift 2
echo "$self $*" >>"$FAKE_LOG.calls"
case $role in
  culsm_cuda_startup) echo "cuda start-up (fake)"; exit 0 ;;
  culsm_step_latency) echo "cluster.sync, 16 blocks x 768 threads (fake)"; exit 0 ;;
  culsm_paper_scheme) echo "Loop time of 1 s on fake for 10 steps with 10 particles: 100 particle-steps/s"; exit 0 ;;
esac
args=()
while [ $# -gt 0 ]; do
  case $1 in
    --step|--precision) shift ;;
    --backend) args+=(--backend cpu); shift ;;
    *) if [ -f "$1" ]; then
         awk '$1 == "run" && NF >= 3 {$3 = int($3 / 100)} {print}' "$1" >"$1.fake"
         args+=("$1.fake")
       else
         args+=("$1")
       fi ;;
  esac
  shift
done
exec "$CULSM_REAL" "${args[@]}"
"""


@pytest.fixture()
def tree(tmp_path: Path, culsm_bin: Path) -> tuple[Path, dict[str, str]]:
    """A copy of what the device call needs, and the environment with the fakes first on PATH."""
    work = tmp_path / "tree"
    for rel in ("bench/gpu_check.sh", "bench/throughput_lattice.py", str(DEVICE_CALL)):
        (work / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, work / rel)
    (work / ".gl/base").mkdir(parents=True)
    (work / ".gl/commit").write_text("tree: test; base: test\n")
    fake = tmp_path / "fake"
    fake.mkdir()
    for name, text in {"cmake": FAKE_CMAKE, "engine": FAKE_ENGINE,
                       "nvcc": "#!/bin/sh\necho 'Cuda compilation tools, release 13.0 (fake)'\n",
                       "nvidia-smi": "#!/bin/sh\necho 'Fake GPU, 80 GiB'\n"}.items():
        (fake / name).write_text(text)
        (fake / name).chmod(0o755)
    env = {k: v for k, v in os.environ.items() if not k.startswith("FLAGS_")}
    env.update(PATH=f"{fake}:{Path(sys.executable).parent}:{env['PATH']}", FAKE_DIR=str(fake),
               FAKE_LOG=str(tmp_path / "log"), CULSM_REAL=str(culsm_bin), OUT=str(tmp_path / "out"),
               TMPDIR=str(tmp_path))
    return work, env


def run(cmd: list[str], work: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=600)


def calls(env: dict[str, str]) -> list[str]:
    return Path(env["FAKE_LOG"] + ".calls").read_text().splitlines()


def test_variants_of_other_builds_run_their_binary_and_step(tree: tuple[Path, dict[str, str]]) -> None:
    work, env = tree
    env.update(BASE=".gl/base", FLAGS_pb256="-DCULSM_PERSISTENT_BLOCK=256", FLAGS_mb4="-DCULSM_FUSED_MIN_BLOCKS=4",
               TESTS="gpu", SIZES="12000:20000", VARIANTS="base-resident resident pb256-resident base mb4 mixed mb4-mixed",
               CADENCE_STEPS="base-resident pb256-resident", CADENCE_SPLIT="setup:cpu", REPEATS="2",
               ENSEMBLE="0", PROFILE="0", MIXED_ERROR="")
    done = run(["bash", "bench/gpu_check.sh"], work, env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]

    cmake = Path(env["FAKE_LOG"] + ".cmake").read_text()
    assert "-B build-gpu-pb256 -DCULSM_CUDA=ON" in cmake and "-DCMAKE_CUDA_FLAGS=-DCULSM_PERSISTENT_BLOCK=256" in cmake
    assert "-DCMAKE_CUDA_FLAGS=-DCULSM_FUSED_MIN_BLOCKS=4" in cmake
    assert "-S .gl/base -B .gl/base/build-gpu" in cmake and "-DBUILD_TESTING=OFF" in cmake

    out = Path(env["OUT"])
    gtest = (out / "gtest.log").read_text()
    for name, flags in (("pb256", "-DCULSM_PERSISTENT_BLOCK=256"), ("mb4", "-DCULSM_FUSED_MIN_BLOCKS=4")):
        assert f"== GPU tests of the {name} build (FLAGS_{name}={flags})" in gtest
        assert f"build-gpu-{name}/tests/culsm/culsm_tests --gtest_filter=*Gpu*" in gtest

    # Each variant of the table and of the cadence on its own build, with its --step.
    lines = calls(env)
    table = [c for c in lines if c.endswith("/in.12000")]
    f64, mixed = "--precision float64", "--step auto --precision mixed"
    expected = {f".gl/base/build-gpu/bin/culsm --backend cuda --step resident {f64}",
                f"build-gpu/bin/culsm --backend cuda --step resident {f64}",
                f"build-gpu-pb256/bin/culsm --backend cuda --step resident {f64}",
                f".gl/base/build-gpu/bin/culsm --backend cuda --step fused {f64}",
                f"build-gpu-mb4/bin/culsm --backend cuda --step fused {f64}",
                f"build-gpu/bin/culsm --backend cuda {mixed}",
                f"build-gpu-mb4/bin/culsm --backend cuda {mixed}"}
    assert {c.rsplit(" ", 1)[0] for c in table} == expected and len(table) == 7
    cadence = [c.rsplit(" ", 1)[0] for c in lines if c.endswith("/in.cadence")]
    assert cadence == [f".gl/base/build-gpu/bin/culsm --backend cuda --step resident {f64} --quiet",
                       f"build-gpu-pb256/bin/culsm --backend cuda --step resident {f64} --quiet"] * 2

    throughput = (out / "throughput.txt").read_text()
    for variant in ("base-resident", "pb256-resident", "mb4", "mb4-mixed"):
        assert any(line.split()[:2] == ["12000", variant] and "Loop time" in line for line in throughput.splitlines())
    end_to_end = (out / "end_to_end.txt").read_text()
    assert end_to_end.count("paper cadence wall (pb256-resident)") == 2
    assert end_to_end.count("paper cadence wall (cpu auto, setup)") == 2
    assert "cluster.sync, 16 blocks x 768 threads (fake)" in end_to_end  # the step's latency links
    assert len(list(out.iterdir())) <= OUT_FILE_LIMIT


def test_minimal_device_call_runs_the_default_builds_gpu_tests_and_the_cadence(
        tree: tuple[Path, dict[str, str]]) -> None:
    work, env = tree
    done = run(["bash", str(DEVICE_CALL)], work, {**env, "LEVEL": "minimal"})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    out = Path(env["OUT"])
    assert "build-gpu/tests/culsm/culsm_tests --gtest_filter=*Gpu*" in (out / "gtest.log").read_text()
    assert not (out / "throughput.txt").exists()  # no table: no sizes, no copy bandwidth
    assert (out / "commit.txt").read_text() == "tree: test; base: test\n"
    assert "gpu_check.sh took" in (out / "summary.txt").read_text()
    cadence = [c for c in calls(env) if c.endswith("/in.cadence")]
    assert [c.rsplit(" ", 1)[0] for c in cadence] == ["build-gpu/bin/culsm --backend cuda --step resident --precision float64 --quiet"]
    assert len(list(out.iterdir())) <= OUT_FILE_LIMIT


def test_device_call_refuses_an_unknown_level(tree: tuple[Path, dict[str, str]]) -> None:
    work, env = tree
    done = run(["bash", str(DEVICE_CALL)], work, {**env, "LEVEL": "fast"})
    assert done.returncode == 2
    assert "LEVEL must be full, short or minimal, not 'fast'" in done.stderr
    assert not Path(env["FAKE_LOG"] + ".cmake").exists()  # refused before anything is built
