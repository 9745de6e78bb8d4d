"""Fixtures of every test folder: the culsm executable under test.

pyproject.toml puts the repository root on sys.path (``pythonpath``): pytest's prepend import
mode puts this folder there too, where tests/imagemech and tests/img2particle would otherwise
pass for namespace packages and shadow the real ``imagemech`` and ``img2particle``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from imagemech.culsm import CulsmNotFoundError, find_culsm


@pytest.fixture(scope="session")
def culsm_bin() -> Path:
    """$CULSM_BIN, else build/bin/culsm. Missing is a failure, not a skip: CI builds it before
    pytest, and a silently skipped engine test would hide a broken build."""
    try:
        return find_culsm()
    except CulsmNotFoundError as exc:
        pytest.fail(f"{exc}; `make engine` builds build/bin/culsm")
