"""Test helpers: an independent LAMMPS data file parser and small pictures.

The parser is deliberately naive (split on white space, sections by keyword) so that it checks
the writer's output rather than sharing its code.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np


SECTIONS = ("Masses", "Atoms", "Velocities", "Bonds")


@dataclass(frozen=True)
class DataFile:
    counts: dict[str, int]  # "atoms", "bonds", "atom types", "bond types"
    box: np.ndarray  # (3, 2)
    masses: dict[int, float]
    atoms: np.ndarray  # (N, 6) float: id mol type x y z, sorted by id
    bonds: np.ndarray  # (M, 4) int: id type i j, sorted by id
    atoms_comment: str


def read_data(path: Path) -> DataFile:
    lines = Path(path).read_text().splitlines()
    counts: dict[str, int] = {}
    box = np.zeros((3, 2))
    i = 1  # line 0 is the title
    while i < len(lines):
        line = lines[i].split("#")[0].strip()
        if line in SECTIONS:
            break
        parts = line.split()
        if len(parts) >= 2 and parts[-1] in ("atoms", "bonds"):
            counts[parts[-1]] = int(parts[0])
        elif len(parts) == 3 and parts[1:] == ["atom", "types"]:
            counts["atom types"] = int(parts[0])
        elif len(parts) == 3 and parts[1:] == ["bond", "types"]:
            counts["bond types"] = int(parts[0])
        elif len(parts) == 4 and parts[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            box["xyz".index(parts[2][0])] = [float(parts[0]), float(parts[1])]
        i += 1
    sections: dict[str, list[list[str]]] = {}
    comment = ""
    name = None
    for raw in lines[i:]:
        word = raw.split("#")[0].strip()
        if word in SECTIONS:
            name = word
            sections[name] = []
            if name == "Atoms" and "#" in raw:
                comment = raw.split("#", 1)[1].strip()
            continue
        if word and name is not None:
            sections[name].append(word.split())
    masses = {int(t): float(m) for t, m in sections.get("Masses", [])}
    atoms = np.array([row[:6] for row in sections.get("Atoms", [])], dtype=float).reshape(-1, 6)  # no image flags
    bonds = np.array(sections.get("Bonds", []), dtype=np.int64).reshape(-1, 4)
    return DataFile(counts, box, masses, atoms[np.argsort(atoms[:, 0])], bonds[np.argsort(bonds[:, 0])], comment)


def disc_image(shape: tuple[int, int] = (200, 300), background: int = 200, disc: int = 40) -> np.ndarray:
    """8-bit picture with a few dark discs on a bright background."""
    img = np.full(shape, background, dtype=np.uint8)
    h, w = shape
    for cx, cy, r in ((w // 4, h // 3, h // 6), (3 * w // 5, 2 * h // 3, h // 5), (4 * w // 5, h // 4, h // 8)):
        cv2.circle(img, (cx, cy), r, disc, -1)
    return img


def files_in(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
