"""The config layer: schema validation, cross-key checks, sweep expansion, and the run plan."""

from __future__ import annotations

import copy

import pytest
import yaml

from pipeline_support import CONFIGS
from imagemech.pipeline import config as pc


def load(name: str = "config") -> dict:
    return yaml.safe_load(CONFIGS[name].read_text(encoding="utf-8"))


@pytest.fixture
def cfg() -> dict:
    return load()


def test_the_three_configs_validate_and_plan():
    plans = {}
    for name in CONFIGS:
        c = pc.validate(load(name))
        plans[name] = pc.make_plan(c)
    default = plans["config"]
    assert set(default.scenes) == {"oscillator", "composite", "bone", "elastic"}
    assert default.oscillators == ("oscillator",)
    assert default.twins == ("composite",)  # the LAMMPS twin only where asked
    assert default.fields == {"composite": (0.005,)}  # fields only for the requested strains
    assert set(default.segmented) == {"bone", "elastic"} and default.generated == ("composite",)
    assert set(default.images) == {"bone_ct", "uniform"}
    paper = plans["paper"]
    assert len(paper.twins) == 7 and len(paper.lattice) == 14  # the seven composites, dynamic and quasi-static
    assert len(plans["sweep"].sweep) == 3 * 2 * 3 * 2 * 2


def test_defaults_are_filled_in(cfg):
    pc.validate(cfg)
    s = cfg["scenes"]["composite"]
    paper = pc.validate(load("paper"))["scenes"]["poisson_rho1.0"]
    assert paper["loading"]["transverse"] == "fixed" and paper["loading"]["mode"] == "dynamic"
    assert s["loading"]["break_policy"] == "one" and s["analysis"]["startup_transits"] == 1
    assert s["precision"] == "float64"
    assert cfg["lammps"]["method"] == "shiftcut+break"
    assert cfg["engine"]["binary"] is None


@pytest.mark.parametrize(
    "mutate, key",
    [
        (lambda c: c["scenes"]["composite"].update(loadin={}), "scenes.composite"),
        (lambda c: c["scenes"]["composite"]["loading"].update(strain_rate=-1.0), "scenes.composite.loading.strain_rate"),
        (lambda c: c["scenes"]["composite"]["outputs"].update(lammps_twin="yes"), "scenes.composite.outputs.lammps_twin"),
        (lambda c: c["engine"].update(backend="gpu"), "engine.backend"),
        (lambda c: c.update(resultz="x"), "<config>"),
        (lambda c: c["scenes"]["composite"]["springs"][0].update(K=0), "scenes.composite.springs[0].K"),
    ],
)
def test_schema_errors_name_the_key(cfg, mutate, key):
    mutate(cfg)
    with pytest.raises(pc.ConfigError) as err:
        pc.validate(cfg)
    assert str(err.value).startswith(key)


def test_unknown_key_is_named(cfg):
    cfg["scenes"]["composite"]["loadin"] = {}
    with pytest.raises(pc.ConfigError, match="loadin"):
        pc.validate(cfg)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda c: c["scenes"]["bone"]["image"].update(generated="nope"), "scenes.bone.image.generated"),
        (lambda c: c["scenes"]["composite"].update(image={"path": "x.png"}), "exactly one of 'generator' and 'image'"),
        (lambda c: c["scenes"]["oscillator"]["outputs"].update(lammps_twin=True), "scenes.oscillator.outputs.lammps_twin"),
        (lambda c: c["scenes"]["bone"]["checks"].update(energy_rel_diff=1e-6), "scenes.bone.checks.energy_rel_diff"),
        (lambda c: c["bench"].update(scenes=["oscillator"]), "bench.scenes[0]"),
        (lambda c: c["scenes"]["composite"]["springs"][0].update(epsc=0.01), "scenes.composite.springs[0]"),
        (lambda c: c["scenes"]["composite"]["loading"].update(final_strain=None), "scenes.composite.loading"),
    ],
)
def test_cross_key_errors_name_the_key(cfg, mutate, message):
    pc.validate(cfg)
    mutate(cfg)
    with pytest.raises(pc.ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        pc.make_plan(cfg)


def test_sweep_expansion_names_and_values():
    c = pc.validate(load("sweep"))
    scenes, points = pc.expand_sweep(c["sweep"])
    assert len(scenes) == 72
    name = "grid_af0.1_ks0.0001_seed2_dt0.5_precfloat64"
    assert name in scenes
    s = scenes[name]
    assert s["generator"]["params"]["area_fraction"] == 0.1
    assert s["springs"][1]["K"] == 1e-4 and s["springs"][0]["K"] == 1e-3
    assert s["dt"] == 0.5
    assert {p.scene for p in points} == set(scenes)
    # the base is not modified
    assert c["sweep"]["base"]["springs"][1]["K"] == 1e-5


def test_sweep_path_errors_name_the_axis():
    c = pc.validate(load("sweep"))
    bad = copy.deepcopy(c["sweep"])
    bad["grid"]["ks"]["path"] = "springs.7.K"
    with pytest.raises(pc.ConfigError, match="sweep.grid.ks.path"):
        pc.expand_sweep(bad)
    bad["grid"]["ks"]["path"] = "nosuch.key"
    with pytest.raises(pc.ConfigError, match="no key 'nosuch'"):
        pc.expand_sweep(bad)


def test_sweep_values_are_validated():
    c = pc.validate(load("sweep"))
    c["sweep"]["grid"]["dt"]["values"] = [1.0, -1.0]
    with pytest.raises(pc.ConfigError, match=r"^sweep\.grid\.dt: value -1\.0 for dt: -1\.0 is less than or equal to the "
                                             r"minimum of 0$"):
        pc.make_plan(c)


BAD_GRID_VALUES = [  # (path the axis sets, its value, the start of the message)
    ("springs.1.K", "x", "sweep.grid.ax: value 'x' for springs.1.K: 'x' is not of type 'number'"),
    ("springs.1.RC", None, "sweep.grid.ax: value None for springs.1.RC: springs[1]: give exactly one of RC and epsc"),
    ("loading.final_strain", None, "sweep.grid.ax: value None for loading.final_strain: loading: give final_strain or steps"),
    ("loading.axes", 1, "sweep.grid.ax: value 1 for loading.axes: loading: Additional properties are not allowed"),
    ("loading", {"axis": "z"}, "sweep.grid.ax: value {'axis': 'z'} for loading: loading.axis: 'z' is not one of"),
    ("image", {"path": "a.png"}, "sweep.grid.ax: value {'path': 'a.png'} for image: a lattice scene needs exactly one"),
]


@pytest.mark.parametrize("path, value, message", BAD_GRID_VALUES, ids=[case[0] for case in BAD_GRID_VALUES])
def test_sweep_values_are_validated_and_named_by_their_grid_key(path, value, message):
    c = pc.validate(load("sweep"))
    c["sweep"]["grid"]["ax"] = {"path": path, "values": [value]}  # last: it overrides the ks axis
    with pytest.raises(pc.ConfigError) as err:
        pc.make_plan(c)
    assert str(err.value).startswith(message) and "\n" not in str(err.value), str(err.value)
    assert "grid_" not in str(err.value)  # not by an expanded scene's name


def test_a_bad_sweep_base_is_named_with_the_grid_point():
    c = pc.validate(load("sweep"))
    c["sweep"]["base"]["loading"]["final_strain"] = None
    with pytest.raises(pc.ConfigError, match=r"^sweep\.base\.loading: give final_strain or steps \(at the grid point "
                                             r"af=0\.1, ks=1e-05, seed=0, dt=1\.0, prec='float64'\)$"):
        pc.make_plan(c)


def test_config_errors_name_the_config_file():
    c = pc.validate(load("sweep"))
    c["sweep"]["grid"]["dt"]["values"] = [-1.0]
    with pytest.raises(pc.ConfigError, match=r"^config/sweep\.yaml: sweep\.grid\.dt: value -1\.0 for dt: "):
        with pc.in_files(["config/sweep.yaml"]):
            pc.make_plan(c)


def test_steps_from_final_strain_or_steps(cfg):
    pc.validate(cfg)
    comp = cfg["scenes"]["composite"]
    assert pc.steps_of(comp) == 160  # quasi-static: 0.08 / 5e-4 load increments
    comp["loading"]["mode"] = "dynamic"
    assert pc.steps_of(comp) == round(0.08 / 2e-6)
    comp["loading"]["steps"] = 123
    assert pc.steps_of(comp) == 123
    assert pc.steps_of(cfg["scenes"]["oscillator"]) == 1000


def test_backend_resolution():
    engine = {"backend": "auto"}
    assert pc.resolve_backend({"backend": None}, engine, gpu_present=False) == ("auto", 0)
    assert pc.resolve_backend({"backend": None}, engine, gpu_present=True) == ("auto", 1)
    assert pc.resolve_backend({"backend": "cpu"}, engine, gpu_present=True) == ("cpu", 0)
    assert pc.resolve_backend({"backend": "cuda"}, engine, gpu_present=False) == ("cuda", 1)


def test_bench_drops_cuda_without_gpu(cfg):
    pc.validate(cfg)
    plan = pc.make_plan(cfg, gpu_present=False)
    assert {v for _, v in plan.bench} == {"culsm-cpu", "lammps-1", "lammps-2"}
    assert plan.notes
    gpu_plan = pc.make_plan(copy.deepcopy(cfg), gpu_present=True)
    assert ("composite", "culsm-cuda") in gpu_plan.bench
    assert gpu_plan.gpu["composite"] == 1 and plan.gpu["composite"] == 0


def test_key_path_and_regex():
    assert pc.key_path(("scenes", "a", "springs", 0, "K")) == "scenes.a.springs[0].K"
    plan = pc.make_plan(pc.validate(load()))
    import re

    rx = plan.scene_regex(["a.b", "c"])
    assert re.fullmatch(rx, "a.b") and not re.fullmatch(rx, "axb")
    assert not re.fullmatch(plan.scene_regex([]), "")


def test_a_non_ascii_digit_is_not_a_list_index():
    # str.isdigit() accepts '²', which int() refuses (found by test_config_hypothesis.py).
    with pytest.raises(pc.ConfigError, match="is not an item of a list"):
        pc.set_path({"a": [1, 2]}, "a.²", 0, "here")
