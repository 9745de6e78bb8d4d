"""Property tests (hypothesis) of img2particle end to end, from random pictures (8- and 16-bit, any
size from 4 pixels, regions of random gray levels with noise) and random parameters, valid or not,
through ``img2particle.pipeline.run`` as the workflow calls it. Every run either

* writes a model whose files agree with each other (data file, springs sidecar, metadata and its
  checksum), whose data file the engine reads back exactly (culsm ``read_data`` + ``write_data``),
  and which the same inputs reproduce byte for byte; or
* fails with one typed ``Img2ParticleError`` line and writes nothing.

test_i2p_properties.py checks the model's geometry (lattice sites, springs, notches) against
independent computations; this file checks the whole conversion's contract. The example count goes
to the faults table of docs/faults.md; examples are derandomized so the count is the same in every
run.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fault_tally import run_counted

from imagemech.io.datafile import read_data
from img2particle.config import config_from_mapping
from img2particle.errors import Img2ParticleError
from img2particle.pipeline import run

EXAMPLES = 50


@st.composite
def pictures(draw: st.DrawFn) -> np.ndarray:
    """Blocks of random gray levels (regions, not only specks), plus noise; 8 or 16 bits."""
    depth = draw(st.sampled_from([np.uint8, np.uint16]))
    top = int(np.iinfo(depth).max)
    rows, cols, block = draw(st.integers(1, 6)), draw(st.integers(1, 6)), draw(st.integers(1, 8))
    h, w = max(4, rows * block), max(4, cols * block)
    levels = np.array(draw(st.lists(st.integers(0, top), min_size=rows * cols, max_size=rows * cols)), dtype=np.float64)
    image = np.kron(levels.reshape(rows, cols), np.ones((block, block)))
    image = np.pad(image, ((0, h - image.shape[0]), (0, w - image.shape[1])), mode="edge")
    noise = draw(st.sampled_from([0.0, 0.02, 0.2])) * top
    seed = draw(st.integers(0, 2**16))
    image += np.random.default_rng(seed).normal(0.0, 1.0, image.shape) * noise
    return np.clip(image, 0, top).astype(depth)


# One value outside its valid range, for the examples that must be refused: (section, key, value).
BREAKERS = [("preprocess", "denoise_size", 4), ("clamps", "width", 0.0), ("lattice", "spacing", -1.0),
            ("segment", "n_phases", 0), ("segment", "connectivity", 5), ("lattice", "kind", "hexagonal")]


@st.composite
def parameters(draw: st.DrawFn, extent: tuple[float, float], depth: type) -> dict[str, Any]:
    """Config sections, valid in four examples of five; the fifth has one value out of range."""
    method = draw(st.sampled_from(["otsu", "multiotsu", "kmeans", "bins"]))
    # The default spring table covers phases 1 and 2, shell 1: more would need a springs section.
    n_phases = 2 if method in ("otsu", "multiotsu") else draw(st.integers(1, 2))
    kind = draw(st.sampled_from(["triangular", "square"]))
    normalize = ["none", "minmax", "clahe"] + (["equalize"] if depth == np.uint8 else [])
    params: dict[str, Any] = {
        "preprocess": {"denoise": draw(st.sampled_from(["none", "median", "gaussian"])),
                       "denoise_size": draw(st.sampled_from([3, 5])),
                       "normalize": draw(st.sampled_from(normalize)), "invert": draw(st.booleans())},
        "segment": {"method": method, "n_phases": n_phases,
                    "order": draw(st.sampled_from(["dark-first", "bright-first"])),
                    "min_island_area": draw(st.integers(0, 12)),
                    "void_phases": draw(st.sampled_from([[], [1], [2]])) if n_phases == 2 else []},
        # Up to a sixth of the picture: room for two clamp margins of up to two spacings.
        "lattice": {"kind": kind, "spacing": draw(st.floats(min(extent) / 30, min(extent) / 6))},
        "clamps": {"axis": draw(st.sampled_from(["x", "y", "none"])), "width": draw(st.sampled_from([1.0, 2.0]))},
    }
    if draw(st.integers(0, 4)) == 0:
        section, key, value = draw(st.sampled_from(BREAKERS))
        params[section][key] = value
    return params


def outputs(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()} - {"picture.png", "again"}


def engine_reads_back(culsm: Path, folder: Path, spring_types: int) -> str:
    """'' when culsm reads the data file and writes the same atoms and springs back, else why not.
    Every spring type gets a law that no spring exceeds (write_data leaves out broken springs,
    and a spring of an undefined type counts as one)."""
    laws = "".join(f"bond {t} leb 1 1 1e300\n" for t in range(1, spring_types + 1))
    script = f"read_data model.data\n{laws}write_data back.data\n"
    res = subprocess.run([str(culsm), "--quiet"], cwd=folder, input=script, capture_output=True, text=True, timeout=60,
                         check=False)
    if res.returncode != 0:
        return f"culsm exit {res.returncode}: {res.stderr.strip()}"
    a, b = read_data(folder / "model.data"), read_data(folder / "back.data")
    same = (np.array_equal(a.ids, b.ids) and np.array_equal(a.types, b.types) and np.array_equal(a.x, b.x)
            and np.array_equal(np.sort(np.sort(a.bonds, axis=1), axis=0), np.sort(np.sort(b.bonds, axis=1), axis=0)))
    (folder / "back.data").unlink()
    return "" if same else "the engine's write_data differs from the data file it read"


def check_model(folder: Path, extent: tuple[float, float]) -> None:
    data = read_data(folder / "model.data")
    meta = json.loads((folder / "model.meta.json").read_text())
    springs = json.loads((folder / "model.springs.json").read_text())
    assert np.array_equal(data.ids, np.arange(1, data.natoms + 1))
    assert data.types.min() >= 1 and data.types.max() <= data.natomtypes
    assert np.all(data.x[:, :2] >= -1e-9) and np.all(data.x[:, 0] <= extent[0] + 1e-9)
    assert np.all(data.x[:, 1] <= extent[1] + 1e-9)
    ends = np.sort(data.bonds, axis=1)
    assert np.all(ends[:, 0] != ends[:, 1]) and np.all((ends >= 1) & (ends <= data.natoms))
    assert len(np.unique(ends, axis=0)) == data.nbonds  # each spring once
    assert data.bond_types.min(initial=1) >= 1 and data.bond_types.max(initial=1) <= data.nbondtypes
    digest = hashlib.sha256((folder / "model.data").read_bytes()).hexdigest()
    assert meta["outputs"]["data"]["sha256"] == digest
    assert springs, "empty springs sidecar"


def test_random_pictures_convert_or_fail_cleanly(tmp_path_factory: pytest.TempPathFactory, culsm_bin: Path,
                                                 record_property) -> None:
    examples = 0

    @settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(st.data())
    def prop(data: st.DataObject) -> None:
        nonlocal examples
        picture = data.draw(pictures())
        pixel = data.draw(st.sampled_from([0.5, 1.0, 2.5]))
        extent = (picture.shape[1] * pixel, picture.shape[0] * pixel)
        params = data.draw(parameters(extent, picture.dtype.type))
        examples += 1  # drawn in full (hypothesis drops examples that overrun its buffer)
        folder = tmp_path_factory.mktemp("i2p")
        assert cv2.imwrite(str(folder / "picture.png"), picture)

        def convert(where: Path) -> None:
            mapping = {**params, "image": {"path": str(folder / "picture.png"), "pixel_size": pixel},
                       "output": {"data": str(where / "model.data")}}
            run(config_from_mapping(mapping), durable=False)

        try:
            convert(folder)
        except Img2ParticleError as exc:
            assert "\n" not in str(exc) and str(exc).strip(), repr(str(exc))
            assert outputs(folder) == set(), f"{exc}: left {sorted(outputs(folder))}"
            return
        assert outputs(folder) == {"model.data", "model.springs.json", "model.meta.json"}
        check_model(folder, extent)
        assert engine_reads_back(culsm_bin, folder, read_data(folder / "model.data").nbondtypes) == ""
        (folder / "again").mkdir()
        convert(folder / "again")
        for name in ("model.data", "model.springs.json"):
            assert (folder / "again" / name).read_bytes() == (folder / name).read_bytes().replace(
                str(folder).encode(), str(folder / "again").encode()), name

    run_counted(prop, record_property, "property: img2particle",
                "random 8/16-bit pictures and parameters (valid or not) through the whole conversion: "
                "consistent files the engine reads back exactly, or one typed error and no files", lambda: examples)
