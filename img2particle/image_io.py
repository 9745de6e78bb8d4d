"""Image input and output through OpenCV.

Images are decoded from bytes (``cv2.imdecode``) so that any path works and the input hash is
computed from exactly the bytes that were decoded. PNG, JPEG, TIFF (8 and 16 bit, first page)
and BMP are read; colour is converted to gray with OpenCV's BT.601 weights, alpha is dropped.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .errors import ImageError, OutputError

SUPPORTED_DTYPES = (np.uint8, np.uint16)


@dataclass(frozen=True)
class GrayImage:
    """A decoded gray image and where it came from."""

    pixels: np.ndarray  # (height, width), uint8 or uint16, row 0 = top of the picture
    source: str
    sha256: str
    channels: int  # channels of the file before conversion to gray

    @property
    def bit_depth(self) -> int:
        return 8 * self.pixels.dtype.itemsize


def read_gray(path: str | os.PathLike[str]) -> GrayImage:
    """Read an image file as gray levels; raise :class:`ImageError` naming the file."""
    src = os.fspath(path)
    try:
        data = Path(src).read_bytes()
    except OSError as exc:
        raise ImageError(f"cannot read image: {exc.strerror}", src) from exc
    if not data:
        raise ImageError("empty file", src)
    raw = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise ImageError("not a readable image (PNG, JPEG, TIFF or BMP expected)", src)
    if raw.size == 0:
        raise ImageError("image has no pixels", src)
    if raw.dtype not in SUPPORTED_DTYPES:
        raise ImageError(f"unsupported pixel type {raw.dtype} (8- or 16-bit unsigned expected)", src)
    channels = 1 if raw.ndim == 2 else raw.shape[2]
    gray = to_gray(raw, src)
    return GrayImage(np.ascontiguousarray(gray), src, hashlib.sha256(data).hexdigest(), channels)


def to_gray(raw: np.ndarray, source: str = "<array>") -> np.ndarray:
    """Convert an OpenCV (BGR/BGRA/gray) array to one gray channel."""
    if raw.ndim == 2:
        return raw
    conversions = {1: None, 3: cv2.COLOR_BGR2GRAY, 4: cv2.COLOR_BGRA2GRAY}
    channels = raw.shape[2]
    if channels not in conversions:
        raise ImageError(f"unsupported channel count {channels}", source)
    code = conversions[channels]
    return raw[:, :, 0] if code is None else cv2.cvtColor(raw, code)


def encode_png(pixels: np.ndarray, target: str | os.PathLike[str] = "<png>") -> bytes:
    """PNG bytes of a gray (uint8/uint16) or BGR uint8 array."""
    ok, buf = cv2.imencode(".png", pixels)
    if not ok:
        raise OutputError("OpenCV could not encode the image as PNG", target)
    return buf.tobytes()
