"""The command line: outputs, metadata, and every bad input of the issue (one-line error, no file)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
import pytest
import yaml
from i2p_support import files_in, read_data

import img2particle.pipeline
from img2particle import tool_version
from img2particle.cli import main

Runner = Callable[..., tuple[int, str]]


@pytest.fixture
def two_level_png(tmp_path: Path) -> Path:
    img = np.full((60, 90), 220, dtype=np.uint8)
    img[20:40, 30:60] = 30
    path = tmp_path / "two.png"
    cv2.imwrite(str(path), img)
    return path


def test_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    out = capsys.readouterr().out
    assert exit_info.value.code == 0
    assert "usage: img2particle" in out and "--spacing" in out and "--notch" in out


def test_no_arguments_is_a_usage_error(run_cli: Runner) -> None:
    code, err = run_cli()
    assert code == 1 and "give an IMAGE" in err


def test_conversion_writes_three_files(run_cli: Runner, disc_png: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    code, err = run_cli(disc_png, "-o", out / "model.data", "-s", "6", "--notch", "edge:bottom,depth=50,width=10")
    assert code == 0, err
    assert files_in(out) == ["model.data", "model.meta.json", "model.springs.json"]
    meta = json.loads((out / "model.meta.json").read_text())
    data = read_data(out / "model.data")
    assert meta["tool"] == {"name": "img2particle", "version": tool_version(), "git_commit": meta["tool"]["git_commit"]}
    assert meta["input"]["sha256"] == hashlib.sha256(disc_png.read_bytes()).hexdigest()
    assert meta["outputs"]["data"]["sha256"] == hashlib.sha256((out / "model.data").read_bytes()).hexdigest()
    assert meta["model"]["atoms"] == data.counts["atoms"] == sum(meta["model"]["atoms_per_type"].values())
    assert meta["model"]["bonds"] == data.counts["bonds"] == sum(meta["model"]["bonds_per_type"].values())
    types, counts = np.unique(data.atoms[:, 2].astype(int), return_counts=True)
    assert {str(t): int(c) for t, c in zip(types, counts)} == {k: v for k, v in meta["model"]["atoms_per_type"].items() if v}
    assert meta["parameters"]["model"]["lattice"]["spacing"] == 6.0
    assert meta["parameters"]["model"]["notches"][0]["kind"] == "edge"
    fr = meta["fractions"]
    assert len(fr["image_area"]) == len(fr["lattice_sites"]) == len(fr["sampling_error"]) == 3
    assert sum(fr["image_area"]) == pytest.approx(1.0, abs=1e-12)
    sidecar = json.loads((out / "model.springs.json").read_text())
    assert [b["phases"] for b in sidecar["bond_types"]] == [[1, 1], [1, 2], [2, 2]]
    assert sidecar["clamps"] == {"axis": "x", "width_in_spacings": 2.0, "lower_type": 3, "upper_type": 4}
    assert "particles" in err  # summary line on stderr


def test_same_input_same_bytes(run_cli: Runner, disc_png: Path, tmp_path: Path) -> None:
    for name in ("a", "b"):
        assert run_cli(disc_png, "-o", tmp_path / name / "m.data", "-s", "8", "-q")[0] == 0
    for suffix in ("m.data", "m.springs.json"):
        assert (tmp_path / "a" / suffix).read_bytes() == (tmp_path / "b" / suffix).read_bytes()
    meta_a = json.loads((tmp_path / "a" / "m.meta.json").read_text())
    meta_b = json.loads((tmp_path / "b" / "m.meta.json").read_text())
    for meta in (meta_a, meta_b):  # only the output paths differ
        meta["outputs"] = meta["outputs"]["data"]["sha256"]
    assert meta_a == meta_b


def test_config_file_and_overrides(run_cli: Runner, disc_png: Path, tmp_path: Path) -> None:
    config = {
        "image": {"path": str(disc_png), "pixel_size": 2.0},
        "output": {"data": str(tmp_path / "cfg.data")},
        "segment": {"method": "kmeans", "n_phases": 2, "seed": 3},
        "lattice": {"kind": "square", "spacing": 12.0, "shells": 2},
        "springs": [
            {"phases": [a, b], "K": 1.0, "epsc": 0.1, "shell": s} for s in (1, 2) for a, b in ((1, 1), (1, 2), (2, 2))
        ],
    }
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(config))
    code, err = run_cli("--config", path, "-s", "10", "-q")
    assert code == 0, err
    meta = json.loads((tmp_path / "cfg.meta.json").read_text())
    assert meta["parameters"]["model"]["lattice"] == {"kind": "square", "spacing": 10.0, "shells": 2}
    assert meta["model"]["box"][0] == [0.0, 600.0]  # 300 pixels of size 2
    assert meta["seeds"] == {"kmeans": 3}


def test_previews(run_cli: Runner, disc_png: Path, tmp_path: Path) -> None:
    previews = tmp_path / "previews"
    code, err = run_cli(
        disc_png, "-o", tmp_path / "m.data", "--preview-dir", previews, "--denoise", "median",
        "--normalize", "minmax", "--crop", "10", "10", "280", "180", "--min-island", "20", "-q",
    )
    assert code == 0, err
    assert files_in(previews) == [
        "01_gray.png", "02_crop.png", "03_denoise.png", "04_normalize.png", "05_segment.png", "06_islands.png", "07_model.png"
    ]
    assert cv2.imread(str(previews / "02_crop.png"), cv2.IMREAD_UNCHANGED).shape == (180, 280)


def test_generator_run(run_cli: Runner, tmp_path: Path) -> None:
    code, err = run_cli(
        "--generator", "poisson-composite", "--gen", "lx=300", "--gen", "ly=200", "--gen", "radius=15",
        "--gen", "area_fraction=0.25", "--seed", "4", "-o", tmp_path / "pc.data", "--phase-image", tmp_path / "pc.png", "-s", "5", "-q",
    )
    assert code == 0, err
    meta = json.loads((tmp_path / "pc.meta.json").read_text())
    assert meta["input"]["kind"] == "generator" and meta["seeds"] == {"generator": 4}
    labels = cv2.imread(str(tmp_path / "pc.png"), cv2.IMREAD_UNCHANGED)
    assert labels.shape == (200, 300)
    assert np.count_nonzero(labels == 2) / labels.size == pytest.approx(meta["fractions"]["image_area"][2], abs=1e-15)


# -- bad input: a one-line error naming the file or parameter, a non-zero exit, no output file --


def write(path: Path, content: bytes | np.ndarray) -> Path:
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        cv2.imwrite(str(path), content)
    return path


BAD = [
    # (name, inputs to create, arguments (OUT = output data file), exit code, message)
    ("missing image", {}, ["nope.png"], 2, "nope.png: cannot read image: No such file"),
    ("empty file", {"e.png": b""}, ["e.png"], 2, "e.png: empty file"),
    ("not an image", {"t.png": b"just some text"}, ["t.png"], 2, "t.png: not a readable image"),
    ("truncated PNG", {"c.png": b"\x89PNG\r\n\x1a\n\x00\x00"}, ["c.png"], 2, "c.png: not a readable image"),
    ("blank image", {"u.png": np.full((40, 40), 9, np.uint8)}, ["u.png"], 2, "u.png: image has 1 distinct gray level(s); cannot segment into 2 phases"),
    ("too many phases", {"two.png": None}, ["two.png", "-t", "3", "--segment", "multiotsu"], 2, "cannot segment into 3 phases"),
    ("empty bin", {"b.png": np.repeat(np.array([30, 40, 220], np.uint8), 300).reshape(30, 30)}, ["b.png", "-t", "3", "--segment", "bins"], 2,
     "b.png: phase(s) [2] of 3 are empty after segmentation; the image cannot support 3 phases"),
    ("kmeans phases", {"two.png": None}, ["two.png", "-t", "4", "--segment", "kmeans"], 2, "cannot segment into 4 phases"),
    ("otsu phases", {"two.png": None}, ["two.png", "-t", "3"], 2, "command line: otsu gives 2 phases"),
    ("deep notch", {"two.png": None}, ["two.png", "-s", "4", "--notch", "edge:bottom,depth=60,width=5"], 2, "reaches the opposite edge"),
    ("wide notch", {"two.png": None}, ["two.png", "-s", "4", "--notch", "edge:top,depth=10,width=100"], 2, "does not fit the top edge"),
    ("long crack", {"two.png": None}, ["two.png", "-s", "4", "--notch", "crack:length=70"], 2, "reaches outside the 90 x 60 model"),
    ("zero spacing", {"two.png": None}, ["two.png", "-s", "0"], 2, "command line: lattice spacing 0: must be > 0"),
    ("negative spacing", {"two.png": None}, ["two.png", "-s", "-2.5"], 2, "lattice spacing -2.5: must be > 0"),
    ("huge spacing", {"two.png": None}, ["two.png", "-s", "70"], 2, "model x size 90 holds fewer than 2 lattice sites"),
    ("clamps overlap", {"two.png": None}, ["two.png", "-s", "30"], 2, "clamp margins of 2 spacings overlap"),
    ("all notched", {"two.png": None, "all.png": np.full((6, 9), 255, np.uint8)}, ["two.png", "-s", "4", "--notch", "mask:all.png"], 2, "no particles left"),
    ("all void", {"two.png": None}, ["two.png", "-s", "4", "--void-phase", "2", "--clamp-axis", "none", "--notch", "edge:left,depth=89,width=59"], 2, "no particles left"),
    ("mask shape", {"two.png": None, "m.png": np.full((10, 10), 255, np.uint8)}, ["two.png", "--notch", "mask:m.png"], 2, "m.png: mask of 10 x 10 pixels does not have the model's aspect ratio"),
    ("3 phases, built-in springs", {"b.png": np.repeat(np.array([30, 120, 220], np.uint8), 300).reshape(30, 30)},
     ["b.png", "-t", "3", "--segment", "multiotsu", "-s", "3"], 2, "built-in spring table: no spring parameters for phases (1, 3)"),
    ("bad spring file", {"two.png": None, "k.yaml": b"springs:\n- {phases: [1, 1], K: -1, RC: 5}\n- {phases: [1, 2], K: 1, RC: 5}\n- {phases: [2, 2], K: 1, RC: 5}\n"},
     ["two.png", "-s", "4", "--springs", "k.yaml"], 2, "spring table: spring phases (1, 1) shell 1: K -1.0 must be > 0"),
    ("overwrite input", {"two.png": None}, ["two.png", "-o", "two.png"], 2, "would overwrite the input image"),
    ("same outputs", {"two.png": None}, ["two.png", "--springs-out", "OUT"], 2, "springs output and data output are the same file"),
    ("bad option value", {"two.png": None}, ["two.png", "--gen", "x=1"], 2, "--gen needs --generator"),
    ("bad generator value", {}, ["--generator", "foam", "--gen", "porosity=1.5"], 2, "generator foam: porosity 1.5: must be in (0, 1)"),
    ("unwritable output", {"two.png": None}, ["two.png", "-o", "/proc/no/such/dir/m.data"], 4, "cannot create output"),
]


@pytest.mark.parametrize("name, inputs, args, code, message", BAD, ids=[b[0] for b in BAD])
def test_bad_input(
    name: str, inputs: dict[str, bytes | np.ndarray | None], args: list[str], code: int, message: str,
    run_cli: Runner, two_level_png: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    for file, content in inputs.items():
        if content is None:
            (work / file).write_bytes(two_level_png.read_bytes())
        else:
            write(work / file, content)
    before = files_in(work)
    argv = [a.replace("OUT", "m.data") for a in args]
    if "-o" not in argv:
        argv += ["-o", "m.data"]
    got, err = run_cli(*argv)
    assert got == code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("img2particle: error: ") and message in lines[0], lines[0]
    assert files_in(work) == before  # nothing written, no temporary left behind


def test_failure_while_writing_leaves_nothing(
    run_cli: Runner, disc_png: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that fails half-way leaves no partial file and keeps an older output intact."""
    out = tmp_path / "m.data"
    out.write_text("old model\n")

    def broken(handle, model, title):  # type: ignore[no-untyped-def]
        handle.write(b"LAMMPS data file, first half\n")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(img2particle.pipeline, "write_lammps_data", broken)
    code, err = run_cli(disc_png, "-o", out)
    assert code == 4 and "m.data: cannot write: No space left on device" in err
    assert out.read_text() == "old model\n"
    assert files_in(tmp_path) == ["discs.png", "m.data"]
