"""Notches and cracks: regions of the model that are cut out.

A notch removes every particle inside its region (closed set) and every spring that meets the
region, so a notch narrower than the lattice spacing still separates the two faces. Shapes:

* :class:`EdgeNotch`: rectangle from an edge of the model box, ``depth`` into the model and
  ``width`` wide, centred at ``position`` along that edge (default: the edge's middle).
* :class:`Crack`: rectangle of ``length`` x ``width`` centred at ``centre`` (default: the model
  centre) with its length at ``angle`` degrees from +x (90 = perpendicular to x loading: a centre
  crack; any other angle: an inclined crack). ``width`` may be 0: a line that cuts springs.
* :class:`MaskNotch`: an image mapped onto the model box like the phase image; pixels above
  ``threshold`` are cut out; springs are cut where a point sampled every half pixel along them
  falls in the mask.

Coordinates are model units, y up, the box is [0, lx] x [0, ly].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, Mapping, Protocol

import numpy as np

from .errors import NotchError, ParameterError
from .image_io import read_gray
from .phase_field import PhaseField

Edge = Literal["bottom", "top", "left", "right"]


class Region(Protocol):
    """A resolved notch region on the model box."""

    def contains(self, xy: np.ndarray) -> np.ndarray: ...

    def meets(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether segment a[k]-b[k] has a point in the region (for each k)."""
        ...

    def near(self, xy: np.ndarray, reach: float) -> np.ndarray:
        """Whether a point is within ``reach`` of the region (a superset test is fine)."""
        ...


def _exact_cos_sin(angle_deg: float) -> tuple[float, float]:
    quarter = angle_deg / 90.0
    if quarter == round(quarter):
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(round(quarter)) % 4]
    rad = math.radians(angle_deg)
    return math.cos(rad), math.sin(rad)


@dataclass(frozen=True)
class RectRegion:
    """Closed rectangle |u| <= hu, |v| <= hv in a frame rotated by ``angle`` about (cx, cy)."""

    cx: float
    cy: float
    hu: float
    hv: float
    angle: float = 0.0

    def _local(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = _exact_cos_sin(self.angle)
        dx = xy[:, 0] - self.cx
        dy = xy[:, 1] - self.cy
        if s == 0.0:
            return c * dx, c * dy
        if c == 0.0:
            return s * dy, -s * dx
        return c * dx + s * dy, -s * dx + c * dy

    def corners(self) -> np.ndarray:
        c, s = _exact_cos_sin(self.angle)
        uv = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * [self.hu, self.hv]
        return np.column_stack([self.cx + c * uv[:, 0] - s * uv[:, 1], self.cy + s * uv[:, 0] + c * uv[:, 1]])

    def contains(self, xy: np.ndarray) -> np.ndarray:
        u, v = self._local(xy)
        return (np.abs(u) <= self.hu) & (np.abs(v) <= self.hv)

    def near(self, xy: np.ndarray, reach: float) -> np.ndarray:
        u, v = self._local(xy)
        return (np.abs(u) <= self.hu + reach) & (np.abs(v) <= self.hv + reach)

    def meets(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Liang-Barsky clipping of each segment against the closed rectangle."""
        ua, va = self._local(a)
        ub, vb = self._local(b)
        tmin = np.zeros(ua.shape)
        tmax = np.ones(ua.shape)
        ok = np.ones(ua.shape, dtype=bool)
        for p0, d, h in ((ua, ub - ua, self.hu), (va, vb - va, self.hv)):
            flat = d == 0.0
            ok &= ~flat | (np.abs(p0) <= h)
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = (-h - p0) / d
                t2 = (h - p0) / d
            lo = np.where(flat, 0.0, np.minimum(t1, t2))
            hi = np.where(flat, 1.0, np.maximum(t1, t2))
            np.maximum(tmin, lo, out=tmin)
            np.minimum(tmax, hi, out=tmax)
        return ok & (tmin <= tmax)

    def inside_box(self, extent: tuple[float, ...]) -> bool:
        corners = self.corners()
        return bool(np.all(corners >= -1e-12 * max(extent)) and np.all(corners <= np.asarray(extent[:2]) * (1 + 1e-12)))


@dataclass(frozen=True)
class MaskRegion:
    """Mask pixels (label 1) on the model box."""

    field: PhaseField

    def contains(self, xy: np.ndarray) -> np.ndarray:
        return self.field.sample(xy) > 0

    def near(self, xy: np.ndarray, reach: float) -> np.ndarray:
        return np.ones(xy.shape[0], dtype=bool)

    def meets(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        step = 0.5 * min(self.field.pixel_size)
        longest = float(np.max(np.linalg.norm(b - a, axis=1))) if a.shape[0] else 0.0
        samples = min(64, max(2, math.ceil(longest / step) + 1))
        hit = np.zeros(a.shape[0], dtype=bool)
        for t in np.linspace(0.0, 1.0, samples):
            hit |= self.contains(a + t * (b - a))
        return hit


@dataclass(frozen=True)
class EdgeNotch:
    """Rectangle cut in from one edge of the model box."""

    depth: float
    width: float
    edge: Edge = "bottom"
    position: float | None = None  # centre along the edge; default the edge's middle
    kind: Literal["edge"] = field(default="edge", init=False)

    def region(self, extent: tuple[float, ...]) -> RectRegion:
        lx, ly = extent[0], extent[1]
        if self.edge not in ("bottom", "top", "left", "right"):
            raise ParameterError(f"edge notch: unknown edge {self.edge!r} (bottom, top, left or right)")
        if not (self.depth > 0 and self.width > 0):
            raise ParameterError(f"edge notch: depth {self.depth:g} and width {self.width:g} must be > 0")
        along, across = (lx, ly) if self.edge in ("bottom", "top") else (ly, lx)
        pos = along / 2.0 if self.position is None else self.position
        if self.depth >= across:
            raise NotchError(f"edge notch depth {self.depth:g} reaches the opposite edge (model is {across:g} across)")
        if pos - self.width / 2.0 < 0.0 or pos + self.width / 2.0 > along:
            raise NotchError(
                f"edge notch of width {self.width:g} at {pos:g} does not fit the {self.edge} edge (length {along:g})"
            )
        half_depth = self.depth / 2.0
        if self.edge == "bottom":
            return RectRegion(pos, half_depth, self.width / 2.0, half_depth)
        if self.edge == "top":
            return RectRegion(pos, ly - half_depth, self.width / 2.0, half_depth)
        if self.edge == "left":
            return RectRegion(half_depth, pos, half_depth, self.width / 2.0)
        return RectRegion(lx - half_depth, pos, half_depth, self.width / 2.0)


@dataclass(frozen=True)
class Crack:
    """Interior crack: a rectangle (or, with width 0, a line) at an angle to +x."""

    length: float
    width: float = 0.0
    angle: float = 90.0  # degrees from +x, counter-clockwise; 90 is perpendicular to x loading
    centre: tuple[float, float] | None = None  # default: the model centre
    kind: Literal["crack"] = field(default="crack", init=False)

    def region(self, extent: tuple[float, ...]) -> RectRegion:
        if not (self.length > 0 and self.width >= 0):
            raise ParameterError(f"crack: length {self.length:g} must be > 0 and width {self.width:g} >= 0")
        cx, cy = (extent[0] / 2.0, extent[1] / 2.0) if self.centre is None else self.centre
        rect = RectRegion(cx, cy, self.length / 2.0, self.width / 2.0, self.angle)
        if not rect.inside_box(extent):
            raise NotchError(
                f"crack of length {self.length:g} at ({cx:g}, {cy:g}), angle {self.angle:g} reaches outside the "
                f"{extent[0]:g} x {extent[1]:g} model (use an edge notch for a crack from an edge)"
            )
        return rect


@dataclass(frozen=True)
class MaskNotch:
    """Cut out where a mask image is bright (pixels > threshold), mapped onto the model box."""

    path: str
    threshold: int = 0
    kind: Literal["mask"] = field(default="mask", init=False)

    def region(self, extent: tuple[float, ...]) -> MaskRegion:
        image = read_gray(self.path)
        height, width = image.pixels.shape
        if abs((width / height) / (extent[0] / extent[1]) - 1.0) > 0.01:
            raise NotchError(
                f"mask of {width} x {height} pixels does not have the model's aspect ratio "
                f"({extent[0]:g} x {extent[1]:g}); it is stretched over the whole model",
                self.path,
            )
        mask = (image.pixels > self.threshold).astype(np.uint8)
        if not mask.any():
            raise NotchError(f"mask has no pixel above {self.threshold}", self.path)
        return MaskRegion(PhaseField(mask, tuple(extent[:2]), 1))


Notch = EdgeNotch | Crack | MaskNotch
NOTCH_KINDS: dict[str, type[EdgeNotch] | type[Crack] | type[MaskNotch]] = {
    "edge": EdgeNotch,
    "crack": Crack,
    "mask": MaskNotch,
}


def describe(notch: Notch) -> dict[str, Any]:
    return asdict(notch)


def notch_from_mapping(spec: Mapping[str, Any]) -> Notch:
    """Build a notch from a config mapping ``{kind: edge|crack|mask, ...}``."""
    from .config import dataclass_from_mapping  # local: config imports this module

    values = dict(spec)
    kind = values.pop("kind", None)
    if kind not in NOTCH_KINDS:
        raise ParameterError(f"notch kind {kind!r}: choose one of {', '.join(NOTCH_KINDS)}")
    return dataclass_from_mapping(NOTCH_KINDS[kind], values, f"{kind} notch")


def parse_notch_spec(text: str) -> Notch:
    """Parse the command-line form ``edge:bottom,depth=300,width=20``, ``crack:length=200,width=0,angle=60,x=500,y=400``
    or ``mask:notch.png[,threshold=0]``."""
    kind, _, rest = text.partition(":")
    values: dict[str, Any] = {"kind": kind.strip()}
    items = [item.strip() for item in rest.split(",") if item.strip()] if rest else []
    if kind == "mask":
        if not items:
            raise ParameterError(f"notch {text!r}: mask needs a path: mask:FILE")
        values["path"] = items.pop(0)
    elif kind == "edge" and items and "=" not in items[0]:
        values["edge"] = items.pop(0)
    centre: dict[str, str] = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq:
            raise ParameterError(f"notch {text!r}: expected KEY=VALUE, got {item!r}")
        if key in ("x", "y") and kind == "crack":
            centre[key] = value
        else:
            values[key] = value
    if centre:
        if set(centre) != {"x", "y"}:
            raise ParameterError(f"notch {text!r}: give both x= and y= for the crack centre")
        values["centre"] = (centre["x"], centre["y"])
    return notch_from_mapping(values)
