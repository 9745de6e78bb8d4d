"""The data file as LAMMPS read_data, ASE, OVITO and culsm see it.

Each reader must report the model's particle and spring counts, its box, and (where the reader
exposes them) the exact positions, types and spring list; the spring count of a full model
must equal the lattice topology's closed form.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
from i2p_support import read_data

from img2particle import run
from img2particle.config import config_from_mapping
from img2particle.pipeline import RunResult

SPRINGS = [
    {"phases": [1, 1], "K": 2.0e-3, "R0": 5.0, "RC": 5.1},
    {"phases": [1, 2], "K": 5.0e-4, "R0": 5.0, "RC": 5.3},
    {"phases": [2, 2], "K": 1.0e-4, "R0": 5.0, "RC": 5.5},
]


def convert(image: Path, out: Path, **sections: Any) -> RunResult:
    config = {
        "image": str(image),
        "output": {"data": str(out)},
        "lattice": {"spacing": 5.0},
        "springs": SPRINGS,
        **sections,
    }
    return run(config_from_mapping(config), durable=False)


@pytest.fixture
def full_model(disc_png: Path, tmp_path: Path) -> RunResult:
    """No voids, no notch: every lattice site is a particle, every lattice spring a spring."""
    return convert(disc_png, tmp_path / "full.data")


@pytest.fixture
def notched_model(disc_png: Path, tmp_path: Path) -> RunResult:
    return convert(
        disc_png,
        tmp_path / "notched.data",
        notches=[{"kind": "edge", "depth": 60.0, "width": 12.0}],
        model={"masses": [2.0, 3.0], "clamp_mass": 7.0},
    )


def model_bonds(result: RunResult) -> set[tuple[int, int, int]]:
    """(type, id_i, id_j) with 1-based ids, i < j."""
    m = result.model
    return {(int(t), int(i) + 1, int(j) + 1) for t, (i, j) in zip(m.bond_type, m.bonds)}


def topology_springs(result: RunResult) -> int:
    """Closed form for a full nx x ny triangular lattice: rows, plus two diagonals per row pair."""
    nx, ny = result.model.lattice.nx, result.model.lattice.ny  # type: ignore[attr-defined]
    return (nx - 1) * ny + (ny - 1) * (2 * nx - 1)


def test_spring_count_is_the_lattice_topology(full_model: RunResult) -> None:
    m = full_model.model
    assert m.n_atoms == m.lattice.n_sites
    assert m.n_bonds == topology_springs(full_model) == m.stats.lattice_springs


def test_our_parser(notched_model: RunResult) -> None:
    m = notched_model.model
    data = read_data(notched_model.outputs.data)
    assert data.counts == {"atoms": m.n_atoms, "bonds": m.n_bonds, "atom types": 4, "bond types": 3}
    assert data.atoms_comment == "bond"
    assert data.masses == {1: 2.0, 2: 3.0, 3: 7.0, 4: 7.0}
    np.testing.assert_array_equal(data.box, np.array(m.box))
    np.testing.assert_array_equal(data.atoms[:, 0], np.arange(1, m.n_atoms + 1))
    np.testing.assert_array_equal(data.atoms[:, 1], m.phase)
    np.testing.assert_array_equal(data.atoms[:, 2], m.atom_type)
    np.testing.assert_array_equal(data.atoms[:, 3:5], m.positions)  # %.17g: exact
    assert {(int(t), int(i), int(j)) for _, t, i, j in data.bonds} == model_bonds(notched_model)


def test_sidecar_has_the_callers_parameters(notched_model: RunResult) -> None:
    m = notched_model.model
    sidecar = json.loads(Path(notched_model.outputs.springs).read_text())  # type: ignore[arg-type]
    got = {tuple(b["phases"]): (b["K"], b["R0"], b["RC"]) for b in sidecar["bond_types"]}
    assert got == {tuple(s["phases"]): (s["K"], s["R0"], s["RC"]) for s in SPRINGS}
    counts = np.bincount(m.bond_type, minlength=4)
    assert [b["count"] for b in sidecar["bond_types"]] == counts[1:].tolist()
    assert [(t["type"], t["role"]) for t in sidecar["atom_types"]] == [(1, "phase"), (2, "phase"), (3, "clamp_left"), (4, "clamp_right")]


@pytest.mark.parametrize("model", ["full_model", "notched_model"])
def test_lammps_read_data(model: str, request: pytest.FixtureRequest, make_lammps: Callable[[], Any]) -> None:
    result: RunResult = request.getfixturevalue(model)
    m = result.model
    lmp = make_lammps()
    lmp.commands_string(
        f"""
        units lj
        dimension 2
        boundary f f p
        atom_style bond
        read_data {result.outputs.data}
        """
    )
    assert lmp.get_natoms() == m.n_atoms
    assert lmp.extract_global("nbonds") == m.n_bonds
    if model == "full_model":
        assert lmp.extract_global("nbonds") == topology_springs(result)
    lo, hi = lmp.extract_box()[:2]
    np.testing.assert_array_equal([lo, hi], np.array(m.box).T)
    ids = lmp.numpy.extract_atom("id")
    order = np.argsort(ids)
    x = lmp.numpy.extract_atom("x")[order]
    np.testing.assert_array_equal(x[:, :2], m.positions)
    np.testing.assert_array_equal(lmp.numpy.extract_atom("type")[order], m.atom_type)
    np.testing.assert_array_equal(lmp.numpy.extract_atom("molecule")[order], m.phase)
    bonds = lmp.numpy.gather_bonds()  # rows (type, id_i, id_j)
    got = {(int(t), min(int(i), int(j)), max(int(i), int(j))) for t, i, j in bonds}
    assert got == model_bonds(result)


@pytest.mark.parametrize("model", ["full_model", "notched_model"])
def test_ase(model: str, request: pytest.FixtureRequest) -> None:
    import ase.io

    result: RunResult = request.getfixturevalue(model)
    m = result.model
    atoms = ase.io.read(result.outputs.data, format="lammps-data", atom_style="bond", units="real")
    assert len(atoms) == m.n_atoms
    np.testing.assert_allclose(atoms.cell.lengths(), [b[1] - b[0] for b in m.box], rtol=1e-15)
    order = np.argsort(atoms.arrays["id"])
    # ASE moves the box origin to 0 (it is 0 here) and converts lengths (real: 1 A = 1): round-off only
    np.testing.assert_allclose(atoms.get_positions()[order][:, :2], m.positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(atoms.arrays["type"][order], m.atom_type)
    np.testing.assert_array_equal(atoms.arrays["mol-id"][order], m.phase)
    expected_mass = np.array([0.0, *(t.mass for t in m.atom_types)])[m.atom_type]
    # ASE converts masses from the data file's units to its own: rounding at 1e-9 relative
    np.testing.assert_allclose(atoms.get_masses()[order], expected_mass, rtol=1e-9)
    # ASE lists each bond at its first atom as "partner(type)" with 0-based partner indices
    got = set()
    for index, entry in zip(atoms.arrays["id"], atoms.arrays["bonds"]):
        if entry == "_":
            continue
        for item in entry.split(","):
            partner, kind = item.rstrip(")").split("(")
            got.add((int(kind), int(index), int(partner) + 1))
    assert len(got) == m.n_bonds
    if model == "full_model":
        assert len(got) == topology_springs(result)
    assert got == model_bonds(result)


def test_ovito(notched_model: RunResult) -> None:
    from ovito.io import import_file

    m = notched_model.model
    data = import_file(str(notched_model.outputs.data), atom_style="bond").compute()
    assert data.particles.count == m.n_atoms
    assert data.particles.bonds.count == m.n_bonds
    np.testing.assert_allclose(np.diag(data.cell[:, :3]), [b[1] - b[0] for b in m.box], rtol=1e-15)
    ids = np.asarray(data.particles["Particle Identifier"])
    topology = np.asarray(data.particles.bonds.topology)
    types = np.asarray(data.particles.bonds["Bond Type"])
    ends = np.sort(ids[topology], axis=1)
    got = {(int(t), int(i), int(j)) for t, (i, j) in zip(types, ends)}
    assert got == model_bonds(notched_model)


def test_culsm_reads_the_model(notched_model: RunResult, culsm_bin: Path) -> None:
    """culsm reads the data file with the sidecar's spring parameters and writes it back unchanged."""
    m = notched_model.model
    sidecar = json.loads(Path(notched_model.outputs.springs).read_text())  # type: ignore[arg-type]
    lines = [f"read_data {Path(notched_model.outputs.data).name}"]
    lines += [f"bond {b['type']} leb {b['K']!r} {b['R0']!r} {b['RC']!r}" for b in sidecar["bond_types"]]
    clamps = sidecar["clamps"]
    lines += [f"fix {clamps['lower_type']} 0 0 0", f"fix {clamps['upper_type']} 0 0 0"]
    lines += ["run 1 0", "write_data back.data"]
    folder = Path(notched_model.outputs.data).parent
    (folder / "in.culsm").write_text("\n".join(lines) + "\n")
    proc = subprocess.run([str(culsm_bin), "--quiet", "in.culsm"], cwd=folder, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    back = read_data(folder / "back.data")
    assert back.counts["atoms"] == m.n_atoms and back.counts["bonds"] == m.n_bonds
    np.testing.assert_array_equal(back.box, np.array(m.box))
    np.testing.assert_array_equal(back.atoms[:, 2], m.atom_type)
    np.testing.assert_array_equal(back.atoms[:, 3:5], m.positions)  # culsm writes 17 digits
    assert {(int(t), min(int(i), int(j)), max(int(i), int(j))) for _, t, i, j in back.bonds} == model_bonds(notched_model)
