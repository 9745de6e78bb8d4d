"""LAMMPS text dumps (as written by LAMMPS ``dump custom`` and by CuLSM) into numpy.

Own reader: exact (correctly rounded, so dumps written with shortest round-trip decimals read
back to the engines' doubles; OVITO's importer is up to 2 ulp off), ``FILE:LINE:`` errors, and
plain arrays; ASE drops columns it does not know (the stress columns).  Speed on a 60,000-atom,
14-column frame: 0.2 s, OVITO 0.1 s, ASE 0.4 s.  The tests check it against OVITO's importer
and ASE on dumps of both engines.
"""

from __future__ import annotations

import glob
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from imagemech.io.errors import InputFormatError


@dataclass(frozen=True)
class DumpFrame:
    """One dump snapshot; rows sorted by atom id."""

    step: int
    box: np.ndarray              # (3, 2) lo, hi
    boundary: tuple[str, ...]    # e.g. ('ss', 'ss', 'pp')
    columns: tuple[str, ...]
    values: np.ndarray           # (N, ncol) float64
    source: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"{self.source}: dump has no column '{name}' (has {', '.join(self.columns)})") from None

    def has(self, *names: str) -> bool:
        return all(n in self.columns for n in names)

    @property
    def ids(self) -> np.ndarray:
        return self["id"].astype(np.int64)

    @property
    def types(self) -> np.ndarray:
        return self["type"].astype(np.int64)

    def array(self, *names: str) -> np.ndarray:
        """Columns stacked as (N, len(names)), e.g. ``frame.array('x', 'y', 'z')``."""
        return np.column_stack([self[n] for n in names])

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) x, y, z; (N, 2) for a dump of a 2D scene written without the z column."""
        return self.array("x", "y", "z") if self.has("z") else self.array("x", "y")

    @property
    def natoms(self) -> int:
        return int(self.values.shape[0])


def _parse_frame(path: Path, lines: list[str], first_line: int) -> tuple[DumpFrame, int]:
    """Parse one frame starting at ``lines[0] == 'ITEM: TIMESTEP'``; return it and lines used."""

    def need(k: int, what: str) -> str:
        if k >= len(lines):
            raise InputFormatError(path, first_line + k, f"file ends inside a frame: expected {what}")
        return lines[k]

    try:
        step = int(need(1, "the timestep"))
    except ValueError:
        raise InputFormatError(path, first_line + 1, f"timestep '{lines[1].strip()}' is not an integer") from None
    if not need(2, "ITEM: NUMBER OF ATOMS").startswith("ITEM: NUMBER OF ATOMS"):
        raise InputFormatError(path, first_line + 2, f"expected 'ITEM: NUMBER OF ATOMS', got '{lines[2].strip()}'")
    try:
        natoms = int(need(3, "the atom count"))
    except ValueError:
        raise InputFormatError(path, first_line + 3, f"atom count '{lines[3].strip()}' is not an integer") from None
    head = need(4, "ITEM: BOX BOUNDS")
    if not head.startswith("ITEM: BOX BOUNDS"):
        raise InputFormatError(path, first_line + 4, f"expected 'ITEM: BOX BOUNDS', got '{head.strip()}'")
    boundary = tuple(head.split()[3:])
    if any(b in ("xy", "xz", "yz") for b in boundary):
        raise InputFormatError(path, first_line + 4, "triclinic boxes are not supported")
    box = np.zeros((3, 2))
    for a in range(3):
        parts = need(5 + a, "box bounds").split()
        try:
            box[a] = float(parts[0]), float(parts[1])
        except (ValueError, IndexError):
            raise InputFormatError(path, first_line + 5 + a, f"bad box bounds '{lines[5 + a].strip()}'") from None
    atoms_head = need(8, "ITEM: ATOMS")
    if not atoms_head.startswith("ITEM: ATOMS"):
        raise InputFormatError(path, first_line + 8, f"expected 'ITEM: ATOMS', got '{atoms_head.strip()}'")
    columns = tuple(atoms_head.split()[2:])
    if not columns:
        raise InputFormatError(path, first_line + 8, "ITEM: ATOMS lists no columns")
    body = lines[9:9 + natoms]
    if len(body) < natoms:
        raise InputFormatError(path, first_line + 9 + len(body),
                               f"frame at step {step} has {len(body)} atom lines, header says {natoms}")
    values = _fast_table(body, len(columns))
    if values is None:
        _diagnose(path, body, first_line + 9, len(columns))
        raise InputFormatError(path, first_line + 9, "atom lines are not a table of numbers")
    if "id" in columns:
        values = values[np.argsort(values[:, columns.index("id")], kind="stable")]
    return DumpFrame(step, box, boundary, columns, values, str(path)), 9 + natoms


def _fast_table(body: list[str], ncols: int) -> np.ndarray | None:
    """(N, ncols) float64 via pandas' C parser (correctly rounded, ~4x numpy's string path);
    None if the text is not a clean table, for :func:`_diagnose` to name the bad line."""
    if not body:
        return np.zeros((0, ncols))
    try:
        df = pd.read_csv(io.StringIO("\n".join(body)), sep=r"\s+", header=None, dtype=np.float64,
                         engine="c", na_filter=False)
    except (ValueError, pd.errors.ParserError):
        return None
    if df.shape != (len(body), ncols):
        return None
    return df.to_numpy()


def _diagnose(path: Path, body: list[str], first: int, ncols: int) -> None:
    """Raise for the first malformed atom line (first = file line of body[0])."""
    for k, row in enumerate(body):
        toks = row.split()
        for tok in toks:
            try:
                float(tok)
            except ValueError:
                raise InputFormatError(path, first + k, f"'{tok}' is not a number") from None
        if len(toks) != ncols:
            raise InputFormatError(path, first + k, f"atom line has {len(toks)} values, expected {ncols}")


def read_dump(path: Path | str) -> list[DumpFrame]:
    """All frames of one dump file (one or many snapshots)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise InputFormatError(path, 0, f"cannot read: {exc.strerror}") from None
    frames: list[DumpFrame] = []
    k = 0
    while k < len(lines):
        if not lines[k].strip():
            k += 1
            continue
        if not lines[k].startswith("ITEM: TIMESTEP"):
            raise InputFormatError(path, k + 1, f"expected 'ITEM: TIMESTEP', got '{lines[k].strip()[:40]}'")
        frame, used = _parse_frame(path, lines[k:], k + 1)
        frames.append(frame)
        k += used
    if not frames:
        raise InputFormatError(path, 0, "no frames in dump")
    return frames


def read_dump_series(pattern: str | Path) -> list[DumpFrame]:
    """Frames of a per-step dump series, ``%d`` (CuLSM) or ``*`` (LAMMPS) marking the step; by step."""
    pattern = str(pattern)
    if "%d" in pattern:
        glob_pat, rx = pattern.replace("%d", "*"), re.escape(pattern).replace("%d", r"(\d+)")
    elif "*" in pattern:
        glob_pat, rx = pattern, re.escape(pattern).replace(r"\*", r"(\d+)")
    else:
        return read_dump(pattern)
    found = []
    for name in glob.glob(glob_pat):
        m = re.fullmatch(rx, name)
        if m:
            found.append((int(m.group(1)), name))
    if not found:
        raise InputFormatError(pattern, 0, "no dump files match this pattern")
    frames: list[DumpFrame] = []
    for _, name in sorted(found):
        frames.extend(read_dump(name))
    return frames
