"""A homogeneous triangular lattice as a LAMMPS data file (atomic style, no Bonds: culsm's
create_bonds builds the springs), for raw engine throughput at any size. Material scenes come
from img2particle; this fixture only needs to be large and fast to write.

usage: throughput_lattice.py NPARTICLES OUT.data
"""
from __future__ import annotations

import sys

import numpy as np


def write_lattice(n_target: int, path: str) -> int:
    ny = max(2, int(round(np.sqrt(n_target / 1.5))))  # aspect 1.5:1 like a tensile specimen
    nx = max(2, int(round(n_target / ny)))
    j, i = np.divmod(np.arange(nx * ny), nx)
    x = i + 0.5 * (j % 2)
    y = j * (np.sqrt(3.0) / 2)
    # Types: 1 bulk, 2 and 3 the left and right clamp columns (two columns each).
    t = np.where(i < 2, 2, np.where(i >= nx - 2, 3, 1))
    n = nx * ny
    with open(path, "w") as f:
        f.write(f"triangular lattice {nx} x {ny}\n\n{n} atoms\n3 atom types\n\n")
        f.write(f"-1 {nx + 1} xlo xhi\n-1 {y.max() + 1} ylo yhi\n-0.5 0.5 zlo zhi\n\nMasses\n\n1 1\n2 1\n3 1\n\n")
        f.write("Atoms # atomic\n\n")
        np.savetxt(f, np.column_stack([np.arange(1, n + 1), t, x, y, np.zeros(n)]), fmt="%d %d %.17g %.17g %g")
    return n


if __name__ == "__main__":
    print(write_lattice(int(sys.argv[1]), sys.argv[2]))
