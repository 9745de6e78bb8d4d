"""The scene description: validation, the CuLSM script it writes, and the YAML mapping."""

from __future__ import annotations

from pathlib import Path

import pytest

from imagemech.lammps.styles import shift_cut_umin
from imagemech.scene import Clamp, Dump, Scene, SceneError, Spring, scene_from_mapping, to_culsm_script


def _scene(tmp_path: Path, **kw) -> Scene:
    base = dict(data_file=tmp_path / "x.data", springs={1: Spring("leb", 1.0, 1.0, 1.02),
                                                        2: Spring("lecs", 0.5, epsc=0.03),
                                                        3: Spring("cut", 0.1, 1.0, 1.1)}, dt=0.05, steps=10)
    base.update(kw)
    return Scene(**base)


def test_script_has_every_command_with_round_trip_numbers(tmp_path):
    s = _scene(tmp_path, masses={2: 2.5}, clamps=(Clamp(4, (0.1, None, None)), Clamp(3, (-0.1, 0.0, None))),
               damping=0.01, dumps=(Dump("d.%d.txt", 5, ("id", "x", "sxx")),), thermo_every=5,
               halt_failure=0.2, write_data="out.data", dt=0.1 + 0.2)
    text = to_culsm_script(s, header="test").splitlines()
    assert text[0] == "# CuLSM script written by imagemech: test"
    assert text[1] == f"read_data {(tmp_path / 'x.data').resolve()}"
    assert text[2:] == ["dimension 2", "mass 2 2.5", "bond 1 leb 1.0 1.0 1.02", "bond 2 lecs 0.5 0.03",
                        "bond 3 cut 0.1 1.0 1.1", "fix 3 -0.1 0.0 NULL", "fix 4 0.1 NULL NULL", "damp 0.01",
                        "dump d.%d.txt 5 id x sxx", "thermo 5 thermo.csv", "halt failure 0.2",
                        "run 0.30000000000000004 10", "write_data out.data"]
    assert float(text[-2].split()[1]) == 0.1 + 0.2  # shortest repr: the same float64 in both engines


BAD = [
    (lambda p: Spring("leb", 1.0, 1.0, 0.9), "RC > R0"),
    (lambda p: Spring("lecs", 1.0, 1.0, epsc=0.1), "K and EPSC only"),
    (lambda p: Spring("cut", 1.0, 1.0), "K, R0 and RC"),
    (lambda p: Spring("leb", float("nan"), 1.0, 1.1), "spring K must be a finite number"),
    (lambda p: Spring("glue", 1.0, 1.0, 1.1), "style must be leb, lecs or cut"),
    (lambda p: Clamp(0, (0.0, 0.0, None)), "clamp type must be >= 1"),
    (lambda p: Clamp(1, (0.0, float("inf"), None)), "finite or None"),
    (lambda p: Dump("d.%d.%d", 1), "more than one %d"),
    (lambda p: Dump("d.txt", 1, ("id", "stress")), "not in"),
    (lambda p: _scene(p, dt=0.0), "dt must be"),
    (lambda p: _scene(p, steps=-1), "steps must be"),
    (lambda p: _scene(p, springs={}), "no spring types"),
    (lambda p: _scene(p, masses={1: -1.0}), "mass of type 1"),
    (lambda p: _scene(p, clamps=(Clamp(3, (0.0, 0.0, None)), Clamp(3, (0.1, 0.0, None)))), "clamped twice"),
    (lambda p: _scene(p, halt_failure=0.2), "halt failure needs clamps"),
    (lambda p: _scene(p, halt_failure=1.5, thermo_every=1, clamps=(Clamp(3, (0.0, 0.0, None)),)), "in (0, 1)"),
    (lambda p: _scene(p, dimension=4), "dimension must be 2 or 3"),
]


@pytest.mark.parametrize("make,message", BAD, ids=[m for _, m in BAD])
def test_impossible_scenes_are_one_line_errors(tmp_path, make, message):
    with pytest.raises(SceneError) as err:
        make(tmp_path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_mapping(tmp_path):
    cfg = {"data_file": "lattice.data", "dt": 0.05, "steps": 100,
           "springs": {1: {"style": "leb", "k": 1.0, "r0": 1.0, "rc": 1.02}, "2": {"style": "lecs", "k": 0.5, "epsc": 0.03}},
           "clamps": [{"type": 3, "velocity": [-0.01, 0.0, None]}],
           "dumps": [{"pattern": "d.%d", "every": 10}], "thermo_every": 10}
    s = scene_from_mapping(cfg, base=tmp_path)
    assert s.data_file == tmp_path / "lattice.data" and set(s.springs) == {1, 2}
    assert s.clamps[0].velocity == (-0.01, 0.0, None) and s.dumps[0].columns[:3] == ("id", "type", "x")
    with pytest.raises(SceneError, match=r"unknown scene keys: \['colour'\]"):
        scene_from_mapping({**cfg, "colour": 1})
    with pytest.raises(SceneError, match="lacks required key 'dt'"):
        scene_from_mapping({k: v for k, v in cfg.items() if k != "dt"})
    with pytest.raises(SceneError, match="malformed scene entry"):
        scene_from_mapping({**cfg, "clamps": [{"velocity": [0, 0, 0]}]})


@pytest.mark.parametrize("k,r0,rc", [(1.0, 1.0, 1.02), (0.3, 1.0, 1.015), (0.5, 0.97, 1.03), (2.7, 1.3, 1.5)])
def test_shift_cut_umin_gives_lammps_k_equal_to_half_K(k, r0, rc):
    # LAMMPS harmonic/shift/cut stores k = Umin / (r0 - rc)^2 and uses F = -2 k (r - r0)
    u = shift_cut_umin(k, r0, rc)
    assert u == pytest.approx(0.5 * k * (rc - r0) ** 2, rel=1e-15)
    assert abs(u / ((r0 - rc) * (r0 - rc)) - 0.5 * k) <= 0.5 * abs(0.5 * k) * 2.3e-16
