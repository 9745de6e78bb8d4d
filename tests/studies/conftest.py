"""Fixtures of the studies' tests: the engine (tests/conftest.py's ``culsm_bin``) and its abilities.

A copy private to the session is used, so a rebuild of build/ by someone else during the run
cannot swap it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from imagemech.studies.engine import Capabilities, probe


@pytest.fixture(scope="session")
def culsm_copy(culsm_bin: Path, tmp_path_factory) -> Path:
    dst = tmp_path_factory.mktemp("engine") / "culsm"
    shutil.copy2(culsm_bin, dst)
    return dst


@pytest.fixture(scope="session")
def caps(culsm_copy) -> Capabilities:
    return probe(culsm_copy)
