"""Configuration: typed parameter dataclasses from YAML/JSON mappings or ``KEY=VALUE`` strings.

Unknown keys and values of the wrong type are errors that name the key, so a typo in a workflow
config fails loudly instead of silently using a default.
"""

from __future__ import annotations

import dataclasses
import os
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, TypeVar, Union

import yaml

from .errors import ParameterError
from .lattice import LatticeParams
from .clamps import ClampParams
from .model import ModelParams
from .notch import Notch, notch_from_mapping
from .preprocess import PreprocessParams
from .segment import SegmentParams
from .springs import SpringTable, laws_from_config

T = TypeVar("T")

_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def _convert(value: Any, hint: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (Union, types.UnionType):
        if value is None or (isinstance(value, str) and value.lower() in ("none", "null")):
            if type(None) in args:
                return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, where)
            except ParameterError as exc:
                errors.append(exc.message)
        raise ParameterError(errors[0] if errors else f"{where}: invalid value {value!r}")
    if origin is Literal:
        if value not in args:
            raise ParameterError(f"{where}: {value!r} is not one of {', '.join(map(str, args))}")
        return value
    if origin is tuple:
        items = value
        if isinstance(value, str):
            items = [v for v in value.replace("x", ",").split(",") if v.strip()] if value.strip() else []
        if not isinstance(items, (list, tuple)):
            raise ParameterError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], where) for v in items)
        if len(items) != len(args):
            raise ParameterError(f"{where}: expected {len(args)} values, got {len(items)}")
        return tuple(_convert(v, a, where) for v, a in zip(items, args))
    if hint is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in _TRUE | _FALSE:
            return value.lower() in _TRUE
        raise ParameterError(f"{where}: expected true or false, got {value!r}")
    if hint is int:
        if isinstance(value, bool):
            raise ParameterError(f"{where}: expected an integer, got {value!r}")
        try:
            as_float = float(value)
            if as_float != int(as_float):
                raise ValueError
            return int(as_float) if not isinstance(value, str) else int(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{where}: expected an integer, got {value!r}") from None
    if hint is float:
        if isinstance(value, bool):
            raise ParameterError(f"{where}: expected a number, got {value!r}")
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{where}: expected a number, got {value!r}") from None
    if hint is str:
        if not isinstance(value, (str, os.PathLike)):
            raise ParameterError(f"{where}: expected text, got {value!r}")
        return os.fspath(value)
    return value


def dataclass_from_mapping(cls: type[T], values: Mapping[str, Any], where: str) -> T:
    """Instantiate dataclass ``cls`` from a mapping, converting and checking every key."""
    if not isinstance(values, Mapping):
        raise ParameterError(f"{where}: expected a mapping, got {values!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(fields)})")
    kwargs = {k: _convert(v, hints[k], f"{where}.{k}") for k, v in values.items()}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ParameterError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class ImageSource:
    """A picture to convert; its physical size is pixels x pixel_size unless size is given."""

    path: str
    pixel_size: float = 1.0
    size: tuple[float, float] | None = None  # (lx, ly); must keep the image's aspect ratio


@dataclass(frozen=True)
class GeneratorSource:
    """A generated microstructure: generator name and its parameters."""

    name: str
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class OutputPaths:
    data: str
    springs: str | None = None  # default: <data stem>.springs.json
    metadata: str | None = None  # default: <data stem>.meta.json
    previews: str | None = None  # folder for stage previews; none by default
    phase_image: str | None = None  # write the phase labels as PNG (generators, segmented images)

    def resolved(self) -> "OutputPaths":
        stem = Path(self.data)
        base = stem.with_suffix("") if stem.suffix == ".data" else stem
        return OutputPaths(
            self.data,
            self.springs or f"{base}.springs.json",
            self.metadata or f"{base}.meta.json",
            self.previews,
            self.phase_image,
        )


@dataclass(frozen=True)
class Config:
    """A complete img2particle run."""

    source: ImageSource | GeneratorSource
    output: OutputPaths
    preprocess: PreprocessParams = field(default_factory=PreprocessParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    model: ModelParams = field(default_factory=ModelParams)


_SECTIONS = {"image", "generator", "output", "preprocess", "segment", "lattice", "clamps", "notches", "springs", "model"}


def config_from_mapping(data: Mapping[str, Any]) -> Config:
    """Build a :class:`Config` from a mapping (the YAML layout documented in docs/img2particle.md)."""
    if not isinstance(data, Mapping):
        raise ParameterError("config must be a mapping")
    unknown = sorted(set(data) - _SECTIONS)
    if unknown:
        raise ParameterError(f"unknown config section(s) {', '.join(unknown)} (known: {', '.join(sorted(_SECTIONS))})")
    if ("image" in data) == ("generator" in data):
        raise ParameterError("config needs exactly one of 'image' and 'generator'")
    source: ImageSource | GeneratorSource
    if "image" in data:
        image = data["image"]
        source = dataclass_from_mapping(ImageSource, {"path": image} if isinstance(image, str) else image, "image")
    else:
        gen = dict(data["generator"])
        if "name" not in gen:
            raise ParameterError("generator: needs a name")
        source = GeneratorSource(str(gen.pop("name")), gen)
    if "output" not in data:
        raise ParameterError("config needs an 'output' section (at least output.data)")
    out = data["output"]
    output = dataclass_from_mapping(OutputPaths, {"data": out} if isinstance(out, str) else out, "output")
    model_extra = dict(data.get("model", {}) or {})
    allowed = {"masses", "clamp_mass", "thickness", "drop_floating"}
    if set(model_extra) - allowed:
        raise ParameterError(
            f"model: unknown key(s) {', '.join(sorted(set(model_extra) - allowed))} (known: {', '.join(sorted(allowed))})"
        )
    notches: tuple[Notch, ...] = tuple(notch_from_mapping(n) for n in data.get("notches", []) or [])
    springs = laws_from_config(data["springs"]) if data.get("springs") else SpringTable()
    model = dataclass_from_mapping(ModelParams, model_extra, "model")
    model = dataclasses.replace(
        model,
        lattice=dataclass_from_mapping(LatticeParams, data.get("lattice", {}) or {}, "lattice"),
        clamps=dataclass_from_mapping(ClampParams, data.get("clamps", {}) or {}, "clamps"),
        notches=notches,
        springs=springs,
    )
    return Config(
        source=source,
        output=output,
        preprocess=dataclass_from_mapping(PreprocessParams, data.get("preprocess", {}) or {}, "preprocess"),
        segment=dataclass_from_mapping(SegmentParams, data.get("segment", {}) or {}, "segment"),
        model=model,
    )


def load_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a YAML (or JSON) file as a mapping; errors name the file."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ParameterError(f"cannot read config: {exc.strerror}", path) from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"not valid YAML: {exc}".replace("\n", " "), path) from None
    if not isinstance(data, dict):
        raise ParameterError("config must be a mapping", path)
    return data


def load_config(path: str | os.PathLike[str]) -> Config:
    try:
        return config_from_mapping(load_yaml(path))
    except ParameterError as exc:
        raise exc.with_source(path)
