"""The matched LAMMPS set-up against the numpy oracle of the CuLSM contract (imagemech.reference).

Tolerance: both sides are float64 velocity Verlet on the same spring forces; they differ only
in the order of floating-point sums (LAMMPS' bond list vs bincount), so differences are
accumulated round-off: ~1e-16 per operation, grown to ~1e-13 over 1000-2000 steps here.  1e-9
(relative to the largest value of the quantity) leaves four orders of margin and still catches
any one-step difference in a break (a spring force of ~1e-2 missing for one step moves particles
by ~1e-5).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from lattice_builder import LatticeSpec, triangular_lattice
from scenes import ALL_COLUMNS, pull_scene

from imagemech.analysis.fracture import broken_from_data
from imagemech.culsm import run_culsm_scene
from imagemech.io import read_data, read_dump_series, write_data
from imagemech.io.thermo import read_lammps_log
from imagemech.lammps import bond_type_map, run_lammps_scene, to_lammps_input
from imagemech.reference import run_reference
from imagemech.scene import Clamp, Dump, Scene, SceneError, Spring

TOL = 1e-9


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.abs(b).max()
    return float(np.abs(a - b).max() / scale) if scale > 0 else float(np.abs(a - b).max())


def _compare_to_reference(res, ref, workdir, data, check_stress=True):
    frames = read_dump_series(workdir / "dump.%d.txt")
    assert [f.step for f in frames] == sorted(ref.frames)
    for f in frames:
        r = ref.frames[f.step]
        assert _max_rel(f.array("x", "y"), r["x"]) < TOL, f.step
        assert _max_rel(f.array("vx", "vy"), r["v"]) < TOL, f.step
        if check_stress and f.step > 0:  # at step 0 all stresses are round-off (~1e-17)
            s = f.array("sxx", "syy", "sxy")
            assert _max_rel(s, r["stress"][:, [0, 1, 3]]) < TOL, f.step
    th = res.thermo.set_index("step").loc[ref.thermo["step"]]
    rt = ref.thermo.set_index("step")
    for col in ("pe", "ke", "etotal", "fx_3", "fx_4", "dx_3", "dx_4"):
        assert _max_rel(th[col].to_numpy(), rt[col].to_numpy()) < TOL, col
    np.testing.assert_array_equal(th["broken"].to_numpy(), rt["broken"].to_numpy())
    final = read_data(workdir / "final.data")
    np.testing.assert_array_equal(broken_from_data(data, final), ref.broken)


@pytest.fixture(scope="module")
def fast_pull(notched_data):
    """Fast loading (grips at +-0.02): 11 particles see two springs break in one step."""
    scene = pull_scene(notched_data, speed=0.02, steps=1200, every=100)
    data = read_data(notched_data)
    ref = run_reference(scene, data, frames_every=100, stress=True)
    bi = data.bond_indices()
    ev = ref.break_step >= 0
    keys = np.concatenate([bi[ev, 0], bi[ev, 1]]) * 10**6 + np.concatenate([ref.break_step[ev]] * 2)
    _, counts = np.unique(keys, return_counts=True)
    assert (counts >= 2).sum() >= 5, "scene must exercise several-springs-per-particle breaks"
    return scene, data, ref


@pytest.mark.parametrize("nranks,neighbor", [(1, "paper4"), (2, "paper4"), (2, "paper100")])
def test_shiftcut_break_follows_the_contract_through_fracture(tmp_path, fast_pull, nranks, neighbor):
    scene, data, ref = fast_pull
    res = run_lammps_scene(scene, tmp_path, nranks=nranks, neighbor=neighbor)
    assert f"on {nranks} procs" in res.run.log_path.read_text()
    _compare_to_reference(res, ref, tmp_path, data)


def test_damped_run_matches_and_reaction_excludes_damping(tmp_path, notched_data):
    scene = pull_scene(notched_data, speed=0.01, steps=800, every=100, damping=0.05)
    data = read_data(notched_data)
    ref = run_reference(scene, data, frames_every=100, stress=True)
    res = run_lammps_scene(scene, tmp_path)
    _compare_to_reference(res, ref, tmp_path, data)


def test_harmonic_break_departs_once_a_particle_has_two_overstretched_springs(tmp_path, fast_pull):
    scene, data, ref = fast_pull
    res = run_lammps_scene(scene, tmp_path, method="harmonic+break")
    frames = read_dump_series(tmp_path / "dump.%d.txt")
    dev = max(_max_rel(f.array("x", "y"), ref.frames[f.step]["x"]) for f in frames)
    assert dev > 1e-6  # bond/break deletes one spring per particle per step; the other still pulls


def _chain(tmp_path, k_style: str) -> tuple[Scene, object]:
    """Grip - particle - grip, pulled apart symmetrically: both springs reach RC in one step."""
    from imagemech.io.datafile import LatticeData

    d = LatticeData(ids=np.array([1, 2, 3]), types=np.array([1, 2, 3]),
                    x=np.array([[-1.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0]]), box=np.array([[-2, 2], [-1, 1], [-0.5, 0.5]], float),
                    masses={1: 1.0, 2: 1.0, 3: 1.0}, bond_ids=np.array([1, 2]), bond_types=np.array([1, 1]),
                    bonds=np.array([[1, 2], [2, 3]]), natomtypes=3, nbondtypes=1, mol=np.ones(3, np.int64))
    path = write_data(tmp_path / "chain.data", d)
    spring = Spring("leb", 1.0, 1.0, 1.01) if k_style == "leb" else Spring("lecs", 1.0, epsc=0.01)
    scene = Scene(data_file=path, springs={1: spring}, dt=0.05, steps=12, thermo_every=1,
                  clamps=(Clamp(1, (-0.02, 0.0, None)), Clamp(3, (0.02, 0.0, None))))
    return scene, read_data(path)


@pytest.mark.parametrize("style", ["leb", "lecs"])
def test_two_springs_of_one_particle_breaking_in_one_step(tmp_path, style, culsm_bin):
    """The style-matching study of docs/lammps-matching.md on its smallest case.

    Grip - particle - grip pulled apart symmetrically: the middle particle's two springs pass RC
    in the same step n.  CuLSM (and the oracle) break both in step n.
    """
    scene, data = _chain(tmp_path, style)
    ref = run_reference(scene, data)
    assert ref.break_step[0] == ref.break_step[1] > 0
    n = int(ref.break_step[0])
    cul = run_culsm_scene(scene, tmp_path / "culsm", binary=culsm_bin).thermo.set_index("step")
    assert (cul.loc[n - 1, "broken"], cul.loc[n, "broken"]) == (0, 2)
    ke_end = cul.loc[scene.steps, "ke"]
    assert ke_end == pytest.approx(ref.thermo.set_index("step").loc[scene.steps, "ke"], rel=TOL)
    out = {}
    for method in ("shiftcut+break", "harmonic+break", "bpm"):
        res = run_lammps_scene(scene, tmp_path / method.replace("+", "_"), method=method)
        log = read_lammps_log(res.run.log_path).set_index("step")
        deleted = data.nbonds - log["bonds_lammps"]
        out[method] = (int(log.loc[n, "broken"]), int(deleted.loc[n]), int(deleted.loc[n + 1]),
                       float(log.loc[scene.steps, "ke"]))
    # shiftcut+break: bond/break deletes one spring per particle per step, so the second is
    # deleted one step late, but harmonic/shift/cut gives it no force meanwhile: same dynamics,
    # and thermo 'broken' (springs carrying no force) is CuLSM's 2 already in step n
    assert out["shiftcut+break"][:3] == (2, 1, 2)
    assert out["shiftcut+break"][3] == pytest.approx(ke_end, rel=TOL)
    # harmonic+break: the lagging spring pulls the middle particle for one step
    assert out["harmonic+break"][:3] == (1, 1, 2)
    assert abs(out["harmonic+break"][3] - ke_end) > 1e-6 * ke_end
    # bpm/spring breaks every over-stretched spring in the step
    assert out["bpm"][:3] == (2, 2, 2)
    assert out["bpm"][3] == pytest.approx(ke_end, rel=TOL)


def test_bpm_also_breaks_compressed_springs(tmp_path, culsm_bin):
    scene, data = _chain(tmp_path, "lecs")
    push = dataclasses.replace(scene, clamps=(Clamp(1, (0.02, 0.0, None)), Clamp(3, (-0.02, 0.0, None))))
    # CuLSM's rule: only r > RC breaks; the engine and the oracle keep both springs
    assert run_reference(push, data).broken.sum() == 0
    assert run_culsm_scene(push, tmp_path / "culsm", binary=culsm_bin).thermo["broken"].max() == 0
    assert run_lammps_scene(push, tmp_path / "shiftcut", method="shiftcut+break").thermo["broken"].max() == 0
    res = run_lammps_scene(push, tmp_path / "bpm", method="bpm")
    assert res.thermo["broken"].iloc[-1] == 2  # |r - r0| / r0 > ecrit breaks in compression too


def test_bpm_cannot_express_cut_springs(notched_data):
    scene = pull_scene(notched_data)
    with pytest.raises(SceneError, match="cut spring"):
        bond_type_map(scene, read_data(notched_data), "bpm")


def _jittered_lecs(tmp_path, every: int = 100):
    d = triangular_lattice(LatticeSpec(nx=9, ny=6, jitter=0.04, clamp_columns=1))
    path = write_data(tmp_path / "jit.data", d)
    scene = Scene(data_file=path, springs={t: Spring("lecs", 1.0 / t, epsc=0.02 * t) for t in (1, 2, 3)},
                  dt=0.05, steps=600, thermo_every=every,
                  clamps=(Clamp(3, (-0.01, 0.0, None)), Clamp(4, (0.01, None, None))),
                  dumps=(Dump("dump.%d.txt", every, ALL_COLUMNS),), write_data="final.data")
    return d, path, scene


def test_lecs_springs_of_unequal_length_get_their_own_lammps_types(tmp_path):
    """lecs: R0 is each spring's own initial length.  LAMMPS coefficients are per type, so the
    bond/break set-up needs one LAMMPS type (and one fix bond/break) per distinct length."""
    d, path, scene = _jittered_lecs(tmp_path)
    tmap = bond_type_map(scene, d)
    assert not tmap.is_identity and len(tmap.types) > d.nbonds // 2  # jitter: ~one type per spring
    assert bond_type_map(scene, d, "bpm").is_identity  # bpm/spring keeps each bond's length
    ref = run_reference(scene, d, frames_every=100, stress=True)
    assert ref.broken.any()
    res = run_lammps_scene(scene, tmp_path / "run")
    _compare_to_reference(res, ref, tmp_path / "run", read_data(path))


def test_bpm_matches_lecs_until_a_spring_is_compressed_past_ecrit(tmp_path):
    """bpm/spring breaks on |r - r0| / r0 > ecrit: the same as lecs in tension, but it also
    breaks springs compressed by more than EPSC, which CuLSM never does."""
    d, path, scene = _jittered_lecs(tmp_path, every=10)
    ref = run_reference(scene, d, frames_every=10)
    bi, length0 = d.bond_indices(), d.bond_lengths()
    epsc = np.array([scene.springs[int(t)].epsc for t in d.bond_types])
    first_crush = None
    for step in sorted(ref.frames):
        x = ref.frames[step]["x"]
        strain = np.linalg.norm(x[bi[:, 0]] - x[bi[:, 1]], axis=1) / length0 - 1
        intact = (ref.break_step < 0) | (ref.break_step > step)
        if np.any(intact & (strain < -epsc)):
            first_crush = step
            break
    assert first_crush is not None and first_crush > 100
    assert (ref.break_step[(ref.break_step >= 0)] < first_crush).sum() >= 5  # tension breaks came first
    res = run_lammps_scene(scene, tmp_path / "bpm", method="bpm")
    frames = {f.step: f for f in read_dump_series(tmp_path / "bpm" / "dump.*.txt")}
    for step, f in frames.items():
        dev = _max_rel(f.array("x", "y"), ref.frames[step]["x"])
        if step < first_crush:
            assert dev < TOL, step
    assert dev > 1e-6  # after the compressive break the runs part
    b_lmp, b_ref = (t.set_index("step").loc[first_crush, "broken"] for t in (res.thermo, ref.thermo))
    assert b_lmp > b_ref  # the crushed spring broke in bpm only


def test_halt_failure_stops_at_the_first_thermo_step_below_the_fraction(tmp_path, notched_data):
    scene = pull_scene(notched_data, speed=0.01, steps=6000, every=50, halt=0.3, interface="leb")
    data = read_data(notched_data)
    ref = run_reference(scene, data).thermo
    load = 0.5 * (np.hypot(ref.fx_3, ref.fy_3) + np.hypot(ref.fx_4, ref.fy_4))
    peak = np.maximum.accumulate(load)
    stop = int(ref.step[np.flatnonzero((peak > 0) & (load < 0.3 * peak))[0]])
    assert stop < scene.steps
    res = run_lammps_scene(scene, tmp_path)
    assert int(res.thermo["step"].iloc[-1]) == stop


def test_input_has_the_matched_settings(notched_data):
    scene = pull_scene(notched_data, damping=0.1)
    data = read_data(notched_data)
    txt = to_lammps_input(scene, data=data)
    for line in ("units lj", "dimension 2", "boundary s s p", "atom_style bond",
                 "bond_style harmonic/shift/cut", "fix move_3 clamp_3 move linear -0.005 0.0 NULL",
                 "fix integrate mobile nve", "compute stress all stress/atom NULL", "fix damp all viscous 0.1",
                 "comm_modify cutoff 4.0", "neigh_modify once yes", "timestep 0.05", "run 2000"):
        assert line in txt.splitlines(), line
    assert "norm no" in txt and "dump_modify d1 sort id format float %.17g" in txt
    # K convention: leb K=1, R0=1, RC=1.02 -> Umin = K (RC-R0)^2/2 = 2e-4 (up to rounding of RC-R0)
    umin = float(next(ln for ln in txt.splitlines() if ln.startswith("bond_coeff 1 ")).split()[2])
    assert umin == pytest.approx(0.5 * 1.0 * 0.02**2, rel=1e-12)
    p100 = to_lammps_input(scene, data=data, neighbor="paper100")
    assert "comm_modify cutoff 100.0" in p100 and "neigh_modify every 10 delay 0 check no" in p100
    hb = to_lammps_input(scene, data=data, method="harmonic+break")
    assert "bond_style hybrid harmonic harmonic/shift/cut" in hb
    assert "bond_coeff 1 harmonic 0.5 1.0" in hb and "fix break_1 all bond/break 1 1 1.02" in hb
    with pytest.raises(SceneError, match="neighbour setting"):
        to_lammps_input(scene, data=data, neighbor="paper7")  # type: ignore[arg-type]
