"""Shared fixtures: small images on disk, LAMMPS, a CLI runner (culsm: tests/conftest.py)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Iterator

import cv2
import pytest

from i2p_support import disc_image

from img2particle.cli import main


@pytest.fixture(scope="session")
def lammps_module() -> Any:
    """The PyPI LAMMPS module, with its MPI library preloaded (it cannot find it alone)."""
    from imagemech.lammps.mpi import preload_mpi

    preload_mpi()
    import lammps

    return lammps


@pytest.fixture
def make_lammps(lammps_module: Any) -> Iterator[Callable[[], Any]]:
    instances: list[Any] = []

    def factory() -> Any:
        lmp = lammps_module.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        instances.append(lmp)
        return lmp

    yield factory
    for lmp in instances:
        lmp.close()


@pytest.fixture
def disc_png(tmp_path: Path) -> Path:
    path = tmp_path / "discs.png"
    cv2.imwrite(str(path), disc_image())
    return path


@pytest.fixture
def run_cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., tuple[int, str]]:
    """Run the CLI in-process; returns (exit code, stderr)."""

    def runner(*args: str | os.PathLike[str]) -> tuple[int, str]:
        try:
            code = main([os.fspath(a) for a in args])
        except SystemExit as exc:  # argparse usage errors and --help
            code = int(exc.code or 0)
        return code, capsys.readouterr().err

    return runner
