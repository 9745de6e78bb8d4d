"""Locate and run the CuLSM engine; its exit codes (culsm_src/README.md) become exceptions.

Binary lookup: ``$CULSM_BIN``, else ``build/bin/culsm`` in the repository that holds this package.
"""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from imagemech.io.thermo import read_culsm_thermo
from imagemech.scene import Scene, to_culsm_script

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BINARY = REPO_ROOT / "build" / "bin" / "culsm"


class CulsmError(RuntimeError):
    """CuLSM failed; ``exit_code`` and ``stderr`` keep the details."""

    exit_code: int = -1

    def __init__(self, message: str, exit_code: int, stderr: str = "") -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.stderr = stderr


class CulsmNotFoundError(CulsmError):
    """No culsm binary at $CULSM_BIN or build/bin/culsm."""


class CulsmUsageError(CulsmError):
    """Exit code 1: bad command line."""


class CulsmInputError(CulsmError):
    """Exit code 2: a malformed script or data file (``FILE:LINE: message``)."""


class CulsmInstabilityError(CulsmError):
    """Exit code 3: DT above the sharp stability limit (refused before the first step), or a
    blow-up during the run (non-finite or runaway state; step and particle id in the message)."""


class CulsmIOError(CulsmError):
    """Exit code 4: a file could not be read or written."""


class CulsmResourceError(CulsmError):
    """Exit code 5: the scene does not fit in memory."""


class CulsmTimeoutError(CulsmError):
    """The run exceeded the caller's time limit and was killed."""


EXIT_CODES: dict[int, type[CulsmError]] = {
    1: CulsmUsageError, 2: CulsmInputError, 3: CulsmInstabilityError, 4: CulsmIOError,
    5: CulsmResourceError,
}


def find_culsm() -> Path:
    """The culsm executable: ``$CULSM_BIN`` if set (it must exist), else ``build/bin/culsm``."""
    env = os.environ.get("CULSM_BIN")
    path = Path(env).resolve() if env else DEFAULT_BINARY
    if not (path.is_file() and os.access(path, os.X_OK)):
        where = f"$CULSM_BIN={env}" if env else str(DEFAULT_BINARY)
        raise CulsmNotFoundError(f"culsm executable not found at {where} (build it, or set CULSM_BIN)", -1)
    return path


@dataclass(frozen=True)
class CulsmRun:
    script_path: Path
    workdir: Path
    stdout: str
    stderr: str
    wall_s: float
    binary: Path


def run_culsm(script_text: str, workdir: Path | str, *, name: str = "in.culsm",
              backend: str = "cpu", threads: int | None = None, timeout_s: float | None = None,
              binary: Path | None = None, quiet: bool = True, extra_args: Sequence[str] = (),
              env: Mapping[str, str] | None = None) -> CulsmRun:
    """Write ``script_text`` to ``workdir/name`` and run ``culsm [--quiet] ... name`` in ``workdir``.

    ``quiet=False`` keeps the thermo table and the per-run "Loop time" lines in ``stdout``;
    ``extra_args`` go before the script name; ``env`` replaces the environment (default: inherited).
    """
    exe = Path(binary).resolve() if binary is not None else find_culsm()
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    script = workdir / name
    script.write_text(script_text, encoding="utf-8")
    cmd = [str(exe), *(["--quiet"] if quiet else []), "--backend", backend]
    if threads is not None:
        cmd += ["--threads", str(threads)]
    cmd += [*extra_args, script.name]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout_s,
                              check=False, env=None if env is None else dict(env))
    except subprocess.TimeoutExpired as exc:
        raise CulsmTimeoutError(f"{script}: culsm did not finish within {timeout_s} s", -1) from exc
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        cls = EXIT_CODES.get(proc.returncode, CulsmError)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and "warning" not in ln]
        detail = lines[-1].strip() if lines else "(no message)"
        raise cls(f"culsm exit code {proc.returncode}: {detail}", proc.returncode, proc.stderr)
    return CulsmRun(script, workdir, proc.stdout, proc.stderr, wall, exe)


def culsm_version(binary: Path | None = None) -> str:
    """First line of ``culsm --version``, e.g. ``culsm 0.1.0 (commit 5a6737366d4e)``."""
    exe = Path(binary).resolve() if binary is not None else find_culsm()
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=False, timeout=30)
    return out.stdout.splitlines()[0].strip() if out.stdout else ""


@dataclass(frozen=True)
class CulsmSceneResult:
    run: CulsmRun
    thermo: pd.DataFrame | None


def run_culsm_scene(scene: Scene, workdir: Path | str, **kwargs) -> CulsmSceneResult:
    """Run ``scene`` with CuLSM in ``workdir``; returns the parsed thermo CSV (if any)."""
    res = run_culsm(to_culsm_script(scene), workdir, **kwargs)
    thermo = read_culsm_thermo(res.workdir / scene.thermo_file) if scene.thermo_every else None
    return CulsmSceneResult(res, thermo)
