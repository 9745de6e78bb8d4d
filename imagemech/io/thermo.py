"""Thermo tables: CuLSM CSV (``#`` provenance line first) and LAMMPS logs, as pandas DataFrames.

Both come out with the CuLSM column names ``step,time,pe,ke,etotal,intact,broken,dx_T,...``
(the matched LAMMPS input renames its thermo columns with ``thermo_modify colname``), so the
two engines' tables can be compared column by column.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from imagemech.io.errors import InputFormatError

# LAMMPS' default thermo column names, in case a log was written without colname.
_LAMMPS_NAMES = {"Step": "step", "Time": "time", "PotEng": "pe", "KinEng": "ke", "TotEng": "etotal"}


def read_culsm_thermo(path: Path | str) -> pd.DataFrame:
    """CuLSM thermo CSV; ``df.attrs['provenance']`` holds the first line without ``# ``."""
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            first = fh.readline()
            df = pd.read_csv(fh)
    except OSError as exc:
        raise InputFormatError(path, 0, f"cannot read: {exc.strerror}") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputFormatError(path, 2, f"not a CSV table: {str(exc).splitlines()[0]}") from None
    if not first.startswith("#"):
        raise InputFormatError(path, 1, "first line is not the '# culsm ...' provenance line")
    for col in ("step", "pe", "ke", "etotal"):
        if col not in df.columns:
            raise InputFormatError(path, 2, f"header lacks column '{col}'")
    bad = df.apply(pd.to_numeric, errors="coerce").isna() & df.notna()
    if bad.to_numpy().any():
        r, c = np.argwhere(bad.to_numpy())[0]
        raise InputFormatError(path, 3 + int(r), f"column '{df.columns[c]}' value is not a number")
    df = df.apply(pd.to_numeric)
    df["step"] = df["step"].astype(np.int64)
    df.attrs["provenance"] = first[1:].strip()
    df.attrs["source"] = str(path)
    return df


def read_lammps_log(path: Path | str) -> pd.DataFrame:
    """Thermo rows of all runs in a LAMMPS log, one row per step (repeats across runs dropped).

    Uses :class:`lammps.formats.LogFile` (the LAMMPS Python tools) for the parsing.
    """
    from lammps.formats import LogFile  # pure Python, no liblammps needed

    path = Path(path)
    if not path.is_file():
        raise InputFormatError(path, 0, "no such LAMMPS log")
    try:
        log = LogFile(str(path))
    except (UnboundLocalError, ValueError, KeyError) as exc:
        # LogFile needs each thermo header to start with 'Step' and numeric rows; it fails
        # with a bare Python error otherwise
        raise InputFormatError(path, 0, f"unreadable thermo output ({type(exc).__name__}: {exc}); "
                               "thermo_style must start with 'step'") from None
    if log.errors:
        raise InputFormatError(path, 0, f"LAMMPS reported: {log.errors[0].strip()}")
    runs = [pd.DataFrame(r) for r in log.runs if r and len(next(iter(r.values()))) > 0]
    if not runs:
        raise InputFormatError(path, 0, "no thermo output in log")
    df = pd.concat(runs, ignore_index=True).rename(columns=_LAMMPS_NAMES)
    if "step" not in df.columns:
        raise InputFormatError(path, 0, f"thermo has no step column (columns: {list(df.columns)})")
    df["step"] = df["step"].astype(np.int64)
    # a step printed by two runs (the end of one and the start of the next, or a set-up-only
    # 'run 0' with fewer columns): per column, the last value that is there
    df = df.groupby("step", sort=False).last().reset_index()
    for col in ("intact", "broken"):
        if col in df.columns:
            df[col] = df[col].round().astype(np.int64)
    with path.open(encoding="utf-8", errors="replace") as fh:
        df.attrs["provenance"] = fh.readline().strip()
    df.attrs["source"] = str(path)
    return df


def write_thermo_csv(df: pd.DataFrame, path: Path | str, provenance: str) -> Path:
    """Write a thermo table in CuLSM's CSV layout (``# provenance`` line first), atomically."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", encoding="utf-8") as fh:
        fh.write(f"# {provenance}\n")
        df.to_csv(fh, index=False, float_format="%.17g")
    os.replace(tmp, path)
    return path


_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.MULTILINE)


def read_loop_times(path: Path | str) -> pd.DataFrame:
    """One row per run of a LAMMPS log: wall seconds of the time loop, ranks, steps, atoms.

    The loop time excludes set-up and MPI start-up: the number to compare for the paper's
    Fig. 7 timings.  Columns: ``loop_s`` (s), ``nranks``, ``steps``, ``natoms``.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputFormatError(path, 0, f"cannot read: {exc.strerror}") from None
    rows = [{"loop_s": float(a), "nranks": int(b), "steps": int(c), "natoms": int(d)}
            for a, b, c, d in _LOOP.findall(text)]
    if not rows:
        raise InputFormatError(path, 0, "no 'Loop time of' line: the run did not finish")
    return pd.DataFrame(rows)
