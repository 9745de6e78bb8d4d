"""Config mappings: typed conversion, and typos that fail loudly instead of using a default."""

from __future__ import annotations

from pathlib import Path

import pytest

from img2particle.config import GeneratorSource, ImageSource, config_from_mapping, load_config
from img2particle.errors import ParameterError
from img2particle.notch import Crack, EdgeNotch


def base(**extra: object) -> dict[str, object]:
    return {"image": "a.png", "output": "m.data", **extra}


def test_full_mapping() -> None:
    config = config_from_mapping(
        base(
            preprocess={"crop": [1, 2, 30, 40], "denoise": "gaussian", "denoise_size": 5},
            segment={"n_phases": 3, "method": "multiotsu", "void_phases": [1], "order": "bright-first"},
            lattice={"kind": "square", "spacing": "2.5", "shells": 2},
            clamps={"axis": "y", "width": 3},
            notches=[{"kind": "edge", "depth": 10, "width": 2, "edge": "left"}, {"kind": "crack", "length": 5, "centre": [4, 5]}],
            springs=[{"phases": [1, 1], "K": 1, "RC": 3}],
            model={"masses": "1,2", "thickness": 2},
        )
    )
    assert config.source == ImageSource("a.png")
    assert config.output.resolved().springs == "m.springs.json" and config.output.resolved().metadata == "m.meta.json"
    assert config.preprocess.crop == (1, 2, 30, 40)
    assert config.segment.void_phases == (1,) and config.segment.order == "bright-first"
    assert config.model.lattice.spacing == 2.5 and config.model.clamps.axis == "y"
    assert config.model.notches == (EdgeNotch(10.0, 2.0, "left"), Crack(5.0, centre=(4.0, 5.0)))
    assert config.model.masses == (1.0, 2.0) and config.model.springs.builtin is False


def test_generator_source() -> None:
    config = config_from_mapping({"generator": {"name": "foam", "porosity": 0.5}, "output": {"data": "f.data"}})
    assert config.source == GeneratorSource("foam", {"porosity": 0.5})


@pytest.mark.parametrize(
    "mapping, message",
    [
        (base(lattice={"spacng": 3}), r"lattice: unknown key\(s\) spacng"),
        (base(latice={"spacing": 3}), r"unknown config section\(s\) latice"),
        (base(lattice={"spacing": "ten"}), r"lattice.spacing: expected a number, got 'ten'"),
        (base(segment={"n_phases": 2.5}), r"segment.n_phases: expected an integer"),
        (base(segment={"method": "watershed"}), r"segment.method: 'watershed' is not one of"),
        (base(preprocess={"crop": [1, 2, 3]}), r"preprocess.crop: expected 4 values, got 3"),
        (base(notches=[{"kind": "hole"}]), r"notch kind 'hole'"),
        (base(notches=[{"kind": "edge", "depth": 3}]), r"edge notch: .*width"),
        (base(springs=[{"phases": [1], "K": 1, "RC": 2}]), r"spring.phases: expected 2 values"),
        (base(model={"mass": 2}), r"model: unknown key\(s\) mass"),
        ({"output": "m.data"}, r"exactly one of 'image' and 'generator'"),
        ({"image": "a.png", "generator": {"name": "foam"}, "output": "m.data"}, r"exactly one of"),
        ({"image": "a.png"}, r"needs an 'output' section"),
    ],
)
def test_mistakes_name_the_key(mapping: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        config_from_mapping(mapping)


def test_config_file_errors_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("image: a.png\noutput: m.data\nlattice: {spacing: [\n")
    with pytest.raises(ParameterError, match="not valid YAML") as info:
        load_config(path)
    assert str(info.value).startswith(str(path))
    path.write_text("image: a.png\noutput: m.data\nlattice: {kind: hexagon}\n")
    with pytest.raises(ParameterError, match="lattice.kind") as info:
        load_config(path)
    assert str(info.value).startswith(str(path))
    with pytest.raises(ParameterError, match="cannot read config"):
        load_config(tmp_path / "missing.yaml")
