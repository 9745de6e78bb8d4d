"""Small scenes shared by the tests (and the LAMMPS matching study)."""

from __future__ import annotations

from pathlib import Path

from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.io.datafile import LatticeData, write_data
from imagemech.scene import Clamp, Dump, Scene, Spring

ALL_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "sxx", "syy", "szz", "sxy", "sxz", "syz")

# 30 x 16 triangular lattice (480 particles, ~1330 springs), a mode-I notch 5 r0 deep from the
# bottom edge at mid length and two soft inclusions; grips at both ends pulled apart along x.
NOTCHED = LatticeSpec(nx=30, ny=16, notch_length=5, notch_axis="y", clamp_columns=1,
                      inclusions=((8, 8, 3.0), (22, 6, 2.5)))


def notched_lattice() -> LatticeData:
    return triangular_lattice(NOTCHED)


def write_notched(path: Path) -> Path:
    return write_data(path, notched_lattice())


def three_type_springs(interface: str = "cut") -> dict[int, Spring]:
    """Stiff leb, soft lecs, and a weak interface type (cut by default, else leb)."""
    inter = Spring(interface, 0.3, 1.0, 1.015) if interface != "lecs" else Spring("lecs", 0.3, epsc=0.015)
    return {1: Spring("leb", 1.0, 1.0, 1.02), 2: Spring("lecs", 0.5, epsc=0.03), 3: inter}


def pull_scene(data_file: Path, *, speed: float = 0.005, steps: int = 2000, every: int = 100,
               interface: str = "cut", damping: float = 0.0, columns=ALL_COLUMNS,
               write_data: str | None = "final.data", halt: float | None = None) -> Scene:
    """Mode-I tension: grips (types 3, 4) pulled apart at +-speed along x, y held, dt = 0.05."""
    return Scene(data_file=data_file, springs=three_type_springs(interface), dt=0.05, steps=steps,
                 clamps=(Clamp(3, (-speed, 0.0, None)), Clamp(4, (speed, 0.0, None))),
                 damping=damping, thermo_every=every, dumps=(Dump("dump.%d.txt", every, tuple(columns)),),
                 write_data=write_data, halt_failure=halt)
