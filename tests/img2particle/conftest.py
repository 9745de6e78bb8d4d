"""Shared fixtures: small images on disk, LAMMPS and culsm, a CLI runner."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Callable, Iterator

import cv2
import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]

# tests/conftest.py puts tests/ on sys.path, where this folder would pass for a namespace package
# "img2particle" (the editable install's finder comes after the path finder). A path entry holding
# the real, regular package wins over namespace portions, so put the repository root first.
sys.path.insert(0, str(REPO_ROOT))
if getattr(sys.modules.get("img2particle"), "__file__", "") is None:
    del sys.modules["img2particle"]
sys.path.insert(0, str(Path(__file__).parent))

from i2p_support import disc_image  # noqa: E402

from img2particle.cli import main  # noqa: E402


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


@pytest.fixture(scope="session")
def culsm_binary() -> Path:
    """The engine under test ($CULSM_BIN, else build/bin/culsm); missing is a failure: CI builds it."""
    from imagemech.culsm import CulsmNotFoundError, find_culsm

    try:
        return find_culsm()
    except CulsmNotFoundError as exc:
        pytest.fail(str(exc))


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
