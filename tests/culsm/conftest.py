"""Shared fixtures: the culsm executable under test."""
from __future__ import annotations

from pathlib import Path

import pytest

from imagemech.culsm import CulsmNotFoundError, find_culsm


@pytest.fixture(scope="session")
def culsm_bin() -> Path:
    """$CULSM_BIN, else build/bin/culsm. Missing is an error, not a skip: CI builds it first."""
    try:
        return find_culsm()
    except CulsmNotFoundError as exc:
        pytest.fail(str(exc))
