"""Dump, thermo-CSV and LAMMPS-log readers, against OVITO / ASE / the LAMMPS tools and on bad input.

The dump reader is our own (one numpy conversion per frame; OVITO and ASE build a particle
object per frame and ASE drops the stress columns), so it is checked value for value against
OVITO's importer on dumps written by both engines, and against ASE for positions.
"""

from __future__ import annotations

import ase.io
import numpy as np
import ovito.io as ovito_io
import pytest
from input_errors import assert_input_error
from scenes import pull_scene

from imagemech.culsm import run_culsm_scene
from imagemech.io import InputFormatError, read_culsm_thermo, read_dump, read_dump_series, read_lammps_log
from imagemech.io.thermo import read_loop_times, write_thermo_csv
from imagemech.lammps import run_lammps_scene

OVITO_NAMES = {"x": ("Position", 0), "y": ("Position", 1), "z": ("Position", 2), "vx": ("Velocity", 0),
               "vy": ("Velocity", 1), "vz": ("Velocity", 2), "id": ("Particle Identifier", None),
               "type": ("Particle Type", None)}


@pytest.fixture(scope="module")
def runs(notched_data, culsm_bin, tmp_path_factory):
    wd = tmp_path_factory.mktemp("readers")
    scene = pull_scene(notched_data, speed=0.01, steps=300, every=100)
    run_culsm_scene(scene, wd / "culsm", binary=culsm_bin)
    run_lammps_scene(scene, wd / "lammps")
    return {"culsm": wd / "culsm" / "dump.%d.txt", "lammps": wd / "lammps" / "dump.*.txt"}


@pytest.mark.parametrize("engine", ["culsm", "lammps"])
def test_dump_reader_matches_ovito(runs, engine):
    frames = read_dump_series(runs[engine])
    assert [f.step for f in frames] == [0, 100, 200, 300]
    pipe = ovito_io.import_file(str(runs[engine]).replace("%d", "*"))
    assert pipe.source.num_frames == len(frames)
    for k, f in enumerate(frames):
        data = pipe.compute(k)
        assert data.attributes["Timestep"] == f.step
        order = np.argsort(np.asarray(data.particles["Particle Identifier"]))
        for col in f.columns:
            name, comp = OVITO_NAMES.get(col, (col, None))
            ref = np.asarray(data.particles[name])[order]
            ref = ref[:, comp] if comp is not None else ref
            # OVITO's number parser is not correctly rounded: it can be off the shortest
            # round-trip decimals both engines write (measured: up to 2 ulp; ours is exact, below)
            ulps = np.abs(f[col] - ref) / np.spacing(np.abs(ref))
            assert ulps.max() <= 2, f"{engine} step {f.step} {col}: {ulps.max()} ulp"
        assert np.all(np.diff(f.ids) > 0)
        # exact: every value is the float64 that Python's correctly rounded parser gives
        path = f.source
        rows = sorted((ln.split() for ln in open(path).read().splitlines()[9:]), key=lambda r: int(r[0]))
        np.testing.assert_array_equal(f.values, np.array([[float(t) for t in r] for r in rows]))
        lo, hi = np.asarray(data.cell[:, 3]), np.asarray(data.cell[:, 3] + data.cell[:, :3].sum(axis=1))
        np.testing.assert_allclose(f.box[:, 0], lo, rtol=0, atol=1e-12)
        np.testing.assert_allclose(f.box[:, 1], hi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("engine", ["culsm", "lammps"])
def test_dump_positions_match_ase(runs, engine):
    f = read_dump_series(runs[engine])[-1]
    path = str(runs[engine]).replace("%d", "300").replace("*", "300")
    atoms = ase.io.read(path, format="lammps-dump-text", index=-1)
    # ASE sorts by id and keeps positions as written (no unit conversion for lammps dumps)
    np.testing.assert_allclose(atoms.positions, f.positions, rtol=0, atol=1e-12)


def test_dump_series_accepts_both_patterns_and_orders_by_step(runs, tmp_path):
    a = read_dump_series(runs["culsm"])
    b = read_dump_series(str(runs["culsm"]).replace("%d", "*"))
    assert [f.step for f in a] == [f.step for f in b]
    # a multi-frame file, frames appended out of order of ids
    text = "".join((runs["culsm"].parent / f"dump.{s}.txt").read_text() for s in (0, 100))
    p = tmp_path / "multi.dump"
    p.write_text(text)
    frames = read_dump(p)
    assert [f.step for f in frames] == [0, 100]
    np.testing.assert_array_equal(frames[1].values, a[1].values)
    with pytest.raises(InputFormatError, match="no dump files match"):
        read_dump_series(tmp_path / "none.%d.txt")


FRAME = """ITEM: TIMESTEP
5
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS ss ss pp
0 1
0 1
-0.5 0.5
ITEM: ATOMS id type x y z
2 1 0.5 0.5 0
1 1 0.25 0.5 0
"""

BAD_DUMPS = {
    "truncated": (FRAME.rsplit("\n", 2)[0] + "\n", 11, "has 1 atom lines, header says 2"),
    "bad step": (FRAME.replace("\n5\n", "\nfive\n"), 2, "not an integer"),
    "bad number": (FRAME.replace("0.25", "zz"), 11, "'zz' is not a number"),
    "short row": (FRAME.replace("1 1 0.25 0.5 0", "1 1 0.25 0.5"), 11, "4 values, expected 5"),
    "no atoms item": (FRAME.replace("ITEM: ATOMS id type x y z", "ITEM: ATOM id"), 9, "expected 'ITEM: ATOMS'"),
    "garbage first": ("hello\n" + FRAME, 1, "expected 'ITEM: TIMESTEP'"),
    "triclinic": (FRAME.replace("ss ss pp", "xy xz yz ss ss pp"), 5, "triclinic"),
}


def test_good_frame_is_sorted_by_id(tmp_path):
    p = tmp_path / "ok.dump"
    p.write_text(FRAME)
    (f,) = read_dump(p)
    assert f.step == 5 and f.ids.tolist() == [1, 2] and f["x"].tolist() == [0.25, 0.5]
    with pytest.raises(KeyError, match="no column 'sxx'"):
        f["sxx"]


@pytest.mark.parametrize("case", sorted(BAD_DUMPS))
def test_bad_dumps_name_file_and_line(tmp_path, case):
    assert_input_error(read_dump, tmp_path / "bad.dump", *BAD_DUMPS[case])


def test_culsm_thermo_csv(runs, tmp_path):
    th = read_culsm_thermo(runs["culsm"].parent / "thermo.csv")
    assert th.attrs["provenance"].startswith("culsm ")
    assert th["step"].dtype == np.int64 and th["step"].tolist() == [0, 100, 200, 300]
    # the writer's CSV reads back identically (17 significant digits)
    out = write_thermo_csv(th, tmp_path / "t.csv", "test provenance")
    back = read_culsm_thermo(out)
    assert back.attrs["provenance"] == "test provenance"
    np.testing.assert_array_equal(back.to_numpy(), th.to_numpy())
    (tmp_path / "noprov.csv").write_text("step,pe,ke,etotal\n0,1,2,3\n")
    with pytest.raises(InputFormatError, match=r"noprov.csv:1: first line"):
        read_culsm_thermo(tmp_path / "noprov.csv")
    (tmp_path / "nan.csv").write_text("# culsm x\nstep,pe,ke,etotal\n0,1,2,3\n1,abc,2,3\n")
    with pytest.raises(InputFormatError, match=r"nan.csv:4: column 'pe'"):
        read_culsm_thermo(tmp_path / "nan.csv")
    (tmp_path / "cols.csv").write_text("# culsm x\nstep,pe,ke\n0,1,2\n")
    with pytest.raises(InputFormatError, match=r"cols.csv:2: header lacks column 'etotal'"):
        read_culsm_thermo(tmp_path / "cols.csv")


def test_lammps_log_reader(runs, tmp_path):
    log = runs["lammps"].parent / "log.lammps"
    th = read_lammps_log(log)
    # colname renamed the thermo columns to CuLSM's; LAMMPS' own values kept under *_lammps
    for col in ("step", "time", "pe", "ke", "etotal", "intact", "broken", "dx_3", "fx_4", "pe_lammps", "bonds_lammps"):
        assert col in th.columns, col
    assert th["step"].tolist() == [0, 100, 200, 300]  # the set-up 'run 0' row merged into step 0
    assert not th.isna().any().any()
    loops = read_loop_times(log)
    assert loops["steps"].tolist()[-1] == 300 and (loops["nranks"] == 1).all()
    bad = tmp_path / "log.bad"
    bad.write_text("LAMMPS (x)\nthermo_style custom pe step\n  PotEng Step\n  1.0 0\nLoop time of 1 on 1 procs for 0 steps with 2 atoms\n")
    with pytest.raises(InputFormatError, match="must start with 'step'"):
        read_lammps_log(bad)
    err = tmp_path / "log.err"
    err.write_text("LAMMPS (x)\nERROR: Unknown command: frobnicate (src/input.cpp:1)\n")
    with pytest.raises(InputFormatError, match="LAMMPS reported: ERROR: Unknown command"):
        read_lammps_log(err)
    with pytest.raises(InputFormatError, match="did not finish"):
        read_loop_times(err)
