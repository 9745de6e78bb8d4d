"""A hollow-bone cross-section like the paper's Fig. 1 (a pneumatised bird bone).

Built on the pixel grid from simple parts, in this order of priority:

* a dense elliptical shell (cortex) of semi-axes ``a``, ``b`` and thickness ``shell_thickness``;
* a foam lining (trabeculae) of depth ``foam_depth`` inside the shell: Voronoi walls with
  ``foam_porosity`` (see :mod:`.foam`), seeds uniform in the lining;
* ``n_struts`` straight struts of width ``strut_width`` spanning the hollow (random chords with
  end points on the inner wall, roughly across the centre);
* a hollow (void) in the middle; outside the bone is void.

Phases: shell and struts ``1`` (dense bone), foam walls ``foam_phase`` (1 or 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ..errors import ParameterError
from ..phase_field import PhaseField
from .foam import foam_in_region
from .grid import grid_shape, pixel_centres


@dataclass(frozen=True)
class BoneParams:
    lx: float = 1000.0
    ly: float = 800.0
    a: float | None = None  # outer semi-axis along x; default lx / 2 (reaches the x clamps)
    b: float | None = None  # outer semi-axis along y; default 0.42 ly
    shell_thickness: float = 40.0
    foam_depth: float = 90.0
    foam_cells: int = 120
    foam_porosity: float = 0.65
    n_struts: int = 5
    strut_width: float = 14.0
    pixel_size: float = 1.0
    seed: int = 0
    foam_phase: int = 2

    def axes(self) -> tuple[float, float]:
        return (self.lx / 2.0 if self.a is None else self.a, 0.42 * self.ly if self.b is None else self.b)

    def validate(self) -> None:
        a, b = self.axes()
        if not (0 < a <= self.lx / 2.0 and 0 < b <= self.ly / 2.0):
            raise ParameterError(f"semi-axes ({a:g}, {b:g}) must be > 0 and fit the {self.lx:g} x {self.ly:g} box")
        if not 0 < self.shell_thickness < min(a, b):
            raise ParameterError(f"shell_thickness {self.shell_thickness:g}: must be in (0, {min(a, b):g})")
        if not 0 <= self.foam_depth < min(a, b) - self.shell_thickness:
            raise ParameterError(f"foam_depth {self.foam_depth:g} leaves no hollow")
        if self.foam_depth > 0 and not 0 < self.foam_porosity < 1:
            raise ParameterError(f"foam_porosity {self.foam_porosity}: must be in (0, 1)")
        if self.n_struts < 0 or self.strut_width <= 0:
            raise ParameterError("n_struts must be >= 0 and strut_width > 0")
        if self.foam_phase not in (1, 2):
            raise ParameterError(f"foam_phase {self.foam_phase}: must be 1 or 2")


def _inside(xy: np.ndarray, cx: float, cy: float, a: float, b: float) -> np.ndarray:
    return ((xy[:, 0] - cx) / a) ** 2 + ((xy[:, 1] - cy) / b) ** 2 <= 1.0


def hollow_bone(p: BoneParams) -> tuple[PhaseField, dict[str, Any]]:
    p.validate()
    shape = grid_shape(p.lx, p.ly, p.pixel_size)
    height, width = shape
    rng = np.random.default_rng(p.seed)
    a, b = p.axes()
    cx, cy = p.lx / 2.0, p.ly / 2.0
    xy = pixel_centres(shape, p.lx, p.ly)
    t, d = p.shell_thickness, p.foam_depth
    outer = _inside(xy, cx, cy, a, b)
    inner = _inside(xy, cx, cy, a - t, b - t)
    core = _inside(xy, cx, cy, a - t - d, b - t - d)
    labels = np.zeros(xy.shape[0], dtype=np.uint8)
    labels[outer & ~inner] = 1
    if d > 0 and p.foam_cells > 0:
        lining = inner & ~core
        labels[foam_in_region(xy, lining, p.foam_cells, p.foam_porosity, rng)] = p.foam_phase
    labels = labels.reshape(shape)
    struts = np.zeros(shape, dtype=np.uint8)
    ai, bi = a - t, b - t
    for _ in range(p.n_struts):
        theta = rng.uniform(0.0, 2.0 * math.pi)
        across = theta + math.pi + rng.uniform(-math.pi / 3.0, math.pi / 3.0)
        ends = []
        for angle in (theta, across):
            x = cx + ai * math.cos(angle)
            y = cy + bi * math.sin(angle)
            ends.append((int(round((x / p.lx * width - 0.5) * 16)), int(round(((p.ly - y) / p.ly * height - 0.5) * 16))))
        thickness = max(1, int(round(p.strut_width / p.pixel_size)))
        cv2.line(struts, ends[0], ends[1], 1, thickness=thickness, lineType=cv2.LINE_8, shift=4)
    labels[(struts > 0) & inner.reshape(shape)] = 1
    n_phases = max(1, p.foam_phase)
    fractions = np.bincount(labels.ravel(), minlength=3) / labels.size
    info = {"semi_axes": [a, b], "fractions": [float(f) for f in fractions]}
    return PhaseField(labels, (p.lx, p.ly), n_phases), info
