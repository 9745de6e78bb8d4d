"""Scenes that cannot fit in memory are refused before their arrays exist: exit code 5 and one line
with what the scene needs and what is available, nothing written. Host memory is limited with
``ulimit -v`` (RLIMIT_AS), set on the waiting process just before it reads its script so the
margin above its own start-up footprint is exact; the GPU side runs the engine's GPU test where a
GPU is present."""

from __future__ import annotations

import re
import resource
import subprocess
import time
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import PulledLattice, crashed, culsm, final_files, sanitized

MIB = 1 << 20
MESSAGE = re.compile(r"^culsm: error: (?P<what>.+) needs at least (?P<need>\d+) MiB of host memory, "
                     r"(?P<avail>\d+) MiB are available \((?P<limit>[^)]+)\)$")
CATEGORY, TRIED = "memory", ("scenes larger than `ulimit -v` allows: a data file header (2e9 atoms and bonds), "
                             "a checkpoint (50k particles under half its need); a run with room to spare")
# A particle and a spring of the host state (System: id, type, x, v, f; ends, type, K, R0, code):
# what any estimate of a scene's memory must at least count.
STATE_PARTICLE, STATE_SPRING = 8 + 4 + 9 * 8, 3 * 4 + 3 * 8


def run_with_address_space(binary: Path, cwd: Path, script: str, extra: int) -> subprocess.CompletedProcess[str]:
    """Runs ``script`` (fed on stdin) with RLIMIT_AS = the address space culsm holds while it
    waits for its script, plus ``extra`` bytes."""
    # The CPU backend: these are host-memory tests, and the CUDA runtime reserves more address
    # space at its start than the limits here leave.
    proc = subprocess.Popen([str(binary), "--quiet", "--backend", "cpu", "--threads", "1"], cwd=cwd,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    status = Path(f"/proc/{proc.pid}/status")
    deadline = time.monotonic() + 10
    while "State:\tS" not in status.read_text() and time.monotonic() < deadline:  # blocked reading stdin
        time.sleep(0.005)
    vm = int(re.search(r"VmSize:\s+(\d+) kB", status.read_text())[1]) * 1024  # type: ignore[index]
    resource.prlimit(proc.pid, resource.RLIMIT_AS, (vm + extra, resource.RLIM_INFINITY))
    out, err = proc.communicate(script, timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def refusal(res: subprocess.CompletedProcess[str]) -> re.Match[str] | None:
    lines = res.stderr.strip().splitlines()
    return MESSAGE.match(lines[-1]) if res.returncode == 5 and lines else None


@pytest.fixture
def host_limits_apply(culsm_bin: Path, record_property: RecordProperty) -> None:
    if sanitized(culsm_bin):
        why = "AddressSanitizer build (it reserves terabytes of address space)"
        tally(record_property, CATEGORY, TRIED, cases=0, skipped=why)
        pytest.skip(why)


@pytest.mark.usefixtures("host_limits_apply")
def test_data_file_too_large_for_the_limit(culsm_bin: Path, tmp_path: Path, record_property: RecordProperty) -> None:
    n = 2_000_000_000
    (tmp_path / "big.data").write_text(f"big\n\n{n} atoms\n{n} bonds\n1 atom types\n1 bond types\n\n0 1 xlo xhi\n"
                                       "0 1 ylo yhi\n0 1 zlo zhi\n\nMasses\n\n1 1\n\nAtoms\n\n1 1 1 0 0 0\n")
    res = run_with_address_space(culsm_bin, tmp_path, "thermo 10 t.csv\nread_data big.data\nrun 1 1\n", 1024 * MIB)
    m = refusal(res)
    ok = (m is not None and m["what"] == f"big.data: a scene of {n} atoms and {n} bonds"
          and int(m["need"]) * MIB >= n * (STATE_PARTICLE + STATE_SPRING) and int(m["avail"]) <= 1024
          and set(final_files(tmp_path)) == {"big.data"})
    tally(record_property, CATEGORY, TRIED, cases=1, crashes=crashed(res.returncode, res.stderr), data_lost=0)
    assert ok, res.stderr


@pytest.mark.usefixtures("host_limits_apply")
def test_checkpoint_too_large_for_the_limit(culsm_bin: Path, tmp_path: Path, record_property: RecordProperty) -> None:
    scene = PulledLattice(nx=250, ny=200)
    scene.write_data(tmp_path / "lattice.data")
    (tmp_path / "in.make").write_text("read_data lattice.data\nbond 1 leb 1 1 1.02\nrestart ck.%d 1\nrun 0.1 1\n")
    made = culsm(culsm_bin, "--backend", "cpu", "--threads", "1", "in.make", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    size = (tmp_path / "ck.1").stat().st_size
    resume = "read_restart ck.1\nthermo 1 t.csv\nrun 0.1 2 upto\n"
    # Half of the state's own size: it cannot fit, whatever the estimate adds.
    tight = run_with_address_space(culsm_bin, tmp_path, resume, size // 2)
    m = refusal(tight)
    need = int(m["need"]) * MIB if m else 0
    refused = (m is not None and m["what"].startswith("ck.1: a checkpoint of 50000 particles and ")
               and size - MIB <= need <= 4 * size and int(m["avail"]) * MIB <= size // 2
               and not (tmp_path / "t.csv").exists())
    # Room for the estimate and for the run itself (OpenMP thread stack and heap arenas).
    roomy = run_with_address_space(culsm_bin, tmp_path, resume, 4 * need + 512 * MIB)
    tally(record_property, CATEGORY, TRIED, cases=2,
          crashes=crashed(tight.returncode, tight.stderr) + crashed(roomy.returncode, roomy.stderr), data_lost=0)
    assert refused, tight.stderr
    assert roomy.returncode == 0 and (tmp_path / "t.csv").is_file(), roomy.stderr


def test_scene_too_large_for_the_gpu(culsm_bin: Path, record_property: RecordProperty) -> None:
    tried = "a lattice after all but 48 MiB of the GPU is taken (tests/culsm/test_gpu.cpp)"
    version = subprocess.run([str(culsm_bin), "--version"], capture_output=True, text=True, check=True).stdout
    gtest = culsm_bin.parents[1] / "tests" / "culsm" / "culsm_tests"
    devices = re.search(r"cuda devices: (\d+)", version)
    why = ("culsm built without CUDA" if "cuda" not in version.split("backends:")[1] else
           "no CUDA device" if not devices or devices[1] == "0" else
           None if gtest.is_file() else f"no {gtest}")
    if why:
        tally(record_property, "memory (GPU)", tried, cases=0, skipped=why)
        pytest.skip(why)
    res = subprocess.run([str(gtest), "--gtest_filter=Gpu.SceneThatDoesNotFitIsRefusedBeforeAllocating"],
                         capture_output=True, text=True, timeout=300, check=False)
    tally(record_property, "memory (GPU)", tried, cases=1, crashes=int(res.returncode not in (0, 1)), data_lost=0)
    assert res.returncode == 0 and "[  PASSED  ] 1 test" in res.stdout, res.stdout[-3000:]
