"""Segmentation of gray levels into phases.

Phases are numbered 1..P by increasing gray level (phase 1 = darkest; ``order="bright-first"``
reverses it, as the original Img2Particle did). Every method reduces to P - 1 gray-level
thresholds t_1 < ... < t_(P-1) with the rule

    phase(level) = 1 + #{k : level > t_k},

applied through a look-up table over all levels of the image's bit depth. Methods:

* ``otsu``: Otsu's threshold (OpenCV), P = 2.
* ``multiotsu``: the thresholds maximising the between-class variance of the histogram
  (Liao, Chen & Chung 2001), solved exactly by dynamic programming over histogram bins.
  OpenCV and SciPy have no multi-level Otsu; for P = 2 it equals OpenCV's Otsu.
* ``kmeans``: OpenCV k-means on the gray levels (seeded, deterministic), thresholds at the
  midpoints between sorted centres.
* ``bins``: equal-width histogram bins between the lowest and highest level (the original
  Img2Particle rule, ``level >= edge``); with ``order="bright-first"`` it is the original's
  numbering too (brightest bin = phase 1).
* ``labels``: the image already is a label image: level 0 = void, 1..P = phases (a
  segmentation made elsewhere, or a phase image written by ``--phase-image``).

Islands (8-connected components, OpenCV) smaller than ``min_island_area`` pixels are given the
phase of the nearest pixel outside any removed island (SciPy's exact Euclidean distance
transform). Phases listed in ``void_phases`` become void (label 0: no particles); the other
phases are renumbered 1..P' keeping their order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from scipy import ndimage

from .errors import ParameterError, SegmentationError
from .previews import PreviewSink

SegmentMethod = Literal["otsu", "multiotsu", "kmeans", "bins", "labels"]
PhaseOrder = Literal["dark-first", "bright-first"]
METHODS: tuple[str, ...] = ("otsu", "multiotsu", "kmeans", "bins", "labels")
MAX_PHASES = 250  # labels are uint8; 0 is void


@dataclass(frozen=True)
class SegmentParams:
    """How gray levels become phases."""

    n_phases: int = 2
    method: SegmentMethod = "otsu"
    min_island_area: int = 0  # pixels; 0 keeps every island
    connectivity: int = 8  # 4 or 8, for islands
    void_phases: tuple[int, ...] = ()  # segmented phases that become void (e.g. pores)
    seed: int = 0  # k-means initialisation
    histogram_bins: int = 1024  # multi-Otsu bins for 16-bit images
    order: PhaseOrder = "dark-first"  # phase 1 = darkest gray level, or brightest

    def validate(self) -> None:
        if self.method not in METHODS:
            raise ParameterError(f"unknown segmentation method {self.method!r} (choose from {', '.join(METHODS)})")
        if not 1 <= self.n_phases <= MAX_PHASES:
            raise ParameterError(f"n_phases {self.n_phases}: must be between 1 and {MAX_PHASES}")
        if self.method == "otsu" and self.n_phases != 2:
            raise ParameterError(f"otsu gives 2 phases, not {self.n_phases}: use multiotsu, kmeans or bins")
        if self.min_island_area < 0:
            raise ParameterError(f"min_island_area {self.min_island_area}: must be >= 0")
        if self.connectivity not in (4, 8):
            raise ParameterError(f"connectivity {self.connectivity}: must be 4 or 8")
        bad = [p for p in self.void_phases if not 1 <= p <= self.n_phases]
        if bad:
            raise ParameterError(f"void_phases {bad} outside 1..{self.n_phases}")
        if len(set(self.void_phases)) >= self.n_phases:
            raise ParameterError("void_phases would make every phase void")
        if self.histogram_bins < 2:
            raise ParameterError(f"histogram_bins {self.histogram_bins}: must be >= 2")
        if self.order not in ("dark-first", "bright-first"):
            raise ParameterError(f"order {self.order!r}: choose dark-first or bright-first")


@dataclass(frozen=True)
class Segmentation:
    """Phase labels of an image and how they were obtained."""

    labels: np.ndarray  # (height, width) uint8: 0 void, 1..n_phases
    n_phases: int  # phases of the model (void phases removed)
    thresholds: tuple[float, ...]  # gray-level thresholds between segmented phases
    segmented_phase: tuple[int, ...]  # segmented phase (1-based) of each model phase
    island_pixels: int  # pixels reassigned by island removal


def segment(gray: np.ndarray, params: SegmentParams, previews: PreviewSink | None = None) -> Segmentation:
    """Segment a gray image (uint8 or uint16) into phases."""
    params.validate()
    if params.method == "labels":
        return _labels(gray, params, previews)
    levels = np.unique(gray) if gray.dtype == np.uint8 else _distinct_levels(gray)
    if levels.size < params.n_phases:
        raise SegmentationError(
            f"image has {levels.size} distinct gray level(s); cannot segment into {params.n_phases} phases"
        )
    thresholds = _thresholds(gray, params)
    lut = 1 + np.searchsorted(np.asarray(thresholds, dtype=np.float64), np.arange(np.iinfo(gray.dtype).max + 1), side="left")
    if params.order == "bright-first":
        lut = params.n_phases + 1 - lut
    labels = lut.astype(np.uint8)[gray]
    _require_all_phases(labels, params.n_phases, "after segmentation")
    if previews is not None:
        previews.labels("segment", labels, params.n_phases)
    island_pixels = 0
    if params.min_island_area > 0:
        labels, island_pixels = remove_islands(labels, params.n_phases, params.min_island_area, params.connectivity)
        _require_all_phases(labels, params.n_phases, f"after removing islands below {params.min_island_area} pixels")
        if previews is not None:
            previews.labels("islands", labels, params.n_phases)
    labels, kept = _apply_void(labels, params.n_phases, params.void_phases)
    if params.void_phases and previews is not None:
        previews.labels("void", labels, len(kept))
    return Segmentation(labels, len(kept), tuple(float(t) for t in thresholds), kept, island_pixels)


def _labels(gray: np.ndarray, params: SegmentParams, previews: PreviewSink | None) -> Segmentation:
    top = int(gray.max())
    if top != params.n_phases:
        raise SegmentationError(f"label image has labels up to {top}, but n_phases is {params.n_phases}")
    labels = gray.astype(np.uint8)
    present = np.bincount(labels.ravel(), minlength=top + 1)[1:]
    if not present.all():
        raise SegmentationError(f"label image has no pixel of phase(s) {[int(p) + 1 for p in np.flatnonzero(present == 0)]}")
    island_pixels = 0
    if params.min_island_area > 0:
        labels, island_pixels = remove_islands(labels, params.n_phases, params.min_island_area, params.connectivity)
    labels, kept = _apply_void(labels, params.n_phases, params.void_phases)
    if previews is not None:
        previews.labels("labels", labels, len(kept))
    return Segmentation(labels, len(kept), (), kept, island_pixels)


def _distinct_levels(gray: np.ndarray) -> np.ndarray:
    return np.flatnonzero(np.bincount(gray.ravel(), minlength=np.iinfo(gray.dtype).max + 1))


def _require_all_phases(labels: np.ndarray, n_phases: int, when: str) -> None:
    counts = np.bincount(labels.ravel(), minlength=n_phases + 1)[1:]
    empty = [int(p) + 1 for p in np.flatnonzero(counts == 0)]
    if empty:
        raise SegmentationError(f"phase(s) {empty} of {n_phases} are empty {when}; the image cannot support {n_phases} phases")


def _thresholds(gray: np.ndarray, params: SegmentParams) -> list[float]:
    if params.n_phases == 1:
        return []
    if params.method == "otsu":
        top = float(np.iinfo(gray.dtype).max)
        t, _ = cv2.threshold(gray, 0, top, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        return [float(t)]
    if params.method == "multiotsu":
        return multiotsu_thresholds(gray, params.n_phases, params.histogram_bins)
    if params.method == "kmeans":
        return kmeans_thresholds(gray, params.n_phases, params.seed)
    return equal_bin_thresholds(gray, params.n_phases)


def level_histogram(gray: np.ndarray, max_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Histogram over the occupied level range: counts and the last level of each bin."""
    counts = np.bincount(gray.ravel(), minlength=np.iinfo(gray.dtype).max + 1).astype(np.float64)
    occupied = np.flatnonzero(counts)
    lo, hi = int(occupied[0]), int(occupied[-1])
    counts = counts[lo : hi + 1]
    width = max(1, -(-(hi - lo + 1) // max_bins))  # ceil division: levels per bin
    n_bins = -(-(hi - lo + 1) // width)
    padded = np.zeros(n_bins * width)
    padded[: counts.size] = counts
    binned = padded.reshape(n_bins, width).sum(axis=1)
    last_level = lo + (np.arange(n_bins) + 1) * width - 1
    return binned, last_level.astype(np.float64)


def multiotsu_thresholds(gray: np.ndarray, n_classes: int, max_bins: int = 1024) -> list[float]:
    """Exact multi-level Otsu thresholds (levels t: class boundary is ``level > t``)."""
    hist, last = level_histogram(gray, max_bins)
    width = last[1] - last[0] if last.size > 1 else 1.0
    centre = last - (width - 1.0) / 2.0
    weight = np.concatenate([[0.0], np.cumsum(hist)])
    moment = np.concatenate([[0.0], np.cumsum(hist * centre)])
    n = hist.size
    # cost[i, j] = M^2 / W of the class made of bins i..j (inclusive): between-class variance terms.
    w = weight[None, 1:] - weight[:n, None]
    m = moment[None, 1:] - moment[:n, None]
    upper = np.triu(np.ones((n, n), dtype=bool))
    cost = np.full((n, n), -np.inf)
    np.divide(m * m, w, out=cost, where=upper & (w > 0))
    cost[upper & (w <= 0)] = 0.0
    best = cost[0].copy()  # best[j]: one class covering bins 0..j
    choices: list[np.ndarray] = []
    for _ in range(1, n_classes):
        # new last class starts at bin i (1..j); previous classes cover 0..i-1
        total = best[:-1, None] + cost[1:, :]
        arg = np.argmax(total, axis=0)  # first maximum: deterministic tie-break
        best = total[arg, np.arange(n)]
        choices.append(arg + 1)
    starts: list[int] = []
    j = n - 1
    for arg in reversed(choices):
        start = int(arg[j])
        starts.append(start)
        j = start - 1
    return [float(last[s - 1]) for s in sorted(starts)]


def kmeans_thresholds(gray: np.ndarray, n_classes: int, seed: int, max_samples: int = 1 << 20) -> list[float]:
    """Midpoints between sorted k-means centres of the gray levels (OpenCV, seeded)."""
    flat = gray.ravel()
    stride = max(1, flat.size // max_samples)
    samples = flat[::stride].astype(np.float32).reshape(-1, 1)
    cv2.setRNGSeed(seed)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-3)
    _compactness, _labels, centres = cv2.kmeans(samples, n_classes, None, criteria, 4, cv2.KMEANS_PP_CENTERS)
    c = np.sort(centres.ravel().astype(np.float64))
    return list((c[:-1] + c[1:]) / 2.0)


def equal_bin_thresholds(gray: np.ndarray, n_bins: int) -> list[float]:
    """Equal-width bins between the extreme levels; a level on an edge goes to the upper bin."""
    lo, hi = float(gray.min()), float(gray.max())
    edges = lo + (hi - lo) * np.arange(1, n_bins) / n_bins
    return list(np.ceil(edges) - 1.0)


def remove_islands(labels: np.ndarray, n_phases: int, min_area: int, connectivity: int = 8) -> tuple[np.ndarray, int]:
    """Give connected regions smaller than ``min_area`` pixels the phase of their surroundings."""
    small = np.zeros(labels.shape, dtype=bool)
    for phase in range(1, n_phases + 1):
        count, comp, stats, _ = cv2.connectedComponentsWithStats(
            (labels == phase).view(np.uint8), connectivity=connectivity, ltype=cv2.CV_32S
        )
        is_small = stats[:, cv2.CC_STAT_AREA] < min_area
        is_small[0] = False  # component 0 is the background of this mask
        if is_small.any():
            small |= is_small[comp]
    n_small = int(small.sum())
    if n_small == 0:
        return labels, 0
    if n_small == labels.size:
        raise SegmentationError(f"every region is smaller than min_island_area {min_area} pixels")
    nearest = ndimage.distance_transform_edt(small, return_distances=False, return_indices=True)
    return labels[tuple(nearest)], n_small


def _apply_void(labels: np.ndarray, n_phases: int, void_phases: tuple[int, ...]) -> tuple[np.ndarray, tuple[int, ...]]:
    kept = tuple(p for p in range(1, n_phases + 1) if p not in void_phases)
    if not void_phases:
        return labels, kept
    lut = np.zeros(n_phases + 1, dtype=np.uint8)
    lut[list(kept)] = np.arange(1, len(kept) + 1, dtype=np.uint8)
    return lut[labels], kept
