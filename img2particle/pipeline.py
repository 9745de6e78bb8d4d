"""The API the workflow calls: source -> phase field -> particle model -> files.

>>> result = run(load_config("lattice.yaml"))                          # doctest: +SKIP
>>> field, info = phases_from_image(ImageSource("bone.png"), PreprocessParams(), SegmentParams())  # doctest: +SKIP
>>> model = build_model(field, ModelParams())                          # doctest: +SKIP
>>> write_outputs(model, OutputPaths("model.data"), metadata)          # doctest: +SKIP
"""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from .atomic import StagedOutputs
from .config import Config, GeneratorSource, ImageSource, OutputPaths
from .datafile import write_lammps_data
from .clamps import ClampParams
from .errors import Img2ParticleError, OutputError, ParameterError
from .generators import generate
from .image_io import encode_png, read_gray
from .metadata import FORMAT, array_sha256, environment, fractions, git_commit, model_summary, to_jsonable, tool_version
from .model import ModelParams, ParticleModel, build_model
from .notch import MaskNotch
from .phase_field import PhaseField
from .preprocess import PreprocessParams, crop_region, preprocess
from .previews import PreviewSink
from .segment import SegmentParams, segment
from .sidecar import dumps, springs_document

log = logging.getLogger(__name__)


@contextmanager
def stage(name: str, timings: dict[str, float]) -> Iterator[None]:
    start = time.perf_counter()
    yield
    timings[name] = time.perf_counter() - start
    log.info("%-10s %8.3f s", name, timings[name])


@dataclass(frozen=True)
class RunResult:
    model: ParticleModel
    outputs: OutputPaths
    metadata: dict[str, Any]
    timings: dict[str, float]


def image_extent(source: ImageSource, shape: tuple[int, int]) -> tuple[float, float]:
    """Physical (lx, ly) of an image of ``shape`` (height, width) pixels."""
    height, width = shape
    if source.size is None:
        if not source.pixel_size > 0:
            raise ParameterError(f"pixel_size {source.pixel_size}: must be > 0")
        return (width * source.pixel_size, height * source.pixel_size)
    lx, ly = source.size
    if not (lx > 0 and ly > 0):
        raise ParameterError(f"size {source.size}: both sides must be > 0")
    if abs((lx / ly) / (width / height) - 1.0) > 0.01:
        log.warning("size %g x %g changes the image's aspect ratio %d x %d: pixels are not square", lx, ly, width, height)
    return (float(lx), float(ly))


def phases_from_image(
    source: ImageSource,
    pre: PreprocessParams,
    seg: SegmentParams,
    previews: PreviewSink | None = None,
) -> tuple[PhaseField, dict[str, Any]]:
    """Read, preprocess and segment an image; errors name the image file."""
    try:
        image = read_gray(source.path)
        if previews is not None:
            previews.gray("gray", image.pixels)
        rows, cols = crop_region(image.pixels.shape, pre.crop)
        extent = image_extent(source, (rows.stop - rows.start, cols.stop - cols.start))
        gray = preprocess(image.pixels, pre, previews)
        result = segment(gray, seg, previews)
    except Img2ParticleError as exc:
        raise exc.with_source(source.path)
    field = PhaseField(result.labels, extent, result.n_phases)
    info = {
        "kind": "image",
        "path": source.path,
        "sha256": image.sha256,
        "shape": list(image.pixels.shape),
        "bit_depth": image.bit_depth,
        "channels": image.channels,
        "segmentation": {
            "phase_order": "label value" if seg.method == "labels" else seg.order,
            "thresholds": list(result.thresholds),
            "segmented_phase_of_model_phase": list(result.segmented_phase),
            "island_pixels": result.island_pixels,
        },
    }
    return field, info


def build_metadata(
    config: Config, model: ParticleModel, field: PhaseField, source_info: dict[str, Any]
) -> dict[str, Any]:
    params = {
        "source": to_jsonable(config.source),
        "preprocess": to_jsonable(config.preprocess) if isinstance(config.source, ImageSource) else None,
        "segment": to_jsonable(config.segment) if isinstance(config.source, ImageSource) else None,
        "model": to_jsonable(config.model),
    }
    seeds: dict[str, int] = {}
    if isinstance(config.source, ImageSource):
        if config.segment.method == "kmeans":
            seeds["kmeans"] = config.segment.seed
    elif "seed" in source_info.get("params", {}):
        seeds["generator"] = source_info["params"]["seed"]
    return {
        "format": FORMAT,
        "tool": {"name": "img2particle", "version": tool_version(), "git_commit": git_commit()},
        "environment": environment(),
        "input": source_info,
        "seeds": seeds,
        "phase_field": {
            "shape": list(field.labels.shape),
            "extent": list(field.extent),
            "n_phases": field.n_phases,
            "labels_sha256": array_sha256(field.labels),
        },
        "parameters": params,
        "model": model_summary(model),
        "fractions": fractions(model),
    }


def write_outputs(
    model: ParticleModel,
    outputs: OutputPaths,
    metadata: dict[str, Any],
    clamps: ClampParams,
    field: PhaseField | None = None,
    durable: bool = True,
) -> dict[str, Any]:
    """Write data file, springs sidecar, metadata (and phase image) all-or-nothing."""
    out = outputs.resolved()
    assert out.springs is not None and out.metadata is not None
    title = f"LAMMPS data file (atom_style bond) by img2particle {tool_version()}"
    if "sha256" in metadata.get("input", {}):
        title += f", input sha256 {metadata['input']['sha256'][:16]}"
    with StagedOutputs(durable=durable) as staged:
        handle = staged.open(out.data)
        try:
            digest = write_lammps_data(handle, model, title)
            size = handle.tell()
        except OSError as exc:
            raise OutputError(f"cannot write: {exc.strerror}", out.data) from exc
        staged.write_bytes(out.springs, dumps(springs_document(model, clamps, out.data)))
        metadata = dict(metadata)
        metadata["outputs"] = {
            "data": {"path": out.data, "sha256": digest, "bytes": size},
            "springs": out.springs,
            "phase_image": out.phase_image,
        }
        if out.phase_image is not None and field is not None:
            staged.write_bytes(out.phase_image, encode_png(field.labels, out.phase_image))
        staged.write_bytes(out.metadata, dumps(metadata))
        staged.commit()
    return metadata


def _validate_early(config: Config) -> None:
    """Cheap parameter checks before any heavy work; errors name the parameter, not a file."""
    config.model.lattice.validate()
    config.model.clamps.validate()
    if isinstance(config.source, ImageSource):
        config.preprocess.validate()
        config.segment.validate()
    _check_output_paths(config)


def _check_output_paths(config: Config) -> None:
    """Outputs must be distinct files and must not overwrite an input."""
    out = config.output.resolved()
    targets = {"data": out.data, "springs": out.springs, "metadata": out.metadata, "phase image": out.phase_image}
    seen: dict[Path, str] = {}
    inputs = {Path(n.path).resolve(): "mask notch" for n in config.model.notches if isinstance(n, MaskNotch)}
    if isinstance(config.source, ImageSource):
        inputs[Path(config.source.path).resolve()] = "input image"
    for name, target in targets.items():
        if target is None:
            continue
        path = Path(target).resolve()
        if path in seen:
            raise ParameterError(f"{name} output and {seen[path]} output are the same file", target)
        if path in inputs:
            raise ParameterError(f"{name} output would overwrite the {inputs[path]}", target)
        if path.is_dir():
            raise ParameterError(f"{name} output is a folder", target)
        seen[path] = name


def run(config: Config, durable: bool = True) -> RunResult:
    """Run a whole conversion as configured; nothing is written unless everything succeeds."""
    timings: dict[str, float] = {}
    where = config.source.path if isinstance(config.source, ImageSource) else f"generator {config.source.name}"
    _validate_early(config)
    previews = PreviewSink(config.output.previews) if config.output.previews else None
    with stage("phases", timings):
        if isinstance(config.source, ImageSource):
            field, info = phases_from_image(config.source, config.preprocess, config.segment, previews)
        else:
            assert isinstance(config.source, GeneratorSource)
            try:
                generated = generate(config.source.name, config.source.params)
            except Img2ParticleError as exc:
                raise exc.with_source(where)
            field, info = generated.field, generated.describe()
            if previews is not None:
                previews.labels("generated", field.labels, field.n_phases)
    with stage("model", timings):
        try:
            model = build_model(field, config.model)
        except Img2ParticleError as exc:
            raise exc.with_source(where)
    if previews is not None:
        previews.particles("model", model.positions, model.atom_type, model.n_phases, field.extent, model.lattice.spacing)
    metadata = build_metadata(config, model, field, info)
    with stage("write", timings):
        metadata = write_outputs(model, config.output, metadata, config.model.clamps, field, durable)
    return RunResult(model, config.output.resolved(), metadata, timings)


__all__ = [
    "ModelParams",
    "PreprocessParams",
    "RunResult",
    "SegmentParams",
    "build_metadata",
    "build_model",
    "image_extent",
    "phases_from_image",
    "run",
    "write_outputs",
]
