"""Run a LAMMPS input in this process (one rank) or on N MPI ranks with the wheel's mpiexec."""

from __future__ import annotations

import contextlib
import re
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from imagemech.lammps.mpi import lmp_executable, mpi_environment, mpiexec, preload_mpi


class LammpsError(RuntimeError):
    """LAMMPS stopped with an error; the message carries the log path and LAMMPS' ERROR line."""


@dataclass(frozen=True)
class LammpsRun:
    """What a finished run left behind."""

    input_path: Path
    log_path: Path
    nranks: int
    wall_s: float
    version: str


_ERROR = re.compile(r"^(ERROR.*)$", re.MULTILINE)


def _first_error(*texts: str) -> str:
    for text in texts:
        m = _ERROR.search(text)
        if m:
            return m.group(1).strip()
    return ""


def _version_from_log(log: Path) -> str:
    try:
        with log.open(encoding="utf-8", errors="replace") as fh:
            first = fh.readline()
    except OSError:
        return ""
    m = re.match(r"LAMMPS \((.*)\)", first.strip())
    return m.group(1) if m else ""


def _write_input(input_text: str, workdir: Path, name: str) -> Path:
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / name
    path.write_text(input_text, encoding="utf-8")
    return path


def run_inprocess(input_text: str, workdir: Path | str, *, name: str = "in.lammps",
                  log_name: str = "log.lammps") -> LammpsRun:
    """Run ``input_text`` with the LAMMPS Python module on one rank, with ``workdir`` as cwd.

    The input is also written to ``workdir/name`` so the run can be repeated with ``lmp -in``.
    """
    workdir = Path(workdir).resolve()
    input_path = _write_input(input_text, workdir, name)
    log_path = workdir / log_name
    preload_mpi()
    import lammps  # after preload_mpi: liblammps.so needs libmpi.so.12 resolved

    t0 = time.perf_counter()
    with contextlib.chdir(workdir):
        lmp = lammps.lammps(cmdargs=["-log", str(log_path), "-screen", "none", "-nocite"])
        try:
            version = str(lmp.version())
            lmp.file(str(input_path))
        except Exception as exc:  # the lammps module raises a generic Exception subclass
            raise LammpsError(f"{log_path}: " + " | ".join(str(exc).split("\n")).strip()) from exc
        finally:
            lmp.close()
    wall = time.perf_counter() - t0
    return LammpsRun(input_path, log_path, 1, wall, _version_from_log(log_path) or version)


def run_mpi(input_text: str, workdir: Path | str, nranks: int, *, name: str = "in.lammps",
            log_name: str = "log.lammps", timeout_s: float | None = None,
            omp_threads: int = 1) -> LammpsRun:
    """Run ``input_text`` as ``mpiexec -n nranks lmp -in name`` in ``workdir``.

    The MPI library folder is put on LD_LIBRARY_PATH of the child only.  ``wall_s`` includes the
    MPI start-up (about 0.05 s); for timings read ``Loop time`` from the log instead.
    """
    if nranks < 1:
        raise ValueError(f"nranks must be >= 1, got {nranks}")
    workdir = Path(workdir).resolve()
    input_path = _write_input(input_text, workdir, name)
    log_path = workdir / log_name
    env = mpi_environment()
    env["OMP_NUM_THREADS"] = str(omp_threads)
    # Hydra's fork launcher: inside a Slurm job hydra would otherwise start its proxies with srun,
    # which hangs in a job step (tests/slurm); ranks of one run share one node anyway.
    cmd = [str(mpiexec()), "-launcher", "fork", "-n", str(nranks), str(lmp_executable()), "-in", input_path.name,
           "-log", log_path.name, "-screen", "none", "-nocite"]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True,
                              timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired as exc:
        raise LammpsError(f"{log_path}: timed out after {timeout_s} s: {' '.join(cmd)}") from exc
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        log_text = log_path.read_text(errors="replace") if log_path.exists() else ""
        err = _first_error(log_text, proc.stdout, proc.stderr) or proc.stderr.strip()[-500:]
        raise LammpsError(f"{log_path}: exit code {proc.returncode}: {err}")
    return LammpsRun(input_path, log_path, nranks, wall, _version_from_log(log_path))


def run(input_text: str, workdir: Path | str, nranks: int = 1, **kwargs) -> LammpsRun:
    """One rank in this process (no launcher start-up), more ranks through :func:`run_mpi`."""
    if nranks == 1 and not kwargs.get("timeout_s"):
        kwargs.pop("timeout_s", None)
        kwargs.pop("omp_threads", None)
        return run_inprocess(input_text, workdir, **kwargs)
    return run_mpi(input_text, workdir, nranks, **kwargs)


