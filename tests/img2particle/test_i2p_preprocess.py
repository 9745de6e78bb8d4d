"""Preprocessing stages and the image-to-phase-field step (extent, crop, resize, 16-bit)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from img2particle.config import ImageSource
from img2particle.errors import ParameterError
from img2particle.pipeline import phases_from_image
from img2particle.preprocess import PreprocessParams, preprocess
from img2particle.previews import PreviewSink
from img2particle.segment import SegmentParams


def squares(dtype: type = np.uint8, low: int = 50, high: int = 200) -> np.ndarray:
    img = np.full((80, 120), low, dtype=dtype)
    img[20:60, 30:90] = high
    return img


def test_no_stage_is_identity() -> None:
    img = squares()
    assert preprocess(img, PreprocessParams()) is img


def test_crop_is_x_y_width_height_in_picture_pixels() -> None:
    img = np.arange(80 * 120, dtype=np.uint16).reshape(80, 120)
    out = preprocess(img, PreprocessParams(crop=(10, 5, 30, 20)))
    np.testing.assert_array_equal(out, img[5:25, 10:40])


def test_crop_outside_the_image() -> None:
    with pytest.raises(ParameterError, match=r"reaches outside the 120 x 80 image"):
        preprocess(squares(), PreprocessParams(crop=(100, 0, 30, 10)))


def test_resize_and_extent(tmp_path: Path) -> None:
    path = tmp_path / "sq.png"
    cv2.imwrite(str(path), squares())
    field, info = phases_from_image(
        ImageSource(str(path), pixel_size=0.5), PreprocessParams(crop=(10, 10, 100, 60), resize=(50, 30)), SegmentParams()
    )
    assert field.labels.shape == (30, 50)
    assert field.extent == (50.0, 30.0)  # the crop's 100 x 60 source pixels of size 0.5
    assert info["shape"] == [80, 120]


def test_median_removes_salt_and_gaussian_smooths() -> None:
    img = squares()
    noisy = img.copy()
    rng = np.random.default_rng(0)
    specks = rng.integers(0, img.size, 100)
    noisy.ravel()[specks] = 255
    cleaned = preprocess(noisy, PreprocessParams(denoise="median", denoise_size=3))
    assert np.count_nonzero(cleaned != img) < 10  # isolated specks gone, edges intact
    blurred = preprocess(img, PreprocessParams(denoise="gaussian", denoise_size=5))
    assert 50 < blurred[40, 30] < 200 and blurred[40, 60] == 200 and blurred[0, 0] == 50


def test_normalisations() -> None:
    img = squares(low=100, high=140)
    stretched = preprocess(img, PreprocessParams(normalize="minmax"))
    assert stretched.min() == 0 and stretched.max() == 255
    assert preprocess(img, PreprocessParams(normalize="equalize")).max() == 255
    img16 = squares(np.uint16, 1000, 3000)
    assert preprocess(img16, PreprocessParams(normalize="minmax")).max() == 65535
    assert preprocess(img16, PreprocessParams(normalize="clahe")).dtype == np.uint16
    with pytest.raises(ParameterError, match="needs an 8-bit image"):
        preprocess(img16, PreprocessParams(normalize="equalize"))


def test_invert_swaps_the_phase_order() -> None:
    out = preprocess(squares(), PreprocessParams(invert=True))
    assert out[0, 0] == 205 and out[40, 60] == 55


@pytest.mark.parametrize(
    "params, message",
    [
        (PreprocessParams(crop=(0, 0, 0, 5)), "width, height > 0"),
        (PreprocessParams(resize=(0, 10)), "must be > 0"),
        (PreprocessParams(denoise="median", denoise_size=4), "odd number"),
    ],
)
def test_bad_parameters(params: PreprocessParams, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        preprocess(squares(), params)


def test_16bit_tiff_to_phases(tmp_path: Path) -> None:
    path = tmp_path / "deep.tif"
    cv2.imwrite(str(path), squares(np.uint16, 2000, 60000))
    field, info = phases_from_image(ImageSource(str(path)), PreprocessParams(), SegmentParams())
    assert info["bit_depth"] == 16
    assert field.labels[40, 60] == 2 and field.labels[0, 0] == 1


def test_bright_first_order(tmp_path: Path) -> None:
    path = tmp_path / "sq.bmp"
    cv2.imwrite(str(path), squares())
    field, _ = phases_from_image(ImageSource(str(path)), PreprocessParams(), SegmentParams(method="bins", order="bright-first"))
    assert field.labels[40, 60] == 1 and field.labels[0, 0] == 2  # brightest bin = phase 1, as the original


def test_preview_sink_numbers_stages(tmp_path: Path) -> None:
    sink = PreviewSink(tmp_path / "p")
    preprocess(squares(), PreprocessParams(crop=(0, 0, 100, 60), denoise="gaussian", invert=True), sink)
    assert [p.name for p in sink.written] == ["01_crop.png", "02_denoise.png", "03_invert.png"]
    assert cv2.imread(str(sink.written[0]), cv2.IMREAD_UNCHANGED).shape == (60, 100)
