"""Fixtures of the studies' tests: the engine (tests fail, not skip, without it) and its abilities.

CI builds build/bin/culsm before pytest (or CULSM_BIN points at a build); a copy private to the
session is used, so a rebuild of build/ by someone else during the run cannot swap it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from imagemech.culsm import CulsmNotFoundError, find_culsm
from imagemech.studies.engine import Capabilities, probe


@pytest.fixture(scope="session")
def culsm_copy(tmp_path_factory) -> Path:
    try:
        src = find_culsm()
    except CulsmNotFoundError as exc:
        pytest.fail(f"{exc}; build it with: make engine")
    dst = tmp_path_factory.mktemp("engine") / "culsm"
    shutil.copy2(src, dst)
    return dst


@pytest.fixture(scope="session")
def caps(culsm_copy) -> Capabilities:
    return probe(culsm_copy)
