"""Helpers of the fault tests: a lattice that breaks while it is pulled, culsm runs, and what an
output folder holds (final files by content, and the temporaries a killed run leaves).

Each test reports what it tried with :func:`fault_tally.tally`; tests/faults/conftest.py gathers
the tallies of the whole session into the table of docs/faults.md.
"""

from __future__ import annotations

import re
import resource
import shutil
import signal
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[2]

# The names io/atomic_file.cpp writes before a file is complete: PATH.tmp-PID-N, and
# PATH.tmp-PID-N.pub while publishing a growing file. A killed process leaves them; nothing reads them.
TEMPORARY = re.compile(r"\.tmp-\d+-\d+(\.pub)?$")
# Exit codes culsm documents (culsm_src/README.md); anything else (a signal, an abort) is a crash.
DOCUMENTED_EXITS = frozenset(range(7))
SANITIZER_MARKS = ("AddressSanitizer", "UndefinedBehaviorSanitizer", "runtime error:", "LeakSanitizer")

@dataclass(frozen=True)
class PulledLattice:
    """A triangular lattice (spacing 1, unit masses) held at its left column (type 2) and pulled at
    its right column (type 3) fast enough that springs break within ``steps``: the checkpoints
    then carry broken springs, the state a resume most easily gets wrong."""

    nx: int = 60
    ny: int = 40
    steps: int = 3000
    dt: float = 0.1
    pull: float = 0.01        # right clamp speed; RC = 1.02 breaks after a 2% stretch
    thermo_every: int = 25
    dump_every: int = 300
    restart_every: int = 150

    def write_data(self, path: Path) -> Path:
        j, i = np.divmod(np.arange(self.nx * self.ny), self.nx)
        x = i + 0.5 * (j % 2)
        y = j * np.sqrt(3.0) / 2.0
        types = np.where(i == 0, 2, np.where(i == self.nx - 1, 3, 1))
        pairs = np.array(sorted(cKDTree(np.column_stack([x, y])).query_pairs(1.01)), dtype=np.int64)
        lines = ["culsm fault-test lattice", "",
                 f"{x.size} atoms", f"{len(pairs)} bonds", "3 atom types", "1 bond types", "",
                 f"-1 {self.nx + 1} xlo xhi", f"-1 {y.max() + 1} ylo yhi", "-0.5 0.5 zlo zhi", "",
                 "Masses", "", "1 1", "2 1", "3 1", "", "Atoms # bond", ""]
        lines += [f"{k + 1} 1 {t} {float(xi)!r} {float(yi)!r} 0" for k, (t, xi, yi) in enumerate(zip(types, x, y))]
        lines += ["", "Bonds", ""]
        lines += [f"{k + 1} 1 {a + 1} {b + 1}" for k, (a, b) in enumerate(pairs)]
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return path

    def outputs(self) -> str:
        """The output commands, the same in a fresh and in a resumed script."""
        return (f"thermo {self.thermo_every} thermo.csv\n"
                f"dump dumps/dump.%d {self.dump_every} id type x y vx vy\n"
                f"restart restart.%d {self.restart_every}\n")

    def fresh_script(self, data: str = "lattice.data") -> str:
        return (f"read_data {data}\nbond 1 leb 1 1 1.02\nfix 2 0 0 0\nfix 3 {self.pull} 0 0\n"
                f"{self.outputs()}run {self.dt} {self.steps}\nwrite_data final.data\n")

    def resume_script(self, checkpoint: str) -> str:
        return f"read_restart {checkpoint}\n{self.outputs()}run {self.dt} {self.steps} upto\nwrite_data final.data\n"


def checkpoints(folder: Path) -> list[Path]:
    """The complete checkpoints ``restart.STEP`` in ``folder``, oldest first."""
    found = [p for p in folder.glob("restart.*") if p.suffix[1:].isdigit()]
    return sorted(found, key=lambda p: int(p.suffix[1:]))


@dataclass(frozen=True)
class Reference:
    """An uninterrupted run of ``scene``: every file it wrote, and how long it took."""

    scene: PulledLattice
    folder: Path
    files: dict[str, bytes]
    seconds: float

    def seed_folder(self, dest: Path) -> Path:
        """A fresh folder with the reference's inputs (data file, scripts)."""
        fresh_dir(dest)
        for name in ("lattice.data", "in.fresh"):
            shutil.copy(self.folder / name, dest / name)
        return dest


def file_size_limit(nbytes: int) -> Callable[[], None]:
    """preexec_fn: ``ulimit -f`` with SIGXFSZ ignored, so an oversized write fails with EFBIG
    (and the engine must report it) instead of the signal killing the process."""

    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return apply


def culsm(binary: Path, *args: str, cwd: Path, preexec: Callable[[], None] | None = None,
          timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(binary), "--quiet", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, preexec_fn=preexec, check=False)


def start_culsm(binary: Path, *args: str, cwd: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen([str(binary), "--quiet", *args], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def crashed(returncode: int, stderr: str) -> bool:
    """Died by a signal, left with an undocumented code, or tripped a sanitizer."""
    return returncode not in DOCUMENTED_EXITS or any(m in stderr for m in SANITIZER_MARKS)


def final_files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` by relative path, temporaries left out."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not TEMPORARY.search(p.name)}


def temporaries(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and TEMPORARY.search(p.name))


def is_line_prefix(part: bytes, whole: bytes) -> bool:
    """``part`` is the first lines of ``whole``, each complete (thermo after a kill)."""
    return whole.startswith(part) and (part == b"" or part.endswith(b"\n"))


def sanitized(binary: Path) -> bool:
    """Built with AddressSanitizer (which reserves terabytes of address space: no ``ulimit -v``)."""
    return b"__asan_init" in binary.read_bytes()


def fresh_dir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    (path / "dumps").mkdir(exist_ok=True)
    return path


def own_files(folder: Path, inputs: set[str]) -> dict[str, bytes]:
    """The final files a run produced in ``folder`` (its inputs left out)."""
    return {k: v for k, v in final_files(folder).items() if k not in inputs}
