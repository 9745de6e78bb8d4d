"""A phase field: labels on a regular pixel (later voxel) grid covering the model box.

This is the meeting point of the two sources of geometry, a segmented image and a generated
microstructure: both produce a :class:`PhaseField`, and everything after it (lattice, clamps,
notches, springs, output) is shared.

Orientation: ``labels[row, col]`` with row 0 at the *top* of the picture. The model has y up,
so pixel (row, col) covers x in [col, col + 1) * dx and y in [H - 1 - row, H - row) * dy.
A 3D stack will be ``labels[slice, row, col]`` with slice 0 at z = 0; :meth:`sample` already
treats axes generically (axis 0 of the positions is x = last array axis, and so on).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .errors import ParameterError


@dataclass(frozen=True)
class PhaseField:
    """Phase labels (0 = void, 1..n_phases) on a grid covering [0, extent] per axis."""

    labels: np.ndarray
    extent: tuple[float, ...]  # physical size per model axis: (lx, ly) or (lx, ly, lz)
    n_phases: int

    def __post_init__(self) -> None:
        if self.labels.ndim != len(self.extent):
            raise ParameterError(f"labels have {self.labels.ndim} axes but extent {self.extent} has {len(self.extent)}")
        if any(not np.isfinite(e) or e <= 0 for e in self.extent):
            raise ParameterError(f"model size {self.extent}: every side must be > 0")
        if self.labels.dtype != np.uint8:
            raise ParameterError(f"labels must be uint8, not {self.labels.dtype}")

    @property
    def dim(self) -> int:
        return len(self.extent)

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """Pixels per model axis (x first)."""
        return tuple(reversed(self.labels.shape))

    @property
    def pixel_size(self) -> tuple[float, ...]:
        return tuple(e / n for e, n in zip(self.extent, self.grid_shape))

    def pixel_index(self, positions: np.ndarray) -> tuple[np.ndarray, ...]:
        """Array index (row-major, image orientation) of the pixel under each position."""
        index: list[np.ndarray] = []
        for axis, (length, n) in enumerate(zip(self.extent, self.grid_shape)):
            cell = np.floor(positions[:, axis] * (n / length)).astype(np.intp)
            np.clip(cell, 0, n - 1, out=cell)
            if axis == 1:  # image rows count down from the top
                cell = (n - 1) - cell
            index.append(cell)
        return tuple(reversed(index))

    def sample(self, positions: np.ndarray) -> np.ndarray:
        """Label under each position, shape (N,)."""
        return self.labels[self.pixel_index(positions)]

    def count_on_grid(self, axes: tuple[np.ndarray, ...]) -> np.ndarray:
        """Label counts 0..n_phases at the Cartesian product of 1D coordinates (x first).

        Points outside the box are not counted. Index arithmetic is per axis, so sampling a
        lattice of N sites costs one gather of N labels and no per-site coordinates.
        """
        index: list[np.ndarray] = []
        for axis, (coords, length, n) in enumerate(zip(axes, self.extent, self.grid_shape)):
            coords = coords[(coords >= 0.0) & (coords < length)]
            cell = np.minimum(np.floor(coords * (n / length)).astype(np.intp), n - 1)
            index.append((n - 1) - cell if axis == 1 else cell)
        sub = self.labels[np.ix_(*reversed(index))]
        return np.bincount(sub.ravel(), minlength=self.n_phases + 1)

    def area_fractions(self) -> np.ndarray:
        """Fraction of the model box of each label 0..n_phases (pixels are equal in size)."""
        counts = np.bincount(self.labels.ravel(), minlength=self.n_phases + 1)
        return counts / self.labels.size

    def boundary_lengths(self) -> np.ndarray:
        """Length of the boundary of each label 0..n_phases (pixel edges, model units).

        This is the exact perimeter of the pixelated phase regions, excluding the box edge.
        """
        if self.dim != 2:
            raise NotImplementedError("boundary lengths are defined for 2D fields")
        dx, dy = self.pixel_size
        lengths = np.zeros(self.n_phases + 1)
        lab = self.labels
        for a, b, edge in ((lab[:, 1:], lab[:, :-1], dy), (lab[1:, :], lab[:-1, :], dx)):
            differ = a != b
            lengths += edge * (
                np.bincount(a[differ], minlength=self.n_phases + 1) + np.bincount(b[differ], minlength=self.n_phases + 1)
            )
        return lengths

    def boundary_pieces(self) -> np.ndarray:
        """Upper bound on the connected pieces of each label's boundary, labels 0..n_phases.

        Each connected piece of the boundary separates a 4-connected region of the label from an
        8-connected region of the rest (digital Jordan theorem) and the pieces form a tree over
        those regions, so there are fewer pieces than regions; counting the rest 4-connected
        too only adds regions.
        """
        if self.dim != 2:
            raise NotImplementedError("boundary pieces are defined for 2D fields")
        pieces = np.zeros(self.n_phases + 1, dtype=np.int64)
        for label in range(self.n_phases + 1):
            mask = (self.labels == label).view(np.uint8)
            if not mask.any() or mask.all():
                continue
            inside = cv2.connectedComponents(mask, connectivity=4)[0] - 1  # minus the background label
            outside = cv2.connectedComponents(1 - mask, connectivity=4)[0] - 1
            pieces[label] = inside + outside
        return pieces
