"""Preview images of the stages (gray levels, phases, particles), written as PNG.

Previews are diagnostics: each is written atomically as soon as its stage has run, so that the
preview of the stage that failed is there to look at. Model outputs do not depend on them.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from .atomic import StagedOutputs
from .image_io import encode_png

# BGR colours: void black, then phases, then clamps (red-ish), repeated if there are more.
_PALETTE = np.array(
    [
        [0, 0, 0],
        [140, 60, 20],  # dark blue: phase 1 (the paper's stiff matrix)
        [230, 190, 120],  # light blue: phase 2
        [60, 180, 60],
        [40, 200, 230],
        [180, 80, 170],
        [120, 120, 120],
        [200, 200, 40],
    ],
    dtype=np.uint8,
)
_CLAMP_COLOUR = np.array([40, 40, 220], dtype=np.uint8)


def label_colours(n_labels: int) -> np.ndarray:
    """(n_labels + 1, 3) BGR table for labels 0 (void) .. n_labels."""
    reps = 1 + n_labels // (len(_PALETTE) - 1)
    table = np.concatenate([_PALETTE[:1], np.tile(_PALETTE[1:], (reps, 1))])
    return table[: n_labels + 1]


class PreviewSink:
    """Writes ``NN_stage.png`` into a folder, numbering stages in the order they run."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self._count = 0
        self.written: list[Path] = []

    def _write(self, stage: str, pixels: np.ndarray) -> None:
        self._count += 1
        target = self.directory / f"{self._count:02d}_{stage}.png"
        with StagedOutputs(durable=False) as staged:
            staged.write_bytes(target, encode_png(pixels, target))
            staged.commit()
        self.written.append(target)

    def gray(self, stage: str, pixels: np.ndarray) -> None:
        self._write(stage, pixels)

    def labels(self, stage: str, labels: np.ndarray, n_phases: int) -> None:
        self._write(stage, label_colours(n_phases)[labels])

    def particles(
        self, stage: str, xy: np.ndarray, atom_type: np.ndarray, n_phases: int, extent: tuple[float, float], spacing: float
    ) -> None:
        """Raster of the particles (~1000 pixels wide, at most 4096), y up as in the model.

        Each particle is a dot of about one spacing (grey-level dilation of the type raster), so
        phases read as areas; where dots overlap the higher type wins, which is fine for a preview.
        """
        scale = min(max(2.0 / spacing, 1000.0 / extent[0]), 4096.0 / extent[0])
        width = max(1, int(np.ceil(extent[0] * scale)))
        height = max(1, int(np.ceil(extent[1] * scale)))
        raster = np.zeros((height, width), dtype=np.uint8)  # 0: no particle, else type (<= 252)
        cols = np.clip((xy[:, 0] * scale).astype(np.int64), 0, width - 1)
        rows = np.clip(height - 1 - (xy[:, 1] * scale).astype(np.int64), 0, height - 1)
        raster[rows, cols] = np.minimum(atom_type, 252).astype(np.uint8)
        radius = int(round(0.6 * spacing * scale))
        if radius >= 1:
            kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
            raster = cv2.dilate(raster, kernel)
        table = np.concatenate([label_colours(n_phases), np.tile(_CLAMP_COLOUR, (2, 1))])
        self._write(stage, table[np.minimum(raster, table.shape[0] - 1)])
