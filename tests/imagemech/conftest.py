"""Fixtures: small lattices written once per session (the engine, ``culsm_bin``, is tests/conftest.py's)."""

from __future__ import annotations

from pathlib import Path

import pytest

from scenes import write_notched


@pytest.fixture(scope="session")
def notched_data(tmp_path_factory) -> Path:
    return write_notched(tmp_path_factory.mktemp("lattice") / "notched.data")
