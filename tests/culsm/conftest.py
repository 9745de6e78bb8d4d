"""Shared fixtures: the culsm executable under test."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def culsm_bin() -> Path:
    """$CULSM_BIN, else build/bin/culsm. Missing is an error, not a skip: CI builds it first."""
    path = Path(os.environ.get("CULSM_BIN", REPO / "build" / "bin" / "culsm")).resolve()
    if not path.is_file():
        pytest.fail(f"culsm executable not found at {path}: build it (make engine) or set CULSM_BIN")
    return path
