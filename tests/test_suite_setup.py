"""The test suite's own set-up: the packages it imports, and the one engine fixture."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import imagemech
import img2particle

REPO = Path(__file__).resolve().parents[1]
FOLDERS_RUNNING_THE_ENGINE = {"bench", "culsm", "faults", "imagemech", "img2particle", "pipeline", "slurm", "studies"}


def test_the_packages_are_not_shadowed_by_the_test_folders() -> None:
    # tests/ is on sys.path; without the repository root before it, tests/imagemech would be
    # imported as a namespace package "imagemech" (no __file__).
    assert imagemech.__file__ == str(REPO / "imagemech" / "__init__.py")
    assert img2particle.__file__ == str(REPO / "img2particle" / "__init__.py")


def test_every_folder_gets_the_engine_from_one_fixture() -> None:
    """``culsm_bin`` ($CULSM_BIN, else build/bin/culsm) is defined once, in tests/conftest.py,
    and is the engine of every folder whose tests run it."""
    out = subprocess.run([sys.executable, "-m", "pytest", "--fixtures-per-test", "-q", "-p", "no:cacheprovider", "tests"],
                         cwd=REPO, capture_output=True, text=True, timeout=300, check=True).stdout
    users: set[str] = set()
    for block in out.split("-- fixtures used by ")[1:]:
        test_file = re.search(r"\((tests/[^:]+):\d+\)", block)
        defined = set(re.findall(r"^culsm_bin -- (\S+):\d+$", block, re.M))
        assert defined <= {"tests/conftest.py"}, f"{test_file and test_file[1]}: culsm_bin from {defined}"
        if defined and test_file:
            users.add(test_file[1].split("/")[1])
    assert users == FOLDERS_RUNNING_THE_ENGINE
