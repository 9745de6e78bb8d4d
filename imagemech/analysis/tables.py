"""CSV tables with units and provenance columns, written atomically."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import pandas as pd


def provenance(**extra: str) -> dict[str, str]:
    """Machine and library versions, plus caller-supplied keys (engine versions, commit, seed)."""
    import numpy

    from imagemech import __version__

    info = {"imagemech": __version__, "numpy": numpy.__version__, "pandas": pd.__version__,
            "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus",
            "python": platform.python_version()}
    info.update(extra)
    return info


def write_table(df: pd.DataFrame, path: Path | str) -> Path:
    """Write ``df`` as CSV (17 significant digits) via a temporary file and rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    df.to_csv(tmp, index=False, float_format="%.17g")
    os.replace(tmp, path)
    return path
