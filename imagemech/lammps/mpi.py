"""Make the MPI library of the PyPI ``mpich`` wheel loadable, in this process and in children.

``lammps[mpi]`` links ``liblammps.so`` against ``libmpi.so.12``, which the ``mpich`` wheel installs
into ``<prefix>/lib``; that folder is not on the loader's search path, so a plain ``import lammps``
followed by ``lammps.lammps()`` fails with ``libmpi.so.12: cannot open shared object file``.
Two fixes, one per way of running LAMMPS:

* in this process: ``dlopen`` the library once with ``RTLD_GLOBAL`` (:func:`preload_mpi`); the
  loader then resolves ``liblammps.so``'s ``NEEDED libmpi.so.12`` to the already-loaded object;
* in a child process (``mpiexec -n N lmp``): put the folder on ``LD_LIBRARY_PATH`` in the child's
  environment only (:func:`mpi_environment`), never in the user's shell.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import sys
from functools import lru_cache
from pathlib import Path

MPI_SONAME = "libmpi.so.12"


class MPINotFoundError(RuntimeError):
    """The mpich wheel's MPI library or launcher could not be found."""


def _wheel_files(distribution: str) -> list[Path]:
    try:
        files = importlib.metadata.files(distribution) or []
    except importlib.metadata.PackageNotFoundError:
        return []
    return [Path(str(f.locate())).resolve() for f in files]


@lru_cache(maxsize=1)
def mpi_library() -> Path:
    """Path of ``libmpi.so.12``: from the ``mpich`` wheel's file list, else ``sys.prefix/lib``."""
    candidates = [p for p in _wheel_files("mpich") if p.name == MPI_SONAME]
    candidates.append(Path(sys.prefix) / "lib" / MPI_SONAME)
    for path in candidates:
        if path.is_file():
            return path
    raise MPINotFoundError(
        f"{MPI_SONAME} not found in the mpich wheel or {Path(sys.prefix) / 'lib'}; "
        "install lammps[mpi] (which pulls in mpich)"
    )


@lru_cache(maxsize=1)
def mpiexec() -> Path:
    """Path of the mpich wheel's ``mpiexec`` (hydra), matching :func:`mpi_library`."""
    candidates = [p for p in _wheel_files("mpich") if p.name == "mpiexec"]
    candidates.append(Path(sys.prefix) / "bin" / "mpiexec")
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise MPINotFoundError(f"mpiexec of the mpich wheel not found (looked in {Path(sys.prefix) / 'bin'})")


@lru_cache(maxsize=1)
def lmp_executable() -> Path:
    """The ``lmp`` binary shipped inside the ``lammps`` wheel (not the Python entry-point wrapper)."""
    for path in _wheel_files("lammps"):
        if path.name == "lmp" and path.parent.name == "lammps" and os.access(path, os.X_OK):
            return path
    raise MPINotFoundError("the lmp executable of the lammps wheel was not found")


_preloaded: ctypes.CDLL | None = None


def preload_mpi() -> Path:
    """Load ``libmpi.so.12`` into this process with ``RTLD_GLOBAL`` (idempotent); return its path.

    Must run before the first ``lammps.lammps()``; the runners and ``imagemech.lammps.load_lammps`` call it.
    """
    global _preloaded
    path = mpi_library()
    if _preloaded is None:
        _preloaded = ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    return path


def mpi_environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """A copy of ``base`` (default ``os.environ``) with the MPI library folder on LD_LIBRARY_PATH.

    Also pins OpenMP to one thread per rank unless the caller set OMP_NUM_THREADS, so N ranks on
    N cores do not oversubscribe.
    """
    env = dict(os.environ if base is None else base)
    libdir = str(mpi_library().parent)
    parts = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    if libdir not in parts:
        parts.insert(0, libdir)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(parts)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env
