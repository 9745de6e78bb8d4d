"""The LAMMPS twin of CuLSM's quasi-static loading (imagemech/lammps/quasistatic.py).

Tolerances.  A relaxation stops at a state whose residual force g on the free particles has
|g_i| <= FTOL per particle; the true equilibrium is a distance H^-1 g away (H: the stiffness of
the free degrees of freedom).  The energy is stationary there, so its error is second order,
g^T H^-1 g / 2 <= N FTOL^2 / (2 lambda_min); the reactions are linear in the positions, so
theirs is first order, <= ||C|| sqrt(N) FTOL / lambda_min (C: the coupling of the clamp particles
to the free ones).  For the 20 x 10 notched composite below (grips at +-0.01, +-0.02, +-0.03)
lambda_min = 3.9e-3 K, which gives at FTOL = 1e-12 an energy bound of 2.5e-20 and a worst-case
reaction bound of 1.9e-6 relative per run.  Measured (fire against cg, and CuLSM against either):
strain energies within 8e-12 at any FTOL (round-off), reactions within 7.8e-7 at FTOL = 1e-10,
7.7e-8 at 1e-11 and 8e-9 at 1e-12: proportional to FTOL, as the bound, far below its worst case.
So FTOL = 1e-12 meets the 1e-8 (energy) and 1e-6 (reaction) criteria with more than two orders of
margin, and LAMMPS FIRE reaches it in ~5000 iterations per increment (0.2 s here).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from agreement import max_rel
from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.analysis.fracture import broken_from_data, jaccard
from imagemech.culsm import run_culsm_scene
from imagemech.io import read_data, read_dump_series
from imagemech.io.datafile import LatticeData, write_data
from imagemech.io.thermo import read_culsm_thermo
from imagemech.lammps.quasistatic import (QUASISTATIC_COLUMNS, broken_pairs, deletion_batches, run_quasistatic,
                                          spring_state, spring_table, squared_lengths)
from imagemech.lammps.runner import run_inprocess
from imagemech.lammps.twin import lammps_twin_step
from imagemech.scene import Clamp, Dump, QuasiStatic, Scene, SceneError, Spring

FTOL = 1e-12
ENERGY_TOL = 1e-8
REACTION_TOL = 1e-6
K = 1.0
E_TRIANGULAR = 2.0 * K / math.sqrt(3.0)  # 2D Young's modulus of a nearest-neighbour triangular lattice
REACTIONS = ["fx_3", "fy_3", "fx_4", "fy_4"]


# --- scenes ------------------------------------------------------------------------------------

def _unbreakable() -> dict[int, Spring]:
    """The three spring styles with limits far beyond the strains here (elastic runs)."""
    return {1: Spring("leb", K, 1.0, 1.5), 2: Spring("lecs", 0.5, epsc=0.5), 3: Spring("cut", 0.3, 1.0, 1.5)}


def _breakable() -> dict[int, Spring]:
    return {1: Spring("leb", K, 1.0, 1.02), 2: Spring("lecs", 0.5, epsc=0.03), 3: Spring("leb", 0.3, 1.0, 1.015)}


def _composite(tmp_path: Path) -> Path:
    """20 x 10 triangular lattice, mode-I notch 3 deep at mid length, one soft inclusion off
    centre (so that no two springs are mirror images), grips one column wide."""
    spec = LatticeSpec(nx=20, ny=10, clamp_columns=1, notch_length=3, notch_axis="y", inclusions=((6, 4, 2.5),))
    return write_data(tmp_path / "composite.data", triangular_lattice(spec))


def _pull(data_file: Path, springs: dict[int, Spring], qs: QuasiStatic, **kwargs) -> Scene:
    """Grips (types 3, 4) pulled apart along x, held in y; one thermo row per increment."""
    return Scene(data_file=data_file, springs=springs, dt=0.1, steps=0,
                 clamps=(Clamp(3, (-1.0, 0.0, None)), Clamp(4, (1.0, 0.0, None))), thermo_every=1,
                 quasistatic=qs, **kwargs)


def _affine_strip(tmp_path: Path, nx: int, ny: int) -> tuple[Path, tuple[Clamp, ...]]:
    """A strip whose grips are the first and the last particle of every row, split by row parity
    into types 3, 4 (left) and 5, 6 (right), pulled along x with a velocity proportional to the
    distance from the centre and free in y.

    The stretched state x -> (1 + e) x, y -> lambda y with 0.25 (1 + e)^2 + 0.75 lambda^2 = 1
    leaves every diagonal spring at its rest length, so each edge particle (top, bottom, grips) is
    in equilibrium as well as the interior: it is the exact solution, at finite strain too, and
    the grips impose nothing but the affine stretch.  Then the reaction is one horizontal spring
    force K e per row, and the energy is K e^2 / 2 per horizontal spring."""
    d = triangular_lattice(LatticeSpec(nx=nx, ny=ny))
    row = np.rint(d.x[:, 1] / (math.sqrt(3.0) / 2.0)).astype(np.int64)
    odd = row % 2 == 1
    first, last = np.where(odd, 0.5, 0.0), np.where(odd, nx - 0.5, nx - 1.0)
    types = np.ones(d.natoms, dtype=np.int64)
    types[np.isclose(d.x[:, 0], first)] = np.where(odd, 4, 3)[np.isclose(d.x[:, 0], first)]
    types[np.isclose(d.x[:, 0], last)] = np.where(odd, 6, 5)[np.isclose(d.x[:, 0], last)]
    d = dataclasses.replace(d, types=types, natomtypes=6, masses={t: 1.0 for t in range(1, 7)},
                            bond_types=np.ones(d.nbonds, dtype=np.int64), nbondtypes=1)
    centre = (nx - 0.5) / 2.0
    clamps = tuple(Clamp(t, (x0 - centre, None, None))
                   for t, x0 in ((3, 0.0), (4, 0.5), (5, nx - 1.0), (6, nx - 0.5)))
    return write_data(tmp_path / "strip.data", d), clamps


def _strip_scene(data_file: Path, clamps: tuple[Clamp, ...], strain_step: float, increments: int) -> Scene:
    return Scene(data_file=data_file, springs={1: Spring("leb", K, 1.0, 1.5)}, dt=0.1, steps=0, clamps=clamps,
                 thermo_every=1, quasistatic=QuasiStatic(dload=strain_step, increments=increments, ftol=FTOL,
                                                         maxiter=200000))


def _elastic_energy(thermo: pd.DataFrame) -> np.ndarray:
    """PE less its value at rest (the cut springs' -Umin offsets): the strain energy."""
    return (thermo["pe"] - thermo["pe"].iloc[0]).to_numpy()[1:]


# --- (a) elastic ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def elastic_runs(tmp_path_factory):
    wd = tmp_path_factory.mktemp("elastic")
    scene = _pull(_composite(wd), _unbreakable(), QuasiStatic(dload=0.01, increments=3, ftol=FTOL, maxiter=200000))
    return scene, {m: run_quasistatic(scene, wd / m, minimizer=m) for m in ("fire", "cg")}


def test_fire_and_cg_agree_at_several_grip_displacements(elastic_runs):
    _, runs = elastic_runs
    fire, cg = runs["fire"].thermo, runs["cg"].thermo
    assert all(r.stop == "force tolerance" for m in runs for r in runs[m].relaxations)
    assert (fire["converged"] == 1).all() and (cg["converged"] == 1).all()
    assert (fire["fmax"].iloc[1:] < FTOL).all() and (cg["fmax"].iloc[1:] < FTOL).all()
    assert list(fire["dx_4"]) == pytest.approx([0.0, 0.01, 0.02, 0.03], rel=1e-12, abs=1e-15)
    np.testing.assert_array_less(np.abs(_elastic_energy(fire) - _elastic_energy(cg)),
                                 ENERGY_TOL * np.abs(_elastic_energy(cg)))
    for step in (1, 2, 3):
        a, b = fire.loc[step, REACTIONS].to_numpy(float), cg.loc[step, REACTIONS].to_numpy(float)
        assert max_rel(a, b) < REACTION_TOL, step
    assert (runs["fire"].broken.empty and runs["cg"].broken.empty)


def test_energy_and_reactions_are_those_of_the_springs_at_the_relaxed_positions(elastic_runs):
    """LAMMPS' pe and the fix setforce totals equal the spring law evaluated in numpy."""
    scene, runs = elastic_runs
    data = read_data(scene.data_file)
    for m, res in runs.items():
        state = spring_state(res.x, res.springs, res.intact)
        last = res.thermo.iloc[-1]
        assert abs(state.energy - last["pe"]) <= 1e-12 * abs(last["pe"]), m
        for t in (3, 4):
            react = state.forces[data.types == t, :2].sum(axis=0)
            assert max_rel(np.array([last[f"fx_{t}"], last[f"fy_{t}"]]), react) < 1e-12, (m, t)
        free = ~np.isin(data.types, [3, 4])
        assert np.sqrt((state.forces[free] ** 2).sum(axis=1)).max() < 2 * FTOL, m


def test_a_relaxation_cut_short_by_maxiter_is_reported(tmp_path):
    scene = _pull(_composite(tmp_path), _unbreakable(), QuasiStatic(dload=0.01, increments=2, ftol=FTOL, maxiter=50))
    res = run_quasistatic(scene, tmp_path / "run")
    th = res.thermo.iloc[1:]
    assert (th["iterations"] == 50).all() and (th["converged"] == 0).all() and (th["fmax"] > FTOL).all()
    assert {r.stop for r in res.relaxations} == {"max iterations"}


@pytest.mark.parametrize("minimizer", ["fire", "cg"])
def test_strip_modulus_is_2k_over_sqrt3(tmp_path, minimizer):
    nx, ny, step = 20, 8, 1e-3
    data_file, clamps = _affine_strip(tmp_path, nx, ny)
    res = run_quasistatic(_strip_scene(data_file, clamps, step, 3), tmp_path / "run", minimizer=minimizer)
    th = res.thermo.iloc[1:]
    strain = (th["dx_5"] - th["dx_3"]).to_numpy() / (nx - 1.0)  # grip separation / gauge length
    np.testing.assert_allclose(strain, step * th["step"].to_numpy(), rtol=1e-12)
    stress = -(th["fx_5"] + th["fx_6"]).to_numpy() / (ny * math.sqrt(3.0) / 2.0)  # per unit width
    # exact solution: residual forces <= FTOL give errors of ~ny FTOL in the reaction (1e-8 relative)
    np.testing.assert_allclose(stress / strain, E_TRIANGULAR, rtol=1e-8)
    np.testing.assert_allclose(th["pe"], 0.5 * K * strain**2 * ny * (nx - 1), rtol=1e-9)
    np.testing.assert_allclose(th["fy_5"] + th["fy_6"], 0.0, atol=1e-10)
    assert res.broken.empty


def test_strip_with_rigid_grips_reaches_2k_over_sqrt3_as_it_gets_longer(tmp_path):
    """Grips of one column (every other row's end particle) held in y.  The end particles of the
    rows between them are free and carry load through their diagonals only: a boundary layer
    about a spacing long at each grip, so the measured modulus is low by O(r0 / L) (measured
    2.0 r0 / L) and tends to 2K/sqrt(3) as L grows."""
    deficits = []
    for nx in (40, 80):
        data_file = write_data(tmp_path / f"strip{nx}.data",
                               triangular_lattice(LatticeSpec(nx=nx, ny=6, clamp_columns=1)))
        springs = {t: Spring("leb", K, 1.0, 1.5) for t in (1, 2, 3)}
        length = nx - 1.0
        scene = dataclasses.replace(_pull(data_file, springs, QuasiStatic(dload=5e-4 * length, increments=1,
                                                                           ftol=FTOL, maxiter=200000)),
                                    clamps=(Clamp(3, (-1.0, 0.0, None)), Clamp(4, (1.0, 0.0, None))))
        th = run_quasistatic(scene, tmp_path / f"run{nx}", minimizer="cg").thermo
        strain = (th["dx_4"].iloc[1] - th["dx_3"].iloc[1]) / length
        modulus = -th["fx_4"].iloc[1] / (6 * math.sqrt(3.0) / 2.0) / strain
        deficits.append(1.0 - modulus / E_TRIANGULAR)
        assert 0.0 < deficits[-1] < 3.0 / length, (nx, deficits[-1])
    assert deficits[1] < 0.6 * deficits[0]


# --- (b) breaking ----------------------------------------------------------------------------------

def _breaking_scene(data_file: Path, policy: str, **kwargs) -> Scene:
    return _pull(data_file, _breakable(), QuasiStatic(dload=0.01, increments=24, ftol=1e-10, maxiter=200000,
                                                      policy=policy), **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def breaking_runs(tmp_path_factory):
    wd = tmp_path_factory.mktemp("breaking")
    data_file = _composite(wd)
    runs = {}
    for policy in ("one", "all"):
        scene = _breaking_scene(data_file, policy, dumps=(Dump("dumps/d.%d.txt", 1, ("id", "type", "x", "y")),),
                                write_data="final.data")
        runs[policy] = (scene, run_quasistatic(scene, wd / policy))
    return data_file, runs


@pytest.mark.parametrize("policy", ["one", "all"])
def test_springs_break_only_beyond_rc_at_equilibrium(breaking_runs, policy):
    data_file, runs = breaking_runs
    scene, res = runs[policy]
    data = read_data(data_file)
    springs = spring_table(scene, data)
    broken = res.broken
    assert 10 <= len(broken) <= 200 and res.thermo["breaks"].sum() == len(broken)
    assert (broken["r"] > broken["rc"]).all()
    stops = {(r.step, r.round): r for r in res.relaxations}
    for step, round_ in zip(broken["step"], broken["relaxation"]):  # each break follows a converged relaxation
        assert stops[(step, round_)].converged and stops[(step, round_)].fmax < 1e-10
    # at every increment's end no intact breakable spring is beyond RC, and the set broken so far
    # is what the final data file of that moment would lack
    frames = {f.step: f for f in read_dump_series(res.workdir / "dumps/d.%d.txt")}
    assert sorted(frames) == list(range(scene.quasistatic.increments + 1))
    for step, frame in frames.items():
        gone = np.isin(np.arange(springs.count), broken.loc[broken["step"] <= step, "bond"])
        r2 = squared_lengths(np.column_stack([frame.array("x", "y"), np.zeros(data.natoms)]), springs)
        assert not np.any(springs.breakable & ~gone & (r2 > springs.rc2)), step
    final_gone = broken_from_data(data, read_data(res.workdir / "final.data"))
    np.testing.assert_array_equal(np.flatnonzero(final_gone), np.sort(broken["bond"].to_numpy()))
    per_round = broken.groupby(["step", "relaxation"]).size()
    if policy == "one":
        assert (per_round == 1).all()
    else:
        assert per_round.max() > 1  # an avalanche round breaks several at once


@pytest.mark.parametrize("policy", ["one", "all"])
def test_broken_set_is_deterministic(breaking_runs, tmp_path, policy):
    data_file, runs = breaking_runs
    scene, first = runs[policy]
    again = run_quasistatic(dataclasses.replace(scene, dumps=(), write_data=None), tmp_path)
    pd.testing.assert_frame_equal(first.broken, again.broken)
    pd.testing.assert_frame_equal(first.thermo, again.thermo)


def _two_paths(tmp_path: Path, first_path_listed_first: bool) -> Path:
    """Grip particles 1 (left) and 4 (right) joined by two straight two-spring chains 1-2-4 and
    1-3-4 on top of each other (no pair forces, so they may overlap): the chains are stretched
    identically, bit for bit, so every spring of one has an exact tie in the other."""
    x = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    paths = [[1, 2], [2, 4], [1, 3], [3, 4]]
    bonds = np.array(paths if first_path_listed_first else paths[2:] + paths[:2], dtype=np.int64)
    data = LatticeData(ids=np.arange(1, 5), types=np.array([3, 1, 1, 4]), x=x,
                       box=np.array([[-1.0, 2.0], [-1.0, 1.0], [-0.5, 0.5]]), masses={1: 1.0, 2: 1.0, 3: 1.0, 4: 1.0},
                       bond_ids=np.arange(1, 5), bond_types=np.ones(4, dtype=np.int64), bonds=bonds,
                       natomtypes=4, nbondtypes=1, mol=np.ones(4, dtype=np.int64))
    return write_data(tmp_path / f"paths{int(first_path_listed_first)}.data", data)


@pytest.mark.parametrize("listed_first", [True, False])
def test_policy_one_breaks_ties_by_data_file_order(tmp_path, listed_first):
    data_file = _two_paths(tmp_path, listed_first)
    qs = QuasiStatic(dload=0.05, increments=1, ftol=1e-12, maxiter=100000, policy="one")
    scene = Scene(data_file=data_file, springs={1: Spring("leb", K, 0.5, 0.51)}, dt=0.1, steps=0,
                  clamps=(Clamp(3, (0.0, 0.0, None)), Clamp(4, (1.0, 0.0, None))), thermo_every=1, quasistatic=qs)
    res = run_quasistatic(scene, tmp_path / "run")
    assert list(res.broken["relaxation"]) == [1, 2]
    # one spring of each path; the path listed first in the data file goes first
    first_path = {(1, 2), (2, 4)}
    order = [tuple(sorted(p)) for p in zip(res.broken["atom1"], res.broken["atom2"])]
    assert (order[0] in first_path) == listed_first and (order[1] in first_path) != listed_first
    everything = run_quasistatic(dataclasses.replace(scene, quasistatic=dataclasses.replace(qs, policy="all")),
                                 tmp_path / "all")
    assert len(everything.broken) == 4 and set(everything.broken["relaxation"]) == {1}


def test_deletion_batches_never_hold_a_spring_that_stays(tmp_path):
    """Three springs of a triangle: deleting two of them must not take the third along."""
    data = triangular_lattice(LatticeSpec(nx=3, ny=2))
    scene = Scene(data_file=write_data(tmp_path / "t.data", data), springs={t: Spring("leb", K, 1.0, 1.5) for t in (1, 2, 3)},
                  dt=0.1, steps=0)
    springs = spring_table(scene, data)
    keys = {tuple(sorted(p)): s for s, p in enumerate(springs.atom_ids.tolist())}
    a, b, c = keys[(1, 2)], keys[(2, 4)], keys[(1, 4)]  # the triangle 1-2-4
    batches = deletion_batches([a, b], springs, np.ones(springs.count, dtype=bool))
    assert sorted(map(sorted, batches)) == [[a], [b]]
    exists = np.ones(springs.count, dtype=bool)
    exists[c] = False  # once 1-4 is gone, both fit in one group
    assert deletion_batches([a, b], springs, exists) == [[a, b]]


def _load(thermo: pd.DataFrame) -> np.ndarray:
    """CuLSM's load for `halt failure`: the mean reaction magnitude over the clamp types."""
    return 0.5 * (np.hypot(thermo["fx_3"], thermo["fy_3"]) + np.hypot(thermo["fx_4"], thermo["fy_4"])).to_numpy()


@pytest.fixture(scope="module")
def halting_run(breaking_runs):
    data_file, _ = breaking_runs
    scene = _breaking_scene(data_file, "one", halt_failure=0.6)
    return scene, run_quasistatic(scene, data_file.parent / "halt")


def test_halt_failure_stops_at_the_first_row_below_the_fraction_of_the_peak(halting_run):
    scene, res = halting_run
    load = _load(res.thermo)
    peak = np.maximum.accumulate(load)
    below = load < 0.6 * peak
    assert res.halted and below[-1] and not below[:-1].any()
    assert res.thermo["step"].iloc[-1] < scene.quasistatic.increments


def test_replaying_the_recorded_commands_gives_the_same_final_state(breaking_runs, tmp_path):
    _, runs = breaking_runs
    _, res = runs["all"]
    text = res.input_path.read_text()
    replay = run_inprocess(text, tmp_path)
    assert replay.log_path.exists()
    assert (tmp_path / "final.data").read_text() == (res.workdir / "final.data").read_text()


def test_scene_without_quasistatic_is_refused(tmp_path):
    data_file = _composite(tmp_path)
    with pytest.raises(SceneError, match="no quasistatic loading"):
        run_quasistatic(Scene(data_file=data_file, springs=_unbreakable(), dt=0.1, steps=10), tmp_path / "r")
    with pytest.raises(SceneError, match="unknown minimizer"):
        run_quasistatic(_breaking_scene(data_file, "one"), tmp_path / "r", minimizer="sd")  # type: ignore[arg-type]


def test_workflow_twin_leaves_the_files_compare_reads(tmp_path):
    """Rule lammps on a scene.json with `quasistatic`: the driver, not the dynamic input."""
    data_file = _composite(tmp_path)
    scene = {"data_file": str(data_file), "dt": 0.1, "steps": 0, "thermo_every": 1, "thermo_file": "thermo.csv",
             "write_data": "final.data", "dumps": [{"pattern": "dumps/dump.%d.txt", "every": 6, "columns": ["id", "x", "y"]}],
             "springs": {str(t): dataclasses.asdict(sp) for t, sp in _breakable().items()},
             "clamps": [{"type": 3, "velocity": [-1.0, 0.0, None]}, {"type": 4, "velocity": [1.0, 0.0, None]}],
             "quasistatic": {"dload": 0.01, "increments": 24, "ftol": 1e-10, "maxiter": 200000, "policy": "all"}}
    scene_json = tmp_path / "scene.json"
    scene_json.write_text(json.dumps({"scene": scene}))
    run = tmp_path / "lammps"
    run.mkdir()
    lammps_twin_step(scene_json=str(scene_json), thermo=str(run / "thermo.csv"), final=str(run / "final.data"),
                     dumps=str(run / "dumps"), run=str(run / "run.json"), ranks=1, method="shiftcut+break",
                     neighbor="paper4")
    th = read_culsm_thermo(run / "thermo.csv")
    assert th.attrs["provenance"].startswith("lammps ") and list(th.columns[-4:]) == list(QUASISTATIC_COLUMNS)
    assert list(th["step"]) == list(range(25))
    assert sorted(p.name for p in (run / "dumps").iterdir()) == [f"dump.{s}.txt" for s in (0, 12, 18, 24, 6)]
    gone = broken_from_data(read_data(data_file), read_data(run / "final.data"))
    broken = pd.read_csv(run / "broken.csv")
    assert gone.sum() == len(broken) == th["breaks"].sum() > 0
    doc = json.loads((run / "run.json").read_text())
    assert doc["method"] == "quasistatic fire" and doc["breaks"] == len(broken) and doc["steps_run"] == 24


# --- against CuLSM ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quasistatic_engine(culsm_bin, tmp_path_factory):
    """The engine under test, refused (not skipped) when its build predates `quasistatic`."""
    wd = tmp_path_factory.mktemp("probe")
    data_file = write_data(wd / "probe.data", triangular_lattice(LatticeSpec(nx=4, ny=3, clamp_columns=1)))
    scene = _pull(data_file, _unbreakable(), QuasiStatic(dload=0.01, increments=1, ftol=1e-8, maxiter=1000))
    try:
        run_culsm_scene(scene, wd, binary=culsm_bin, threads=1)
    except Exception as exc:  # an engine without the command fails with an input error
        pytest.fail(f"{culsm_bin} cannot run `quasistatic` ({str(exc).splitlines()[0]}); rebuild it (make engine)")
    return culsm_bin


def _culsm(scene: Scene, workdir: Path, binary: Path) -> pd.DataFrame:
    res = run_culsm_scene(scene, workdir, binary=binary, threads=1)
    assert res.thermo is not None
    return res.thermo


def test_culsm_and_lammps_give_the_same_elastic_equilibria(quasistatic_engine, elastic_runs, tmp_path):
    scene, runs = elastic_runs
    culsm = _culsm(scene, tmp_path, quasistatic_engine)
    assert list(culsm.columns) == list(runs["fire"].thermo.columns)
    for m, res in runs.items():
        lmp = res.thermo
        np.testing.assert_array_equal(culsm["step"], lmp["step"])
        np.testing.assert_array_less(np.abs(_elastic_energy(culsm) - _elastic_energy(lmp)),
                                     ENERGY_TOL * np.abs(_elastic_energy(lmp)))
        for step in (1, 2, 3):
            assert max_rel(culsm.loc[step, REACTIONS].to_numpy(float), lmp.loc[step, REACTIONS].to_numpy(float)) \
                < REACTION_TOL, (m, step)
        for col in ("dx_3", "dx_4", "time", "intact", "broken"):
            np.testing.assert_array_equal(culsm[col], lmp[col], err_msg=col)
    assert (culsm["converged"] == 1).all() and (culsm["fmax"].iloc[1:] <= FTOL).all()


def test_culsm_and_lammps_strip_moduli_agree(quasistatic_engine, tmp_path):
    data_file, clamps = _affine_strip(tmp_path, 20, 8)
    scene = _strip_scene(data_file, clamps, 1e-3, 3)
    culsm = _culsm(scene, tmp_path / "culsm", quasistatic_engine)
    lmp = run_quasistatic(scene, tmp_path / "lammps").thermo
    np.testing.assert_allclose(culsm["pe"].iloc[1:], lmp["pe"].iloc[1:], rtol=ENERGY_TOL)
    for step in (1, 2, 3):
        cols = ["fx_3", "fx_4", "fx_5", "fx_6"]
        assert max_rel(culsm.loc[step, cols].to_numpy(float), lmp.loc[step, cols].to_numpy(float)) < REACTION_TOL


def test_culsm_and_lammps_halt_at_the_same_increment(quasistatic_engine, halting_run, tmp_path):
    scene, res = halting_run
    culsm = _culsm(scene, tmp_path, quasistatic_engine)
    np.testing.assert_array_equal(culsm["step"], res.thermo["step"])
    np.testing.assert_array_equal(culsm["breaks"], res.thermo["breaks"])


@pytest.mark.parametrize("policy", ["one", "all"])
def test_culsm_and_lammps_break_the_same_springs(quasistatic_engine, breaking_runs, tmp_path, policy):
    data_file, runs = breaking_runs
    scene, res = runs[policy]
    culsm = _culsm(dataclasses.replace(scene, dumps=()), tmp_path, quasistatic_engine)
    data = read_data(data_file)
    in_culsm = broken_from_data(data, read_data(tmp_path / "final.data"))
    in_lammps = np.zeros(data.nbonds, dtype=bool)
    in_lammps[res.broken["bond"].to_numpy()] = True
    assert in_culsm.sum() >= 10 and jaccard(in_culsm, in_lammps) == 1.0
    assert broken_pairs(res) == {tuple(sorted(p)) for p in data.bonds[in_culsm].tolist()}
    # at the same increments, the same number per increment, and the same load afterwards
    np.testing.assert_array_equal(culsm["breaks"], res.thermo["breaks"])
    np.testing.assert_array_equal(culsm["broken"], res.thermo["broken"])
    assert max_rel(culsm[REACTIONS].to_numpy(float), res.thermo[REACTIONS].to_numpy(float)) < 1e-5
