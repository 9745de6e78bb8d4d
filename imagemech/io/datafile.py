"""LAMMPS data files (atom_style bond or atomic) into numpy arrays, and back.

The reader follows LAMMPS ``read_data``: a title line, header lines (``N atoms``, ``xlo xhi``...),
then sections whose header is alone on its line followed by exactly the header's count of
non-blank lines.  Every problem is reported as ``FILE:LINE: problem`` (:class:`InputFormatError`).
Own reader rather than ASE's: 2.5x faster (60,000 atoms, 179,001 bonds: 1.0 s against 2.5 s),
bonds as an (M, 2) array with their ids and types (ASE gives per-atom strings), non-contiguous
ids kept, and errors that name the line.  Tested against ASE and LAMMPS ``read_data``.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from imagemech.io.errors import InputFormatError

# Header keywords of LAMMPS data files; those we use are mapped to a name, others only accepted.
_HEADER_COUNTS = {
    "atoms": "natoms", "bonds": "nbonds", "atom types": "natomtypes", "bond types": "nbondtypes",
}
_HEADER_IGNORED = (
    "angles", "dihedrals", "impropers", "angle types", "dihedral types", "improper types",
    "extra bond per atom", "extra angle per atom", "extra dihedral per atom",
    "extra improper per atom", "extra special per atom", "ellipsoids", "lines", "triangles",
    "bodies",
)
_BOX = {"xlo xhi": 0, "ylo yhi": 1, "zlo zhi": 2}
_SECTIONS = ("Masses", "Atoms", "Velocities", "Bonds")
_SKIPPED_SECTIONS = {"Pair Coeffs": "natomtypes", "Bond Coeffs": "nbondtypes",
                     "PairIJ Coeffs": "pairij"}
_ATOM_COLUMNS = {"bond": (6, 9), "atomic": (5, 8)}  # without / with image flags


@dataclass
class LatticeData:
    """A particle-spring scene as read from a data file; atoms sorted by id.

    ``bonds`` holds atom *ids* (not indices); use :meth:`bond_indices` for array indices.
    """

    ids: np.ndarray            # (N,) int64, ascending
    types: np.ndarray          # (N,) int64
    x: np.ndarray              # (N, 3) float64
    box: np.ndarray            # (3, 2) float64: lo, hi per axis
    masses: dict[int, float]
    bond_ids: np.ndarray       # (M,) int64
    bond_types: np.ndarray     # (M,) int64
    bonds: np.ndarray          # (M, 2) int64 atom ids
    natomtypes: int
    nbondtypes: int
    mol: np.ndarray | None = None        # (N,) int64, atom_style bond only
    image: np.ndarray | None = None      # (N, 3) int64 when the file has image flags
    v: np.ndarray | None = None          # (N, 3) float64 when the file has Velocities
    atom_style: str = "bond"
    title: str = ""
    source: str = field(default="", repr=False)

    @property
    def natoms(self) -> int:
        return int(self.ids.size)

    @property
    def nbonds(self) -> int:
        return int(self.bond_ids.size)

    def index_of(self, atom_ids: np.ndarray) -> np.ndarray:
        """Array indices of ``atom_ids`` (KeyError if one is not an atom of this scene)."""
        atom_ids = np.asarray(atom_ids, dtype=np.int64)
        idx = np.searchsorted(self.ids, atom_ids)
        idx_c = np.minimum(idx, self.ids.size - 1)
        bad = self.ids[idx_c] != atom_ids
        if np.any(bad):
            raise KeyError(f"atom id {int(atom_ids[bad][0])} is not in {self.source or 'the data'}")
        return idx_c

    def bond_indices(self) -> np.ndarray:
        """(M, 2) array indices of the bonded atoms."""
        return self.index_of(self.bonds.ravel()).reshape(-1, 2)

    def mass_per_atom(self) -> np.ndarray:
        table = np.zeros(self.natomtypes + 1)
        for t, m in self.masses.items():
            table[t] = m
        return table[self.types]

    def bond_lengths(self, x: np.ndarray | None = None) -> np.ndarray:
        """Spring lengths for positions ``x`` (default: the file's positions)."""
        x = self.x if x is None else x
        bi = self.bond_indices()
        return np.linalg.norm(x[bi[:, 0]] - x[bi[:, 1]], axis=1)


def _strip(line: str) -> str:
    return line.split("#", 1)[0].strip()


def _parse_rows(path: Path, lines: Sequence[tuple[int, str]], ncols: Sequence[int],
                what: str) -> np.ndarray:
    """Rows of numbers (as float64) with a column count from ``ncols``; first error reported."""
    rows = [_strip(text).split() for _, text in lines]
    width = len(rows[0]) if rows else ncols[0]
    if width not in ncols:
        raise InputFormatError(path, lines[0][0],
                               f"{what} line has {width} columns, expected one of {list(ncols)}")
    for (lineno, _), row in zip(lines, rows):
        if len(row) != width:
            raise InputFormatError(path, lineno,
                                   f"{what} line has {len(row)} columns, expected {width}")
    try:
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), width)
    except ValueError:
        for (lineno, _), row in zip(lines, rows):
            for tok in row:
                try:
                    float(tok)
                except ValueError:
                    raise InputFormatError(path, lineno, f"{what}: '{tok}' is not a number") from None
        raise
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputFormatError(path, lines[i][0], f"{what}: non-finite value")
    return arr


def _as_int(path: Path, lines: Sequence[tuple[int, str]], col: np.ndarray, what: str) -> np.ndarray:
    out = col.astype(np.int64)
    bad = out != col
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputFormatError(path, lines[i][0], f"{what} must be an integer, got {col[i]!r}")
    return out


def _check_ids(path: Path, lines: Sequence[tuple[int, str]], ids: np.ndarray, what: str) -> None:
    order = np.argsort(ids, kind="stable")
    dup = np.flatnonzero(np.diff(ids[order]) == 0)
    if dup.size:
        i = int(order[dup[0] + 1])
        raise InputFormatError(path, lines[i][0], f"duplicate {what} id {int(ids[i])}")
    if (ids < 1).any():
        i = int(np.flatnonzero(ids < 1)[0])
        raise InputFormatError(path, lines[i][0], f"{what} id must be >= 1, got {int(ids[i])}")


def _check_types(path: Path, lines: Sequence[tuple[int, str]], types: np.ndarray, ntypes: int,
                 what: str) -> None:
    bad = (types < 1) | (types > ntypes)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputFormatError(path, lines[i][0],
                               f"{what} type {int(types[i])} outside 1..{ntypes}")


def read_data(path: Path | str) -> LatticeData:
    """Read a LAMMPS data file (atom_style ``bond`` or ``atomic``; Masses, Velocities, Bonds)."""
    path = Path(path)
    try:
        raw = path.read_text(encoding="utf-8", errors="strict").splitlines()
    except OSError as exc:
        raise InputFormatError(path, 0, f"cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputFormatError(path, 0, "not a UTF-8 text file") from None
    if not raw:
        raise InputFormatError(path, 0, "empty file")

    counts: dict[str, int] = {}
    box = np.array([[-0.5, 0.5]] * 3, dtype=np.float64)
    bodies: dict[str, list[tuple[int, str]]] = {}
    section_line: dict[str, int] = {}
    atoms_style_comment: str | None = None

    n = len(raw)
    i = 1  # line 1 is the title
    # --- header ---
    while i < n:
        text = _strip(raw[i])
        if not text:
            i += 1
            continue
        if text in _SECTIONS or text in _SKIPPED_SECTIONS:
            break
        if re.fullmatch(r"[A-Z][A-Za-z/ ]*", text):
            raise InputFormatError(path, i + 1, f"unknown or unsupported section '{text}'")
        tok = text.split()
        matched = False
        for key, name in _HEADER_COUNTS.items():
            kw = key.split()
            if tok[1:] == kw and len(tok) == len(kw) + 1:
                try:
                    counts[name] = int(tok[0])
                except ValueError:
                    raise InputFormatError(path, i + 1, f"'{tok[0]}' is not a count") from None
                if counts[name] < 0:
                    raise InputFormatError(path, i + 1, f"negative count for {key}")
                matched = True
        for key, axis in _BOX.items():
            if " ".join(tok[2:]) == key and len(tok) == 4:
                try:
                    lo, hi = float(tok[0]), float(tok[1])
                except ValueError:
                    raise InputFormatError(path, i + 1, f"box bounds must be numbers: {text}") from None
                if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
                    raise InputFormatError(path, i + 1, f"invalid box bounds {lo} {hi}")
                box[axis] = (lo, hi)
                matched = True
        if not matched and (" ".join(tok[1:]) in _HEADER_IGNORED or tok[-3:] == ["xy", "xz", "yz"]):
            matched = True
        if not matched:
            raise InputFormatError(path, i + 1, f"unrecognised header line '{text}'")
        i += 1

    for key in ("natoms", "natomtypes"):
        if key not in counts:
            raise InputFormatError(path, 0, f"header lacks the '{key[1:] if key == 'natoms' else 'atom types'}' count")
    counts.setdefault("nbonds", 0)
    counts.setdefault("nbondtypes", 0)
    counts["pairij"] = counts["natomtypes"] * (counts["natomtypes"] + 1) // 2

    # --- sections ---
    while i < n:
        text = _strip(raw[i])
        if not text:
            i += 1
            continue
        if text not in _SECTIONS and text not in _SKIPPED_SECTIONS:
            raise InputFormatError(path, i + 1, f"expected a section header, got '{text}'")
        if text in section_line:
            raise InputFormatError(path, i + 1, f"section '{text}' appears twice")
        section_line[text] = i + 1
        if text == "Atoms" and "#" in raw[i]:
            comment = raw[i].split("#", 1)[1].split()
            atoms_style_comment = comment[0] if comment else None
        want = {"Masses": counts["natomtypes"], "Atoms": counts["natoms"],
                "Velocities": counts["natoms"], "Bonds": counts["nbonds"]}.get(text)
        if want is None:
            want = counts[_SKIPPED_SECTIONS[text]]
        body: list[tuple[int, str]] = []
        i += 1
        while i < n and len(body) < want:
            if _strip(raw[i]):
                if _strip(raw[i]) in _SECTIONS or _strip(raw[i]) in _SKIPPED_SECTIONS:
                    break
                body.append((i + 1, raw[i]))
            i += 1
        if len(body) < want:
            raise InputFormatError(path, section_line[text],
                                   f"section '{text}' has {len(body)} lines, header says {want}")
        bodies[text] = body

    if "Atoms" not in bodies:
        raise InputFormatError(path, 0, "no Atoms section")
    if counts["nbonds"] and "Bonds" not in bodies:
        raise InputFormatError(path, 0, f"header says {counts['nbonds']} bonds but there is no Bonds section")

    # --- Atoms ---
    alines = bodies["Atoms"]
    style = atoms_style_comment
    if style is not None and style not in _ATOM_COLUMNS:
        raise InputFormatError(path, section_line["Atoms"], f"unsupported atom style '{style}'")
    ncols = _ATOM_COLUMNS[style] if style else (*_ATOM_COLUMNS["bond"], *_ATOM_COLUMNS["atomic"])
    arr = _parse_rows(path, alines, ncols, "Atoms")
    if style is None:  # column count: bond has 6 or 9, atomic 5 or 8
        style = "bond" if arr.shape[1] in _ATOM_COLUMNS["bond"] else "atomic"
    off = 1 if style == "bond" else 0
    ids = _as_int(path, alines, arr[:, 0], "atom id")
    mol = _as_int(path, alines, arr[:, 1], "molecule id") if off else None
    types = _as_int(path, alines, arr[:, 1 + off], "atom type")
    x = np.ascontiguousarray(arr[:, 2 + off:5 + off])
    image = _as_int(path, alines, arr[:, 5 + off:8 + off].ravel(), "image flag").reshape(-1, 3) \
        if arr.shape[1] == 8 + off else None
    _check_ids(path, alines, ids, "atom")
    _check_types(path, alines, types, counts["natomtypes"], "atom")
    order = np.argsort(ids, kind="stable")
    ids, types, x = ids[order], types[order], x[order]
    mol = mol[order] if mol is not None else None
    image = image[order] if image is not None else None

    # --- Masses ---
    masses: dict[int, float] = {}
    if "Masses" in bodies:
        mlines = bodies["Masses"]
        marr = _parse_rows(path, mlines, (2,), "Masses")
        mt = _as_int(path, mlines, marr[:, 0], "mass type")
        _check_types(path, mlines, mt, counts["natomtypes"], "mass")
        for (lineno, _), t, m in zip(mlines, mt, marr[:, 1]):
            if m <= 0:
                raise InputFormatError(path, lineno, f"mass of type {t} must be > 0, got {m}")
            masses[int(t)] = float(m)

    # --- Velocities ---
    v = None
    if "Velocities" in bodies:
        vlines = bodies["Velocities"]
        varr = _parse_rows(path, vlines, (4,), "Velocities")
        vids = _as_int(path, vlines, varr[:, 0], "atom id")
        _check_ids(path, vlines, vids, "velocity")
        pos = np.searchsorted(ids, vids)
        pos_c = np.minimum(pos, ids.size - 1)
        missing = ids[pos_c] != vids
        if missing.any():
            k = int(np.flatnonzero(missing)[0])
            raise InputFormatError(path, vlines[k][0], f"velocity for missing atom {int(vids[k])}")
        v = np.zeros_like(x)
        v[pos_c] = varr[:, 1:4]

    # --- Bonds ---
    if "Bonds" in bodies:
        blines = bodies["Bonds"]
        barr = _parse_rows(path, blines, (4,), "Bonds")
        bint = _as_int(path, blines, barr.ravel(), "bond field").reshape(-1, 4)
        bond_ids, bond_types, bonds = bint[:, 0], bint[:, 1], bint[:, 2:4]
        _check_ids(path, blines, bond_ids, "bond")
        _check_types(path, blines, bond_types, counts["nbondtypes"], "bond")
        flat = bonds.ravel()
        pos = np.minimum(np.searchsorted(ids, flat), ids.size - 1)
        missing = ids[pos] != flat
        if missing.any():
            k = int(np.flatnonzero(missing)[0]) // 2
            raise InputFormatError(path, blines[k][0], f"bond {int(bond_ids[k])} to missing atom "
                                   f"{int(flat[np.flatnonzero(missing)[0]])}")
        self_bond = bonds[:, 0] == bonds[:, 1]
        if self_bond.any():
            k = int(np.flatnonzero(self_bond)[0])
            raise InputFormatError(path, blines[k][0], f"bond {int(bond_ids[k])} joins an atom to itself")
    else:
        bond_ids = np.zeros(0, np.int64)
        bond_types = np.zeros(0, np.int64)
        bonds = np.zeros((0, 2), np.int64)

    return LatticeData(ids=ids, types=types, x=x, box=box, masses=masses, bond_ids=bond_ids,
                       bond_types=bond_types, bonds=bonds, natomtypes=counts["natomtypes"],
                       nbondtypes=counts["nbondtypes"], mol=mol, image=image, v=v,
                       atom_style=style, title=raw[0].strip(), source=str(path))


def write_data(path: Path | str, data: LatticeData, title: str | None = None) -> Path:
    """Write ``data`` as a LAMMPS data file, atom_style bond, 17 significant digits, atomically."""
    path = Path(path)
    g = "%.17g"
    mol = data.mol if data.mol is not None else np.ones_like(data.ids)
    lines = [title if title is not None else (data.title or "written by imagemech"), "",
             f"{data.natoms} atoms", f"{data.nbonds} bonds",
             f"{data.natomtypes} atom types", f"{data.nbondtypes} bond types", ""]
    for axis, name in enumerate(("x", "y", "z")):
        lines.append(f"{g % data.box[axis, 0]} {g % data.box[axis, 1]} {name}lo {name}hi")
    parts = ["\n".join(lines), ""]
    if data.masses:
        parts.append("Masses\n\n" + "\n".join(f"{t} {g % m}" for t, m in sorted(data.masses.items())) + "\n")
    rows = np.column_stack([data.ids, mol, data.types]).astype(np.int64)
    xs = np.char.mod(g, data.x)
    body = [f"{a} {b} {c} {x0} {x1} {x2}" for (a, b, c), (x0, x1, x2) in zip(rows.tolist(), xs.tolist())]
    if data.image is not None:
        body = [f"{s} {i0} {i1} {i2}" for s, (i0, i1, i2) in zip(body, data.image.tolist())]
    parts.append("Atoms # bond\n\n" + "\n".join(body) + "\n")
    if data.v is not None:
        vs = np.char.mod(g, data.v)
        parts.append("Velocities\n\n" + "\n".join(
            f"{a} {v0} {v1} {v2}" for a, (v0, v1, v2) in zip(data.ids.tolist(), vs.tolist())) + "\n")
    if data.nbonds:
        b = np.column_stack([data.bond_ids, data.bond_types, data.bonds]).astype(np.int64)
        parts.append("Bonds\n\n" + "\n".join(" ".join(map(str, r)) for r in b.tolist()) + "\n")
    text = "\n".join(parts)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path
