"""LAMMPS data file writer (atom_style bond), the engine's model format.

Layout (every reader of the project reads it: LAMMPS ``read_data``, ASE, OVITO, culsm)::

    <title line>

    N atoms
    M bonds
    T atom types
    B bond types

    xlo xhi / ylo yhi / zlo zhi      (2D: z is a slab of the given thickness around 0)

    Masses            one line per atom type
    Atoms # bond      id mol type x y z   (mol = the particle's phase)
    Bonds             id type i j         (omitted when M = 0)

Ids are 1..N in lattice order; numbers are ``%d`` and ``%.17g`` (round-trip exact).
"""

from __future__ import annotations

import hashlib
from typing import BinaryIO

from .model import ParticleModel
from .textformat import ConstColumn, CountColumn, FloatColumn, UIntColumn, write_rows


class _HashingWriter:
    """File wrapper that hashes and counts what passes through."""

    def __init__(self, out: BinaryIO) -> None:
        self._out = out
        self.sha256 = hashlib.sha256()
        self.size = 0

    def write(self, data: bytes | memoryview) -> int:
        self.sha256.update(data)
        self.size += len(data)
        return self._out.write(data)


def _g(x: float) -> str:
    return "%.17g" % (x + 0.0)


def write_lammps_data(out: BinaryIO, model: ParticleModel, title: str) -> str:
    """Write ``model`` as a LAMMPS data file; returns the file's sha256."""
    w = _HashingWriter(out)
    n, m = model.n_atoms, model.n_bonds
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = model.box
    header = [
        title.replace("\n", " "),
        "",
        f"{n} atoms",
        f"{m} bonds",
        f"{len(model.atom_types)} atom types",
        f"{len(model.bond_types)} bond types",
        "",
        f"{_g(xlo)} {_g(xhi)} xlo xhi",
        f"{_g(ylo)} {_g(yhi)} ylo yhi",
        f"{_g(zlo)} {_g(zhi)} zlo zhi",
        "",
        "Masses",
        "",
    ]
    header += [f"{t.type} {_g(t.mass)}" for t in model.atom_types]
    header += ["", "Atoms # bond", "", ""]
    w.write("\n".join(header).encode("ascii"))
    xyz = model.positions
    z = xyz[:, 2] if xyz.shape[1] > 2 else None
    atom_columns = [
        CountColumn(1, n),
        UIntColumn(model.phase),
        UIntColumn(model.atom_type),
        FloatColumn(xyz[:, 0]),
        FloatColumn(xyz[:, 1]),
        FloatColumn(z) if z is not None else ConstColumn(b"0"),
    ]
    write_rows(w, atom_columns, n)
    if m:
        w.write(b"\nBonds\n\n")
        bond_columns = [
            CountColumn(1, m),
            UIntColumn(model.bond_type),
            UIntColumn(model.bonds[:, 0], offset=1),
            UIntColumn(model.bonds[:, 1], offset=1),
        ]
        write_rows(w, bond_columns, m)
    return w.sha256.hexdigest()
