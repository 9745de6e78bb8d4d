"""The GPU benchmark's specimen at any size: a notched three-phase triangular lattice.

Writes OUT.data (LAMMPS data, atomic style, no Bonds) and OUT.data.setup, the culsm commands that
bond it and set up the tensile test (read_data, create_bonds, bond, fix). The setup file is the
one definition of the material: bench/gpu_check.sh prepends it to every script and the paper-scheme
baseline (bench/gpu/paper_scheme.cu) reads its create_bonds and bond lines.

Specimen: aspect 1.5:1, unit spacing; phases from a smooth random field (seeded, so every run and
size gets the same statistics): matrix (~55%), soft inclusions (~30%), stiff inclusions (~15%);
the two outer columns on each side are the clamps (left held, right pulled along x); a slit of
one spacing width cut from the top edge at mid-length through 20% of the height.

usage: throughput_lattice.py NPARTICLES OUT.data
"""
from __future__ import annotations

import io
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

# Particle types: 1 matrix, 2 left clamp, 3 right clamp, 4 soft phase, 5 stiff phase.
# Spring types (K, R0, RC) by the phases they join; clamps are matrix material.
SPRINGS = {
    1: ("matrix", 1.0, 1.0, 1.05),
    2: ("soft", 0.1, 1.0, 1.10),
    3: ("stiff", 2.0, 1.0, 1.03),
    4: ("matrix-soft", 0.2, 1.0, 1.06),
    5: ("matrix-stiff", 1.5, 1.0, 1.04),
    6: ("soft-stiff", 0.3, 1.0, 1.05),
}
MATRIX_LIKE = (1, 2, 3)
PAIRS = (
    [(a, b, 1) for a in MATRIX_LIKE for b in MATRIX_LIKE if a <= b]
    + [(4, 4, 2), (5, 5, 3), (4, 5, 6)]
    + [(a, 4, 4) for a in MATRIX_LIKE]
    + [(a, 5, 5) for a in MATRIX_LIKE]
)
PULL_VELOCITY = 1e-4


def phases(x: np.ndarray, y: np.ndarray, seed: int = 7) -> np.ndarray:
    """Phase of each site from a sum of random plane waves (wavelength ~12 spacings)."""
    rng = np.random.default_rng(seed)
    field = np.zeros_like(x)
    for _ in range(8):
        angle, phase = rng.uniform(0, 2 * np.pi, 2)
        k = 2 * np.pi / rng.uniform(8, 16)
        field += np.cos(k * (np.cos(angle) * x + np.sin(angle) * y) + phase)
    soft_cut, stiff_cut = np.quantile(field, [0.30, 0.85])
    return np.where(field < soft_cut, 4, np.where(field > stiff_cut, 5, 1))


def _format(rows: np.ndarray) -> str:
    buf = io.StringIO()
    np.savetxt(buf, rows, fmt="%d %d %.17g %.17g %g")
    return buf.getvalue()


def atom_lines(rows: np.ndarray) -> str:
    """The Atoms rows as text, formatted by all cores (16M rows take ~80 s on one)."""
    chunks = np.array_split(rows, max(1, min(64, len(rows) // 100_000)))
    if len(chunks) == 1:
        return _format(rows)
    with ProcessPoolExecutor(max_workers=os.cpu_count()) as pool:
        return "".join(pool.map(_format, chunks))


def write_lattice(n_target: int, path: str) -> int:
    ny = max(4, int(round(np.sqrt(n_target / 1.5))))
    nx = max(8, int(round(n_target / ny)))
    j, i = np.divmod(np.arange(nx * ny), nx)
    x = i + 0.5 * (j % 2)
    y = j * (np.sqrt(3.0) / 2)
    t = phases(x, y)
    t = np.where(i < 2, 2, np.where(i >= nx - 2, 3, t))
    keep = ~((np.abs(x - nx / 2) < 0.75) & (j >= 0.8 * ny))  # the notch
    x, y, t = x[keep], y[keep], t[keep]
    n = x.size
    with open(path, "w") as f:
        f.write(f"notched three-phase triangular lattice {nx} x {ny}\n\n{n} atoms\n5 atom types\n\n")
        f.write(f"-1 {nx + 1} xlo xhi\n-1 {y.max() + 1} ylo yhi\n-0.5 0.5 zlo zhi\n\n")
        f.write("Masses\n\n" + "".join(f"{k} 1\n" for k in range(1, 6)) + "\nAtoms # atomic\n\n")
        f.write(atom_lines(np.column_stack([np.arange(1, n + 1), t, x, y, np.zeros(n)])))
    with open(path + ".setup", "w") as f:
        f.write(f"read_data {path}\n")
        f.writelines(f"create_bonds {a} {b} {s} 0.9 1.1\n" for a, b, s in PAIRS)
        f.writelines(f"bond {s} leb {k} {r0} {rc}  # {name}\n" for s, (name, k, r0, rc) in SPRINGS.items())
        f.write(f"fix 2 0 0 0\nfix 3 {PULL_VELOCITY} 0 0\n")
    return n


if __name__ == "__main__":
    print(write_lattice(int(sys.argv[1]), sys.argv[2]))
