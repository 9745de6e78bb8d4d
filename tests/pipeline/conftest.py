"""Fixtures of the workflow tests: one full run of the default config per test session.

The full run (``default_run``) happens once, in a temporary folder, with the default config plus
two overrides: the CPU backend, and ``engine.binary`` pointing at a private copy of the engine
(``culsm_bin``: ``$CULSM_BIN`` or ``build/bin/culsm``, which CI builds before pytest), so the run
neither rebuilds nor depends on a build folder that others may be changing. The build rule itself
is covered by a dry run (``test_build_rule_without_binary``).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from pipeline_support import CONFIGS, SmkResult, snakemake, write_config


@dataclass
class DefaultRun:
    workdir: Path
    config: Path
    results: Path
    result: SmkResult


@pytest.fixture(scope="session")
def default_run(culsm_bin: Path, tmp_path_factory) -> DefaultRun:
    work = tmp_path_factory.mktemp("default_run")
    binary = work / "culsm"
    shutil.copy(culsm_bin, binary)  # fresh mtime, private to this session
    cfg = write_config(work / "config.yaml", CONFIGS["config"], engine={"binary": str(binary), "backend": "cpu"})
    result = snakemake(["--configfile", str(cfg), "--cores", "2"], work)
    if result.returncode != 0:
        pytest.fail(f"default workflow run failed (exit {result.returncode}):\n{result.output[-6000:]}")
    return DefaultRun(work, cfg, work / "results" / "default", result)
