"""Clamp margins on the loading axis.

The sites within ``width`` lattice spacings of the lower and upper end of the lattice along
the loading axis form two clamps (the original Img2Particle's left and right columns); each is
its own atom type so the engine can move them: type P+1 = lower end (left for x, bottom for y),
type P+2 = upper end. A clamp particle keeps its phase for spring typing. Clamps do not fill
voids: a clamp consists of the material particles in its margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import ParameterError

ClampAxis = Literal["x", "y", "none"]
AXIS_INDEX = {"x": 0, "y": 1}
ROLE_NAMES = {"x": ("clamp_left", "clamp_right"), "y": ("clamp_bottom", "clamp_top")}

INTERIOR = 0
LOWER = 1
UPPER = 2


@dataclass(frozen=True)
class ClampParams:
    """Clamp margins: loading axis and margin width in units of the lattice spacing."""

    axis: ClampAxis = "x"
    width: float = 2.0

    def validate(self) -> None:
        if self.axis not in ("x", "y", "none"):
            raise ParameterError(f"clamp axis {self.axis!r}: choose x, y or none")
        if self.axis != "none" and not (math.isfinite(self.width) and self.width > 0):
            raise ParameterError(f"clamp width {self.width}: must be > 0 (units of spacing)")

    @property
    def enabled(self) -> bool:
        return self.axis != "none"

    def role_names(self) -> tuple[str, str]:
        return ROLE_NAMES[self.axis]


def clamp_roles(positions: np.ndarray, spacing: float, params: ClampParams) -> np.ndarray:
    """Role of each lattice site: 0 interior, 1 lower clamp, 2 upper clamp (int8)."""
    params.validate()
    roles = np.zeros(positions.shape[0], dtype=np.int8)
    if not params.enabled:
        return roles
    coord = positions[:, AXIS_INDEX[params.axis]]
    lo, hi = float(coord.min()), float(coord.max())
    margin = params.width * spacing
    tol = 1e-9 * spacing  # a site exactly `width` spacings in is interior
    if hi - lo < 2.0 * margin:
        raise ParameterError(
            f"clamp margins of {params.width:g} spacings overlap: the lattice is {hi - lo:g} long in {params.axis}"
        )
    roles[coord < lo + margin - tol] = LOWER
    roles[coord > hi - margin + tol] = UPPER
    return roles
