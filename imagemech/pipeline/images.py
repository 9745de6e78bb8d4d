"""Pictures the workflow draws itself, so the image-derived scenes need no download.

* ``ct-bone``: a CT-like slice of a hollow bird bone (the paper's Fig. 1): img2particle's bone
  generator gives the labels (void, dense bone, foam), each label gets a gray level, then a
  Gaussian blur (the scanner's point spread) and Gaussian noise. Segmenting it back (denoise,
  multi-Otsu) is the test of the image path.
* ``blobs``: a two-phase micrograph: a Gaussian random field smoothed over ``correlation`` pixels
  and cut at the level that gives ``area_fraction`` of the bright phase.
* ``uniform``: one gray level everywhere (a homogeneous specimen).

All randomness comes from ``numpy.random.default_rng(seed)``: the same config gives the same PNG.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np
from scipy import ndimage


def _finish(gray: np.ndarray, blur: float, noise: float, rng: np.random.Generator) -> np.ndarray:
    img = gray.astype(np.float64)
    if blur > 0:
        img = ndimage.gaussian_filter(img, blur, mode="nearest")
    if noise > 0:
        img = img + rng.normal(0.0, noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _levels(spec: Mapping[str, Any], n: int) -> np.ndarray:
    levels = list(spec["levels"])
    if len(levels) < n:
        raise ValueError(f"image kind {spec['kind']} needs {n} gray levels, got {levels}")
    return np.asarray(levels[:n], dtype=np.uint8)


def labels_of(spec: Mapping[str, Any], rng: np.random.Generator) -> np.ndarray:
    """Label image (row 0 at the top) of a spec; uint8."""
    h, w = int(spec["height"]), int(spec["width"])
    kind = spec["kind"]
    if kind == "uniform":
        return np.zeros((h, w), dtype=np.uint8)
    if kind == "blobs":
        field = ndimage.gaussian_filter(rng.standard_normal((h, w)), spec["correlation"], mode="wrap")
        cut = np.quantile(field, 1.0 - float(spec["area_fraction"]))
        return (field > cut).astype(np.uint8)
    if kind == "ct-bone":
        from img2particle import generate

        params = {"lx": float(w), "ly": float(h), "pixel_size": 1.0, "seed": int(spec["seed"])}
        params.update(spec.get("params", {}))
        labels = generate("bone", params).field.labels
        if labels.shape != (h, w):
            raise ValueError(f"bone generator gave {labels.shape[::-1]} pixels for a {w} x {h} image "
                             "(keep params.lx, params.ly equal to width, height)")
        return labels
    raise ValueError(f"unknown image kind {kind!r}")


def draw(spec: Mapping[str, Any]) -> np.ndarray:
    """The 8-bit gray picture of ``spec`` (an entry of the config's images section)."""
    rng = np.random.default_rng(int(spec["seed"]))
    labels = labels_of(spec, rng)
    n = {"uniform": 1, "blobs": 2, "ct-bone": 3}[spec["kind"]]
    gray = _levels(spec, n)[labels]
    return _finish(gray, float(spec["blur"]), float(spec["noise"]), rng)


def image_step(spec: Mapping[str, Any], png: str, meta: str) -> None:
    """Rule ``image``: draw ``spec`` into ``png`` and describe it in ``meta`` (JSON)."""
    img = draw(spec)
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise OSError(f"{png}: PNG encoding failed")
    Path(png).write_bytes(buf.tobytes())
    doc = {"spec": dict(spec), "shape": list(img.shape), "sha256": hashlib.sha256(buf.tobytes()).hexdigest(),
           "seed": int(spec["seed"]), "mean_level": float(img.mean())}
    Path(meta).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
