"""Data-file reader/writer: round trip, agreement with ASE and LAMMPS, and bad input."""

from __future__ import annotations

import re

import ase.io
import numpy as np
import pytest
from input_errors import assert_input_error
from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.io import InputFormatError, read_data, write_data
from imagemech.lammps import load_lammps


@pytest.fixture(scope="module")
def jittered(tmp_path_factory):
    d = triangular_lattice(LatticeSpec(nx=9, ny=7, jitter=0.05, clamp_columns=1, notch_length=3))
    rng = np.random.default_rng(7)
    d.v = rng.normal(size=d.x.shape) * 1e-3
    d.v[:, 2] = 0
    # non-contiguous, shuffled ids: the reader must sort and map them
    d.ids = d.ids * 3 + 100
    d.bonds = d.bonds * 3 + 100
    path = write_data(tmp_path_factory.mktemp("data") / "j.data", d)
    return d, path


def test_round_trip_is_exact(jittered):
    d, path = jittered
    r = read_data(path)
    assert r.atom_style == "bond"
    np.testing.assert_array_equal(r.ids, d.ids)
    np.testing.assert_array_equal(r.x, d.x)       # %.17g round-trips float64 exactly
    np.testing.assert_array_equal(r.v, d.v)
    np.testing.assert_array_equal(r.bonds, d.bonds)
    np.testing.assert_array_equal(r.bond_types, d.bond_types)
    assert r.masses == d.masses and r.natomtypes == 4 and r.nbondtypes == 3
    np.testing.assert_allclose(r.bond_lengths(), d.bond_lengths(), rtol=0)


def test_agrees_with_ase(jittered):
    _, path = jittered
    r = read_data(path)
    a = ase.io.read(path, format="lammps-data", atom_style="bond", units="metal")  # metal: no scaling
    order = np.argsort(a.arrays["id"])
    np.testing.assert_array_equal(a.arrays["id"][order], r.ids)
    np.testing.assert_array_equal(a.arrays["type"][order], r.types)
    np.testing.assert_allclose(a.positions[order], r.x, rtol=0, atol=1e-12)
    # ASE lists bonds per atom as "j(type)" with j an index into its (id-sorted) atoms
    ase_bonds = set()
    for i, entry in enumerate(a.arrays["bonds"]):
        for m in re.finditer(r"(\d+)\((\d+)\)", entry):
            j, t = int(m.group(1)), int(m.group(2))
            ase_bonds.add((min(i, j), max(i, j), t))
    bi = r.bond_indices()
    ours = {(min(p, q), max(p, q), int(t)) for (p, q), t in zip(bi.tolist(), r.bond_types)}
    assert ours == ase_bonds


def test_agrees_with_lammps_read_data(jittered):
    _, path = jittered
    r = read_data(path)
    lmp = load_lammps().lammps(cmdargs=["-log", "none", "-screen", "none"])
    try:
        lmp.commands_string(f"units lj\ndimension 2\nboundary s s p\natom_style bond\n"
                            f"atom_modify map array sort 0 0.0\nread_data {path}")
        ids = lmp.numpy.extract_atom("id").copy()
        x = lmp.numpy.extract_atom("x")[: len(ids)].copy()
        nb, flat = lmp.gather_bonds()
        bonds = np.ctypeslib.as_array(flat).reshape(nb, 3)  # type, atom1, atom2
    finally:
        lmp.close()
    order = np.argsort(ids)
    np.testing.assert_array_equal(ids[order], r.ids)
    np.testing.assert_array_equal(x[order], r.x)
    lam = {(min(a, b), max(a, b), t) for t, a, b in bonds.tolist()}
    ours = {(min(a, b), max(a, b), int(t)) for (a, b), t in zip(r.bonds.tolist(), r.bond_types)}
    assert lam == ours


GOOD = """title

4 atoms
1 bonds
2 atom types
1 bond types

0 3 xlo xhi
0 3 ylo yhi
-0.5 0.5 zlo zhi

Masses

1 1.0
2 2.0

Atoms # bond

1 1 1 0.0 0.0 0.0
2 1 1 1.0 0.0 0.0
7 1 2 0.0 1.0 0.0
4 1 2 1.0 1.0 0.0

Bonds

1 1 1 2
"""


def test_good_file_and_atomic_style(tmp_path):
    p = tmp_path / "g.data"
    p.write_text(GOOD)
    d = read_data(p)
    assert d.ids.tolist() == [1, 2, 4, 7] and d.types.tolist() == [1, 1, 2, 2]
    atomic = GOOD.replace("Atoms # bond", "Atoms").replace(" 1 1 0.0", " 1 0.0").replace(" 1 2 0.0", " 2 0.0") \
        .replace(" 1 2 1.0", " 2 1.0").replace(" 1 1 1.0", " 1 1.0")
    p.write_text(atomic)
    d2 = read_data(p)
    assert d2.atom_style == "atomic" and d2.types.tolist() == [1, 1, 2, 2]
    np.testing.assert_array_equal(d2.x, d.x)


BAD = {
    "missing atoms count": (GOOD.replace("4 atoms\n", ""), 0, "atoms"),
    "unknown header": (GOOD.replace("1 bond types", "1 bond kinds"), 6, "unrecognised header"),
    "unknown section": (GOOD.replace("Masses", "Massez"), 12, "unknown or unsupported section"),
    "short Atoms": (GOOD.replace("4 1 2 1.0 1.0 0.0\n", ""), 17, "has 3 lines, header says 4"),
    "non-numeric coordinate": (GOOD.replace("1 1 1 0.0 0.0 0.0", "1 1 1 0.0 abc 0.0"), 19, "'abc' is not a number"),
    "non-finite coordinate": (GOOD.replace("2 1 1 1.0 0.0 0.0", "2 1 1 nan 0.0 0.0"), 20, "non-finite"),
    "wrong column count": (GOOD.replace("7 1 2 0.0 1.0 0.0", "7 1 2 0.0 1.0"), 21, "columns"),
    "duplicate atom id": (GOOD.replace("4 1 2 1.0 1.0 0.0", "2 1 2 1.0 1.0 0.0"), 22, "duplicate atom id 2"),
    "undefined atom type": (GOOD.replace("7 1 2 0.0", "7 1 5 0.0"), 21, "atom type 5 outside 1..2"),
    "bond to missing atom": (GOOD.replace("1 1 1 2\n", "1 1 1 9\n"), 26, "missing atom 9"),
    "zero mass": (GOOD.replace("2 2.0", "2 0.0"), 15, "must be > 0"),
    "bond type out of range": (GOOD.replace("1 1 1 2\n", "1 2 1 2\n"), 26, "bond type 2 outside 1..1"),
    "self bond": (GOOD.replace("1 1 1 2\n", "1 1 2 2\n"), 26, "joins an atom to itself"),
    "no Bonds section": (GOOD.split("Bonds")[0], 0, "no Bonds section"),
    "fractional id": (GOOD.replace("7 1 2 0.0", "7.5 1 2 0.0"), 21, "must be an integer"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_names_file_line_and_problem(tmp_path, case):
    assert_input_error(read_data, tmp_path / "bad.data", *BAD[case])


def test_missing_file(tmp_path):
    with pytest.raises(InputFormatError, match=r"nope.data:0: cannot read"):
        read_data(tmp_path / "nope.data")
