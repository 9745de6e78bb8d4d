"""Segmentation methods, phase order, islands, void phases and unsupported phase counts."""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from img2particle.errors import ParameterError, SegmentationError
from img2particle.segment import SegmentParams, level_histogram, multiotsu_thresholds, remove_islands, segment


def three_level_image(rng: np.random.Generator, noise: float = 6.0) -> np.ndarray:
    base = np.repeat(np.array([40, 120, 210], dtype=float), [3000, 2000, 1000])
    values = base + rng.normal(0, noise, base.size)
    return np.clip(values, 0, 255).astype(np.uint8).reshape(60, 100)


def between_class_variance(gray: np.ndarray, thresholds: list[float]) -> float:
    classes = np.searchsorted(np.asarray(thresholds), gray.ravel(), side="left")
    mean = gray.mean()
    return float(sum((classes == k).mean() * (gray.ravel()[classes == k].mean() - mean) ** 2 for k in np.unique(classes)))


def test_multiotsu_two_classes_equals_opencv_otsu() -> None:
    gray = three_level_image(np.random.default_rng(1))[:, :50]
    t_cv, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    (t_ours,) = multiotsu_thresholds(gray, 2)
    assert between_class_variance(gray, [t_ours]) == pytest.approx(between_class_variance(gray, [t_cv]), rel=1e-12)


def test_multiotsu_three_classes_is_the_brute_force_optimum() -> None:
    gray = (three_level_image(np.random.default_rng(2), noise=20.0) // 4).astype(np.uint8)  # 64 levels
    ours = multiotsu_thresholds(gray, 3)
    levels = np.unique(gray)
    best = max(
        (between_class_variance(gray, [float(a), float(b)]), (a, b)) for a, b in itertools.combinations(levels[:-1], 2)
    )
    assert between_class_variance(gray, ours) == pytest.approx(best[0], rel=1e-9)


def test_phase_order_is_increasing_gray_level() -> None:
    gray = three_level_image(np.random.default_rng(3))
    for method in ("multiotsu", "kmeans", "bins"):
        result = segment(gray, SegmentParams(n_phases=3, method=method))  # type: ignore[arg-type]
        labels = result.labels.ravel()
        assert labels[:3000].mean() == pytest.approx(1, abs=0.01), method
        assert labels[3000:5000].mean() == pytest.approx(2, abs=0.01), method
        assert labels[5000:].mean() == pytest.approx(3, abs=0.01), method


def test_bins_follow_the_original_rule() -> None:
    gray = np.arange(0, 200, dtype=np.uint8).reshape(10, 20)
    result = segment(gray, SegmentParams(n_phases=4, method="bins"))
    _counts, edges = np.histogram(gray, bins=4)
    expected = 1 + np.clip(np.searchsorted(edges, gray, side="right") - 1, 0, 3)
    np.testing.assert_array_equal(result.labels, expected)


def test_kmeans_is_deterministic() -> None:
    gray = three_level_image(np.random.default_rng(4), noise=25.0)
    a = segment(gray, SegmentParams(n_phases=3, method="kmeans", seed=7))
    b = segment(gray, SegmentParams(n_phases=3, method="kmeans", seed=7))
    assert a.thresholds == b.thresholds
    np.testing.assert_array_equal(a.labels, b.labels)


def test_16bit_otsu() -> None:
    gray = np.full((40, 40), 1000, dtype=np.uint16)
    gray[10:30, 10:30] = 50000
    result = segment(gray, SegmentParams(n_phases=2, method="otsu"))
    assert result.labels[20, 20] == 2 and result.labels[0, 0] == 1
    assert 1000 <= result.thresholds[0] < 50000


def test_multiotsu_16bit_bins() -> None:
    gray = np.repeat(np.array([100, 30000, 60000], dtype=np.uint16), 300).reshape(30, 30)
    result = segment(gray, SegmentParams(n_phases=3, method="multiotsu"))
    assert np.array_equal(np.unique(result.labels.ravel()[[0, 400, 899]]), [1, 2, 3])
    hist, _last = level_histogram(gray, 1024)
    assert hist.size <= 1024


@pytest.mark.parametrize(
    "gray, n",
    [(np.full((10, 10), 7, dtype=np.uint8), 2), (np.repeat(np.array([0, 255], dtype=np.uint8), 50).reshape(10, 10), 3)],
)
def test_phase_count_the_image_cannot_support(gray: np.ndarray, n: int) -> None:
    method = "otsu" if n == 2 else "multiotsu"
    with pytest.raises(SegmentationError, match="cannot"):
        segment(gray, SegmentParams(n_phases=n, method=method))  # type: ignore[arg-type]


def test_otsu_needs_two_phases() -> None:
    with pytest.raises(ParameterError, match="otsu gives 2 phases"):
        segment(np.zeros((4, 4), np.uint8), SegmentParams(n_phases=3, method="otsu"))


def test_remove_islands() -> None:
    labels = np.ones((60, 60), dtype=np.uint8)
    labels[5:8, 5:8] = 2  # 9-pixel speck: removed
    labels[20:40, 20:40] = 2  # 400-pixel block: kept
    labels[28:31, 28:31] = 1  # 9-pixel hole inside the block: filled with 2
    cleaned, n = remove_islands(labels, 2, min_area=10)
    assert n == 18
    assert np.all(cleaned[5:8, 5:8] == 1)
    assert np.all(cleaned[20:40, 20:40] == 2)
    assert np.count_nonzero(cleaned == 2) == 400


def test_void_phase_renumbers() -> None:
    gray = three_level_image(np.random.default_rng(5))
    result = segment(gray, SegmentParams(n_phases=3, method="multiotsu", void_phases=(1,)))
    assert result.n_phases == 2 and result.segmented_phase == (2, 3)
    flat = result.labels.ravel()
    assert np.all(flat[:3000] == 0) and np.all(flat[3000:5000] == 1) and np.all(flat[5000:] == 2)


def test_label_image() -> None:
    labels = np.zeros((10, 10), dtype=np.uint8)
    labels[:5] = 1
    labels[5:, 5:] = 2
    result = segment(labels, SegmentParams(n_phases=2, method="labels"))
    np.testing.assert_array_equal(result.labels, labels)
    with pytest.raises(SegmentationError, match="labels up to 2"):
        segment(labels, SegmentParams(n_phases=3, method="labels"))
