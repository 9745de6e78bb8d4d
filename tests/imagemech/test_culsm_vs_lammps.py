"""CuLSM against the PyPI LAMMPS, both run through imagemech on the same scene.

The scene: the notched 480-particle lattice of ``scenes.NOTCHED`` with three spring types
(stiff ``leb``, soft ``lecs``, interface ``cut``), grips pulled apart along x.

Tolerance 1e-9 (issue 2 and issue 5), relative to the scale of each quantity (see agreement.py).
Why it can hold: with the matched set-up each spring force has the same floating-point
operations in both engines (harmonic/shift/cut k = K/2 exactly, see styles.shift_cut_umin), so
the engines differ only in the order the per-particle force sums are added and in how a clamp
position is advanced (CuLSM adds dt V each step, LAMMPS fix move sets x0 + V t): round-off of
~1e-16 per step, which grows to ~1e-13 over the 2000 steps here (measured: 1e-14..1e-12).  1e-9
leaves three orders of margin, and is still far below any physical difference: one step of one
missing spring force (~1e-3 here) moves particles by ~1e-6.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from agreement import first_break_step, max_rel
from scenes import ALL_COLUMNS, pull_scene

from imagemech.analysis.fracture import broken_from_data
from imagemech.culsm import run_culsm_scene
from imagemech.io import read_data, read_dump_series
from imagemech.lammps import run_lammps_scene
from imagemech.scene import Clamp

TOL = 1e-9
ENERGIES = ("pe", "ke", "etotal")


@pytest.fixture(scope="module")
def scene(notched_data):
    # slow enough that the first spring lets go after ~400 steps: 8 dump frames before it
    return pull_scene(notched_data, speed=0.005, steps=2000, every=50)


@pytest.fixture(scope="module")
def culsm_run(scene, culsm_bin, tmp_path_factory):
    wd = tmp_path_factory.mktemp("culsm")
    res = run_culsm_scene(scene, wd, binary=culsm_bin, threads=1)
    return res.thermo, {f.step: f for f in read_dump_series(wd / "dump.%d.txt")}, wd


_lammps_cache: dict = {}


@pytest.fixture(scope="module")
def lammps_run(scene, tmp_path_factory):
    """LAMMPS runs by (ranks, neighbour setting), each made once per module."""

    def get(nranks: int, neighbor: str):
        key = (nranks, neighbor)
        if key not in _lammps_cache:
            wd = tmp_path_factory.mktemp(f"lammps_{nranks}_{neighbor}")
            res = run_lammps_scene(scene, wd, nranks=nranks, neighbor=neighbor)
            assert f"on {nranks} procs" in res.run.log_path.read_text()
            _lammps_cache[key] = (res.thermo, {f.step: f for f in read_dump_series(wd / "dump.*.txt")}, wd)
        return _lammps_cache[key]

    yield get
    _lammps_cache.clear()


SETUPS = [(1, "paper4"), (2, "paper4"), (1, "paper100"), (2, "paper100")]


def test_scene_breaks_midway(culsm_run):
    thermo, frames, _ = culsm_run
    first = first_break_step(thermo)
    assert first is not None and 300 <= first <= 1000, first
    assert sum(s < first for s in frames) >= 6
    assert thermo["broken"].iloc[-1] > 20  # a real fracture follows


@pytest.mark.parametrize("nranks,neighbor", SETUPS)
def test_positions_and_energies_until_the_first_break(culsm_run, lammps_run, nranks, neighbor):
    cth, cfr, _ = culsm_run
    lth, lfr, _ = lammps_run(nranks, neighbor)
    first = first_break_step(cth)
    assert first_break_step(lth) == first
    pre = [s for s in sorted(cfr) if s < first]
    assert pre == [s for s in sorted(lfr) if s < first]
    x0 = lfr[0].array("x", "y")
    for s in pre:
        xc, xl = cfr[s].array("x", "y"), lfr[s].array("x", "y")
        np.testing.assert_array_equal(cfr[s].ids, lfr[s].ids)
        assert max_rel(xc, xl) < TOL, s                     # relative to the coordinates
        if s > 0:                                           # and to the displacements (stricter)
            assert max_rel(xc - x0, xl - x0) < TOL, s
        assert max_rel(cfr[s].array("vx", "vy"), lfr[s].array("vx", "vy")) < TOL, s
    c = cth[cth["step"] < first].set_index("step")
    l_ = lth.set_index("step").loc[c.index]
    for q in ENERGIES:
        assert max_rel(c[q].to_numpy(), l_[q].to_numpy()) < TOL, q
    assert (c["broken"] == 0).all() and (l_["broken"] == 0).all()


@pytest.mark.parametrize("nranks,neighbor", [(1, "paper4"), (2, "paper100")])
def test_per_atom_stress_equals_compute_stress_atom(culsm_run, lammps_run, nranks, neighbor):
    cth, cfr, _ = culsm_run
    _, lfr, _ = lammps_run(nranks, neighbor)
    first = first_break_step(cth)
    checked = 0
    for s in sorted(cfr):
        if s == 0 or s >= first:  # step 0: every stress is round-off of a lattice at rest
            continue
        sc, sl = cfr[s].array("sxx", "syy", "sxy"), lfr[s].array("sxx", "syy", "sxy")
        for k, name in enumerate(("sxx", "syy", "sxy")):
            assert max_rel(sc[:, k], sl[:, k]) < TOL, (s, name)
        # out-of-plane components: zero in both (2D, vz = 0)
        assert not cfr[s].array("szz", "sxz", "syz").any() and not lfr[s].array("szz", "sxz", "syz").any()
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize("nranks,neighbor", [(1, "paper4"), (2, "paper100")])
def test_matched_style_also_agrees_through_fracture(culsm_run, lammps_run, nranks, neighbor):
    """harmonic/shift/cut + bond/break reproduces CuLSM's breaking rule, not only the elastic part:
    every frame, every thermo row, and the final broken-spring set agree."""
    cth, cfr, cwd = culsm_run
    lth, lfr, lwd = lammps_run(nranks, neighbor)
    assert sorted(cfr) == sorted(lfr)
    for s in sorted(cfr):
        assert max_rel(cfr[s].array("x", "y"), lfr[s].array("x", "y")) < TOL, s
    assert max_rel(cth["pe"], lth["pe"]) < TOL and max_rel(cth["ke"], lth["ke"]) < TOL
    assert list(cth.columns) == list(lth.columns)  # thermo of the same quantities
    np.testing.assert_array_equal(cth["step"].to_numpy(), lth["step"].to_numpy())
    np.testing.assert_allclose(cth["time"], lth["time"], rtol=1e-15, atol=0)
    for col in ("broken", "intact"):
        np.testing.assert_array_equal(cth[col].to_numpy(), lth[col].to_numpy())
    for col in [c for c in cth.columns if c[:2] in ("dx", "dy", "fx", "fy")]:
        assert max_rel(cth[col], lth[col]) < TOL, col
    initial = read_data(_scene_data(cwd))
    bc = broken_from_data(initial, read_data(cwd / "final.data"))
    bl = broken_from_data(initial, read_data(lwd / "final.data"))
    assert bc.sum() > 20
    np.testing.assert_array_equal(bc, bl)


def _scene_data(workdir):
    line = next(ln for ln in (workdir / "in.culsm").read_text().splitlines() if ln.startswith("read_data"))
    return line.split(None, 1)[1]


def test_both_neighbour_settings_give_the_same_trajectory_before_the_break(culsm_run, lammps_run):
    cth, _, _ = culsm_run
    first = first_break_step(cth)
    runs = {k: lammps_run(*k) for k in SETUPS}
    base = runs[(1, "paper4")]
    for key, (th, fr, wd) in runs.items():
        log = wd / "log.lammps"
        text = log.read_text()
        cutoff = 4.0 if key[1] == "paper4" else 100.0
        assert f"comm_modify cutoff {cutoff!r}" in (wd / "in.lammps").read_text()
        assert ("neigh_modify once yes" if key[1] == "paper4" else "neigh_modify every 10 delay 0 check no") in text
        pre = [s for s in sorted(fr) if s < first]
        assert len(pre) >= 6
        for s in pre:
            assert max_rel(fr[s].array("x", "y"), base[1][s].array("x", "y")) < TOL, (key, s)
        assert max_rel(th.loc[th["step"] < first, "pe"], base[0].loc[base[0]["step"] < first, "pe"]) < TOL
        # the rebuild schedule took effect: 'Neighbor list builds = N' in the log
        nbuild = int(text.split("Neighbor list builds =")[1].split()[0])
        if key[1] == "paper100":
            assert nbuild >= 2000 // 10
        else:
            assert nbuild < 2000 // 10  # only the set-up and the steps where bond/break deleted springs


def test_bitwise_identical_on_one_rank_with_either_neighbour_setting(lammps_run, culsm_run):
    """On one rank a rebuild changes no summation order (no atom sorting): the two paper
    settings give the same bits, before and after fracture."""
    a, b = lammps_run(1, "paper4"), lammps_run(1, "paper100")
    for s in sorted(a[1]):
        np.testing.assert_array_equal(a[1][s].values, b[1][s].values)


def test_damped_run_agrees(tmp_path, notched_data, culsm_bin):
    scene = pull_scene(notched_data, speed=0.005, steps=800, every=100, damping=0.02,
                       columns=ALL_COLUMNS)
    c = run_culsm_scene(scene, tmp_path / "c", binary=culsm_bin)
    l_ = run_lammps_scene(scene, tmp_path / "l")
    for q in ENERGIES + ("fx_3", "fx_4"):
        assert max_rel(c.thermo[q], l_.thermo[q]) < TOL, q
    fc = read_dump_series(tmp_path / "c" / "dump.%d.txt")
    fl = read_dump_series(tmp_path / "l" / "dump.*.txt")
    for a, b in zip(fc, fl, strict=True):
        assert a.step == b.step
        assert max_rel(a.array("x", "y"), b.array("x", "y")) < TOL
        if a.step:
            assert max_rel(a.array("sxx", "syy", "sxy"), b.array("sxx", "syy", "sxy")) < TOL


def test_free_clamp_component_and_thermo_columns(tmp_path, notched_data, culsm_bin):
    """A clamp with a free y: CuLSM reports dx only; LAMMPS integrates y like fix nve."""
    base = pull_scene(notched_data, speed=0.004, steps=300, every=100, write_data=None)
    scene = dataclasses.replace(base, clamps=(Clamp(3, (-0.004, None, None)), Clamp(4, (0.004, 0.0, None))))
    c = run_culsm_scene(scene, tmp_path / "c", binary=culsm_bin)
    l_ = run_lammps_scene(scene, tmp_path / "l")
    assert list(c.thermo.columns) == list(l_.thermo.columns)
    assert "dy_3" not in c.thermo.columns and "dy_4" in c.thermo.columns
    for q in ENERGIES + ("dx_3", "fy_3", "fy_4"):
        assert max_rel(c.thermo[q], l_.thermo[q]) < TOL, q
    fc, fl = read_dump_series(tmp_path / "c" / "dump.%d.txt"), read_dump_series(tmp_path / "l" / "dump.*.txt")
    grip = fc[-1].types == 3
    assert np.ptp(fc[-1]["y"][grip]) > 0  # the free component moved per particle
    assert max_rel(fc[-1].array("x", "y"), fl[-1].array("x", "y")) < TOL
