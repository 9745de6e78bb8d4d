"""Difference measures shared by the engine-agreement tests.

"Relative" is relative to the largest magnitude of the quantity over the compared set (its
scale), not pointwise: PE crosses zero (cut springs start at -Umin) and stresses are round-off
at rest, so a pointwise ratio would divide by numbers near zero.
"""

from __future__ import annotations

import numpy as np


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b| (max |a - b| when b is all zero)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise AssertionError(f"shapes differ: {a.shape} vs {b.shape}")
    scale = np.abs(b).max() if b.size else 0.0
    diff = np.abs(a - b).max() if b.size else 0.0
    return float(diff / scale) if scale > 0 else float(diff)


def first_break_step(thermo) -> int | None:
    """First thermo step with a spring reported broken (or disengaged), None if none."""
    s = thermo.loc[thermo["broken"] > 0, "step"]
    return int(s.iloc[0]) if len(s) else None
