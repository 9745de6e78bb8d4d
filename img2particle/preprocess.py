"""Gray-level preprocessing: crop, resize, denoise, contrast normalisation (all OpenCV).

Each stage is optional and its result can be written as a preview image. Crop is in pixels of
the original picture (x to the right, y down, as any image viewer shows it). Resize changes the
resolution only: the physical size of the model is fixed by the (cropped) image and the pixel
size, see :mod:`img2particle.pipeline`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from .errors import ParameterError
from .previews import PreviewSink

DenoiseMethod = Literal["none", "gaussian", "median"]
NormalizeMethod = Literal["none", "minmax", "equalize", "clahe"]


@dataclass(frozen=True)
class PreprocessParams:
    """Image preprocessing; the default is no change at all."""

    crop: tuple[int, int, int, int] | None = None  # x, y, width, height in source pixels
    resize: tuple[int, int] | None = None  # width, height in pixels after cropping
    denoise: DenoiseMethod = "none"
    denoise_size: int = 3  # odd kernel size in pixels
    normalize: NormalizeMethod = "none"
    clahe_clip: float = 2.0
    clahe_tiles: int = 8
    invert: bool = False  # dark <-> bright, e.g. to make bright pixels phase 1

    def validate(self) -> None:
        if self.crop is not None:
            x, y, w, h = self.crop
            if x < 0 or y < 0 or w <= 0 or h <= 0:
                raise ParameterError(f"crop {self.crop}: need x, y >= 0 and width, height > 0")
        if self.resize is not None and min(self.resize) <= 0:
            raise ParameterError(f"resize {self.resize}: width and height must be > 0")
        if self.denoise not in ("none", "gaussian", "median"):
            raise ParameterError(f"unknown denoise method {self.denoise!r}")
        if self.denoise != "none" and (self.denoise_size < 3 or self.denoise_size % 2 == 0):
            raise ParameterError(f"denoise_size {self.denoise_size}: must be an odd number >= 3")
        if self.normalize not in ("none", "minmax", "equalize", "clahe"):
            raise ParameterError(f"unknown normalize method {self.normalize!r}")


def crop_region(shape: tuple[int, int], crop: tuple[int, int, int, int] | None) -> tuple[slice, slice]:
    """Row and column slices of a crop; an error if it leaves the image."""
    height, width = shape
    if crop is None:
        return slice(0, height), slice(0, width)
    x, y, w, h = crop
    if x + w > width or y + h > height:
        raise ParameterError(f"crop {crop} reaches outside the {width} x {height} image")
    return slice(y, y + h), slice(x, x + w)


def preprocess(gray: np.ndarray, params: PreprocessParams, previews: PreviewSink | None = None) -> np.ndarray:
    """Apply the configured stages in order: crop, resize, denoise, normalize, invert."""
    params.validate()
    out = gray
    if params.crop is not None:
        rows, cols = crop_region(gray.shape, params.crop)
        out = np.ascontiguousarray(out[rows, cols])
        _preview(previews, "crop", out)
    if params.resize is not None:
        width, height = params.resize
        shrink = width * height < out.shape[0] * out.shape[1]
        out = cv2.resize(out, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
        _preview(previews, "resize", out)
    if params.denoise != "none":
        out = _denoise(out, params)
        _preview(previews, "denoise", out)
    if params.normalize != "none":
        out = _normalize(out, params)
        _preview(previews, "normalize", out)
    if params.invert:
        out = np.iinfo(out.dtype).max - out
        _preview(previews, "invert", out)
    return out


def _denoise(gray: np.ndarray, params: PreprocessParams) -> np.ndarray:
    k = params.denoise_size
    if params.denoise == "gaussian":
        return cv2.GaussianBlur(gray, (k, k), 0)
    if gray.dtype == np.uint16 and k > 5:
        raise ParameterError(f"median filter of a 16-bit image supports sizes 3 and 5 only (got {k})")
    return cv2.medianBlur(gray, k)


def _normalize(gray: np.ndarray, params: PreprocessParams) -> np.ndarray:
    top = np.iinfo(gray.dtype).max
    if params.normalize == "minmax":
        return cv2.normalize(gray, None, 0, top, cv2.NORM_MINMAX)
    if params.normalize == "equalize":
        if gray.dtype != np.uint8:
            raise ParameterError("histogram equalisation needs an 8-bit image (use clahe or minmax)")
        return cv2.equalizeHist(gray)
    clahe = cv2.createCLAHE(clipLimit=params.clahe_clip, tileGridSize=(params.clahe_tiles, params.clahe_tiles))
    return clahe.apply(gray)


def _preview(previews: PreviewSink | None, stage: str, pixels: np.ndarray) -> None:
    if previews is not None:
        previews.gray(stage, pixels)
