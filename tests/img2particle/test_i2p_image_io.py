"""Image reading: formats and bit depths, colour to gray, clear errors."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from img2particle.errors import ImageError
from img2particle.image_io import read_gray


@pytest.fixture
def gradient8() -> np.ndarray:
    return np.tile(np.arange(0, 250, 5, dtype=np.uint8), (20, 1))


@pytest.mark.parametrize("suffix", [".png", ".tif", ".bmp"])
def test_lossless_8bit_round_trip(tmp_path: Path, gradient8: np.ndarray, suffix: str) -> None:
    path = tmp_path / f"img{suffix}"
    assert cv2.imwrite(str(path), gradient8)
    image = read_gray(path)
    assert image.pixels.dtype == np.uint8 and image.bit_depth == 8
    np.testing.assert_array_equal(image.pixels, gradient8)


@pytest.mark.parametrize("suffix", [".png", ".tif"])
def test_16bit_kept(tmp_path: Path, suffix: str) -> None:
    pixels = (np.arange(400, dtype=np.uint16).reshape(20, 20) * 150).astype(np.uint16)
    path = tmp_path / f"img{suffix}"
    assert cv2.imwrite(str(path), pixels)
    image = read_gray(path)
    assert image.pixels.dtype == np.uint16
    np.testing.assert_array_equal(image.pixels, pixels)


def test_jpeg_colour_to_gray(tmp_path: Path) -> None:
    bgr = np.zeros((32, 32, 3), dtype=np.uint8)
    bgr[:, 16:] = (255, 255, 255)
    path = tmp_path / "img.jpg"
    cv2.imwrite(str(path), bgr)
    image = read_gray(path)
    assert image.channels == 3 and image.pixels.shape == (32, 32)
    assert image.pixels[:, :12].max() < 30 and image.pixels[:, 20:].min() > 225


def test_bgra_png(tmp_path: Path) -> None:
    bgra = np.zeros((8, 8, 4), dtype=np.uint8)
    bgra[..., 1] = 200
    bgra[..., 3] = 255
    path = tmp_path / "alpha.png"
    cv2.imwrite(str(path), bgra)
    image = read_gray(path)
    assert image.channels == 4
    assert np.all(image.pixels == round(0.587 * 200))


def test_hash_is_of_the_file(tmp_path: Path, gradient8: np.ndarray) -> None:
    import hashlib

    path = tmp_path / "img.png"
    cv2.imwrite(str(path), gradient8)
    assert read_gray(path).sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize(
    "content, message",
    [(b"", "empty file"), (b"this is not an image", "not a readable image"), (b"\x89PNG\r\n\x1a\n broken", "not a readable image")],
)
def test_bad_files(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "bad.png"
    path.write_bytes(content)
    with pytest.raises(ImageError, match=message) as info:
        read_gray(path)
    assert str(info.value).startswith(str(path))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ImageError, match="cannot read image") as info:
        read_gray(tmp_path / "nope.png")
    assert "nope.png" in str(info.value)
