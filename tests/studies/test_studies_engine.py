"""What the studies rely on from the engine: its estimate is the Gershgorin bound, a planted
unstable scene is refused with exit 3 and writes nothing, a runaway particle stops a run with
exit 3 and nothing non-finite, and segmenting a run or changing
the thread count does not change a bit of the trajectory."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from imagemech.io.datafile import write_data
from imagemech.scene import Clamp, Dump, Scene, Spring
from imagemech.studies import accuracy, lattices, modes
from imagemech.studies.engine import (ESTIMATE_DIGITS_RTOL, OK, REFUSED, UNSTABLE, engine_dt_estimate,
                                      nonfinite_outputs, parse_estimate, parse_sharp_limit, parse_version, run_scene)


def _lattice(tmp_path, name, spec, k, velocity=0.0):
    data = lattices.build(spec)
    if velocity:
        data.v = np.zeros_like(data.x)
        data.v[:, :2] = lattices.random_velocities(data.natoms, velocity, 2, data.types > spec.n_phases)
    path = write_data(tmp_path / f"{name}.data", data)
    springs = {t + 1: Spring("leb", kk, 1.0, 1.05) for t, kk in enumerate(k)}
    clamps = (Clamp(spec.left_type, (-0.002, 0.0, None)), Clamp(spec.right_type, (0.002, 0.0, None)))
    return data, Scene(data_file=path, springs=springs, dt=0.1, steps=100, clamps=clamps, thermo_every=10)


SCENES = {
    "homogeneous": (lattices.LatticeSpec(nx=16, ny=8), (1.0,)),
    "contrast": (lattices.LatticeSpec(nx=16, ny=8, n_phases=2, phase_of=lattices.disc(8, 3, 2.5)), (1.0, 1e-2, 1e-4)),
    "light": (lattices.LatticeSpec(nx=16, ny=8, n_phases=2, phase_of=lattices.stripes(6.0), masses={2: 1e-3, 3: 5.0}),
              (1.0, 2.0, 0.5)),
}


@pytest.mark.parametrize("name", SCENES)
def test_engine_estimate_is_the_gershgorin_bound(tmp_path, culsm_copy, name):
    spec, k = SCENES[name]
    data, scene = _lattice(tmp_path, name, spec, k, velocity=1e-4)
    est = engine_dt_estimate(scene, tmp_path / "est", binary=culsm_copy)
    assert est == pytest.approx(2.0 / modes.gershgorin_omega_max(data, scene), rel=ESTIMATE_DIGITS_RTOL)
    assert est <= modes.omega_max(data, scene).dt_critical  # a bound: never above the truth


def test_probe_agrees_with_version(caps, culsm_copy):
    import subprocess

    out = subprocess.run([str(culsm_copy), "--version"], capture_output=True, text=True, check=True).stdout
    first, backends, devices = parse_version(out)
    assert (caps.version, caps.backends, caps.cuda_devices) == (first, backends, devices)
    assert caps.precisions["float64"]


def test_planted_unstable_scene_is_refused_with_exit_3_and_writes_nothing(tmp_path, caps):
    """dt = 3 x 2/omega_max: the highest mode would grow by ~|lambda|^2 = 50 per step. The engine
    refuses the run before the first step (exit 3), naming DT, its sharp limit (Lanczos, which is
    2/omega_max of eigsh) and the Gershgorin bound, and writes no file."""
    spec, k = SCENES["homogeneous"]
    data, scene = _lattice(tmp_path, "unstable", spec, k, velocity=1e-4)
    dt_critical = modes.omega_max(data, scene).dt_critical
    scene = dataclasses.replace(scene, dt=3.0 * dt_critical, steps=2000, thermo_every=50,
                                dumps=(Dump("dumps/dump.%d", 10, ("id", "type", "x", "y", "vx", "vy")),))
    out = run_scene(scene, tmp_path / "run", binary=caps.binary, caps=caps)
    assert out.status == REFUSED and out.exit_code == 3, out.message
    lo, hi, iterations = parse_sharp_limit(out.message)
    assert lo * (1 - 1e-5) <= dt_critical <= hi * (1 + 1e-5) and 0 < iterations <= 100
    assert parse_estimate(out.message) == pytest.approx(2.0 / modes.gershgorin_omega_max(data, scene),
                                                        rel=ESTIMATE_DIGITS_RTOL)
    written = [p for p in (tmp_path / "run").rglob("*") if p.is_file() and p.name != "in.culsm"]
    assert written == []


def test_particle_outrunning_its_springs_stops_at_the_first_check(tmp_path, caps):
    """The run-time check stays: at a stable dt, particles launched faster than the longest cutoff
    per step stop the run with exit 3 at the first check, naming the step and the particle, and
    nothing non-finite is written."""
    spec, k = SCENES["homogeneous"]
    data, scene = _lattice(tmp_path, "fast", spec, k, velocity=50.0)
    scene = dataclasses.replace(scene, dt=0.2 * modes.omega_max(data, scene).dt_critical, steps=100)
    out = run_scene(scene, tmp_path / "run", binary=caps.binary, caps=caps)
    assert out.status == UNSTABLE and out.exit_code == 3, out.message
    m = re.search(r"step (\d+): particle id (\d+)", out.message)
    assert m and int(m.group(1)) == 0 and 1 <= int(m.group(2)) <= data.natoms
    assert nonfinite_outputs(tmp_path / "run") == []


def test_segmented_run_and_thread_count_give_the_same_bits(tmp_path, caps):
    """The accuracy study splits each run into thermo segments and times 1 and 2 threads on the
    same errors; both rest on the trajectory being bitwise the same."""
    spec, k = SCENES["contrast"]
    data, scene = _lattice(tmp_path, "bits", spec, k)
    scene = dataclasses.replace(scene, steps=3000)
    grid = accuracy.TimeGrid(tau=10.0, k_end=30, k_pos=3, window=(12, 17))
    finals = []
    for name, threads, g in (("plain", 1, accuracy.TimeGrid(10.0, 30)), ("segmented", 1, grid), ("two", 2, grid)):
        out = accuracy._run(scene, 100, g, None, tmp_path / name, caps, threads=threads)
        assert out.status == OK, out.message
        assert 0 < out.cpu_s < 10 * out.wall_s * threads and out.loop_s <= out.wall_s
        finals.append((tmp_path / name / "final.data").read_bytes())
        if name == "segmented":
            rows = out.thermo["step"].to_numpy()
            assert (np.diff(rows[(rows > 1200) & (rows <= 1700)]) == 1).all()  # every step in the window
    assert finals[0] == finals[1] == finals[2]


def test_the_gpu_recorder_writes_rows_the_study_reads_back(tmp_path, culsm_copy, caps):
    """python -m imagemech.studies.fig7 (run on GPU machines) appends rows in RECORD_COLUMNS, which
    read_records accepts; on this machine culsm-cuda has no row (no GPU here), never a made-up one."""
    import json

    from imagemech.studies import fig7

    spec, k = SCENES["homogeneous"]
    data, scene = _lattice(tmp_path, "rec", spec, k)
    doc = {"scene": {"data_file": str(scene.data_file), "springs": {"1": {"style": "leb", "k": 1.0, "r0": 1.0, "rc": 1.05}},
                     "dt": 0.1, "steps": 50, "clamps": [{"type": c.type, "velocity": list(c.velocity)} for c in scene.clamps],
                     "thermo_every": 10, "dumps": [{"pattern": "dumps/dump.%d", "every": 25, "columns": ["id", "x", "y"]}]},
           "analysis": {"name": "rec", "natoms": data.natoms, "nbonds": data.nbonds}}
    sj = tmp_path / "scene.json"
    sj.write_text(json.dumps(doc))
    out = tmp_path / "records.csv"
    args = [str(sj), "--binary", str(culsm_copy), "--variants", "culsm-cpu-t1", "culsm-cuda", "--steps", "50",
            "--repeats", "2", "--out", str(out)]
    assert fig7.main(args) == 0 and fig7.main(args) == 0  # appended, header once
    rec = fig7.read_records(out)
    assert sorted(rec["variant"]) == ["culsm-cpu-t1"] * 2 + (["culsm-cuda"] * 2 if caps.gpu else [])
    assert (rec["steps"] == 50).all() and (rec["repeats"] == 2).all() and (rec["source"] == "recorded").all()
