"""Timings: medians of interleaved repeats, and the machine's load while they ran.

Repeats are interleaved (repeat 1 of every variant, then repeat 2, ...), so a change of the
machine's load during the study affects every variant alike instead of biasing the variant that
happened to run at the busy moment. The median of three or more is robust to one disturbed run.
"""

from __future__ import annotations

import os
import statistics
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TypeVar

K = TypeVar("K", bound=Hashable)
R = TypeVar("R")


@dataclass(frozen=True)
class Timed:
    median_s: float
    samples: tuple[float, ...]

    @property
    def spread(self) -> float:
        """(max - min) / median of the samples (0 for one sample)."""
        if len(self.samples) < 2 or not self.median_s > 0:
            return 0.0
        return (max(self.samples) - min(self.samples)) / self.median_s


def median_of(samples: Sequence[float]) -> Timed:
    finite = [s for s in samples if s == s]
    return Timed(statistics.median(finite) if finite else float("nan"), tuple(samples))


def interleaved(keys: Sequence[K], run: Callable[[K, int], R], repeats: int) -> dict[K, list[R]]:
    """``run(key, repeat)`` for every key, repeats outermost; results per key in repeat order."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    out: dict[K, list[R]] = {k: [] for k in keys}
    for r in range(repeats):
        for k in keys:
            out[k].append(run(k, r))
    return out


def load_average() -> float:
    """The 1-minute load average (NaN where the OS has none)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return float("nan")
