"""Fixtures: small lattices written once per session, and the CuLSM binary.

Tests that need the engine fail (they do not skip) when it is missing: CI builds build/bin/culsm
before pytest, and a silently skipped engine comparison would hide a broken build.  Point
CULSM_BIN at another build to test it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from scenes import write_notched  # noqa: E402

from imagemech.culsm import CulsmNotFoundError, find_culsm  # noqa: E402


@pytest.fixture(scope="session")
def notched_data(tmp_path_factory) -> Path:
    return write_notched(tmp_path_factory.mktemp("lattice") / "notched.data")


@pytest.fixture(scope="session")
def culsm_binary() -> Path:
    try:
        return find_culsm()
    except CulsmNotFoundError as exc:
        pytest.fail(f"{exc}; build it with: cmake -S . -B build -DCULSM_CUDA=OFF && cmake --build build")
