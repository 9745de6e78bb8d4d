"""From a phase field to a typed, bonded, notched particle model.

Steps (all vectorised over sites and springs):

1. fit the lattice strictly inside the model box and sample the phase under every site;
2. mark clamp margins on the loading axis;
3. drop void sites; cut every notch (its particles and the springs meeting it);
4. keep springs of the lattice topology whose two ends survive, renumber particles 1..N in
   lattice order, type particles (phase 1..P, clamps P+1, P+2) and springs (phase pair);
5. optionally drop clusters that no clamp holds (floating pieces).

The result carries the bookkeeping the metadata reports: counts, and the site fractions with
their sampling error (spread over lattice placements) and guaranteed error bound.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .clamps import INTERIOR, LOWER, UPPER, ClampParams, clamp_roles
from .errors import ModelError, NotchError, ParameterError
from .lattice import Lattice, LatticeParams, fit_lattice, index_dtype
from .notch import Notch, describe
from .phase_field import PhaseField
from .springs import BondType, SpringTable, bond_types_of

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ModelParams:
    """Everything that turns a phase field into a particle model."""

    lattice: LatticeParams = field(default_factory=LatticeParams)
    clamps: ClampParams = field(default_factory=ClampParams)
    notches: tuple[Notch, ...] = ()
    springs: SpringTable = field(default_factory=SpringTable)
    masses: tuple[float, ...] = ()  # per phase; empty: all 1
    clamp_mass: float = 1.0
    thickness: float = 1.0  # z extent of the 2D slab, centred on z = 0
    drop_floating: bool = False  # remove clusters not connected to a clamp (or, without clamps, the largest)

    def validate(self, n_phases: int) -> None:
        self.lattice.validate()
        self.clamps.validate()
        if self.masses and len(self.masses) != n_phases:
            raise ParameterError(f"masses: {len(self.masses)} given for {n_phases} phase(s)")
        for m in (*self.masses, self.clamp_mass):
            if not (math.isfinite(m) and m > 0):
                raise ParameterError(f"mass {m}: must be > 0")
        if not (math.isfinite(self.thickness) and self.thickness > 0):
            raise ParameterError(f"thickness {self.thickness}: must be > 0")


@dataclass(frozen=True)
class AtomType:
    type: int
    role: str  # "phase", "clamp_left", "clamp_right", "clamp_bottom", "clamp_top"
    phase: int | None
    mass: float


@dataclass(frozen=True)
class NotchStats:
    notch: dict[str, object]
    particles_removed: int
    springs_cut: int  # springs meeting the notch whose ends both lie outside it


@dataclass(frozen=True)
class ModelStats:
    lattice_sites: int
    lattice_springs: int
    void_sites: int
    notches: tuple[NotchStats, ...]
    floating_removed: int
    isolated_particles: int  # particles without any spring
    image_fractions: tuple[float, ...]  # area fraction of labels 0 (void) .. P in the phase field
    site_fractions: tuple[float, ...]  # fraction of lattice sites on labels 0 .. P, before notches
    fraction_error_bound: tuple[float, ...]  # guaranteed bound on |site - image| fraction per label, see docs
    fraction_sampling_error: tuple[float, ...]  # spread (1 sigma) of site fractions over lattice placements
    sampling_shifts: int  # lattice placements behind the sampling error
    particle_fractions: tuple[float, ...]  # fraction of the model's particles in phases 1 .. P


@dataclass(frozen=True)
class ParticleModel:
    positions: np.ndarray  # (N, 2) float64, model units
    phase: np.ndarray  # (N,) uint8, 1..P (also for clamp particles)
    atom_type: np.ndarray  # (N,) int32
    site: np.ndarray  # (N,) lattice site index of each particle
    bonds: np.ndarray  # (M, 2) 0-based particle indices, i < j
    bond_type: np.ndarray  # (M,) int32
    box: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    atom_types: tuple[AtomType, ...]
    bond_types: tuple[BondType, ...]
    n_phases: int
    lattice: Lattice
    stats: ModelStats

    @property
    def n_atoms(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_bonds(self) -> int:
        return int(self.bonds.shape[0])

    def atom_counts(self) -> dict[int, int]:
        counts = np.bincount(self.atom_type, minlength=len(self.atom_types) + 1)
        return {t.type: int(counts[t.type]) for t in self.atom_types}

    def bond_counts(self) -> dict[int, int]:
        counts = np.bincount(self.bond_type, minlength=len(self.bond_types) + 1)
        return {t.type: int(counts[t.type]) for t in self.bond_types}


def fraction_error_bound(field_: PhaseField, lattice: Lattice) -> np.ndarray:
    """Guaranteed bound on |site fraction - image area fraction| for labels 0..P.

    A site stands for its lattice cell (area a, circumradius R = d/2). A point of a cell whose
    label differs from the site's lies within R of the label's boundary (length L_p, in c_p
    connected pieces), so the misattributed area is at most the tube 2 R L_p + c_p pi R^2
    (tube bound for a connected curve). The union of cells and the box differ in a strip of
    width <= d along the box perimeter L_box. With A the box area this gives

        eps_p = (d L_p + c_p pi d^2 / 4 + 2 d L_box) / (A - d L_box).

    The bound is worst case (boundaries parallel to lattice rows come within a small factor); on curved
    microstructures the errors along a boundary cancel and the actual error is far smaller.
    """
    lx, ly = field_.extent[0], field_.extent[1]
    d = lattice.cell_diameter
    l_box = 2.0 * (lx + ly)
    area = lx * ly
    tube = d * field_.boundary_lengths() + field_.boundary_pieces() * (math.pi * d * d / 4.0)
    denom = area - d * l_box
    if denom <= 0:  # lattice cells as large as the model: no useful bound
        return np.ones(field_.n_phases + 1)
    return np.minimum(1.0, (tube + 2.0 * d * l_box) / denom)


SAMPLING_SEED = 0  # fixed: the same model gives the same metadata


def sampling_shift_count(n_sites: int) -> int:
    """Placements for the sampling error: 16, fewer for big lattices (about 1e8 samples in all)."""
    return int(min(16, max(8, 100_000_000 // max(n_sites, 1))))


def sampling_error(field_: PhaseField, lattice: Lattice, shifts: int) -> np.ndarray:
    """Standard deviation of the site fractions of labels 0..P over random placements of the lattice.

    This is the sampling error of the lattice spacing: where the lattice sits relative to the
    picture is arbitrary, so the particle fractions of one model are one draw from this spread
    (whose mean is the image's area fraction). Shifts are uniform over one primitive cell and
    seeded; sites pushed out of the box are not counted.
    """
    rng = np.random.default_rng(SAMPLING_SEED)
    vectors = lattice.primitive_vectors
    groups = lattice.site_groups()
    fractions = np.empty((shifts, field_.n_phases + 1))
    for k in range(shifts):
        shift = (rng.random(vectors.shape[0]) - 0.5) @ vectors
        counts = sum(field_.count_on_grid(tuple(c + d for c, d in zip(axes, shift))) for axes in groups)
        fractions[k] = counts / max(int(np.sum(counts)), 1)
    return fractions.std(axis=0, ddof=1)


def _atom_types(n_phases: int, params: ModelParams) -> tuple[AtomType, ...]:
    masses = params.masses or (1.0,) * n_phases
    types = [AtomType(p, "phase", p, float(masses[p - 1])) for p in range(1, n_phases + 1)]
    if params.clamps.enabled:
        low, high = params.clamps.role_names()
        types.append(AtomType(n_phases + LOWER, low, None, float(params.clamp_mass)))
        types.append(AtomType(n_phases + UPPER, high, None, float(params.clamp_mass)))
    return tuple(types)


def _floating(n: int, bonds: np.ndarray, anchored: np.ndarray) -> np.ndarray:
    """Particles in clusters with no anchored particle (or outside the largest cluster)."""
    graph = coo_matrix((np.ones(bonds.shape[0], dtype=np.int8), (bonds[:, 0], bonds[:, 1])), shape=(n, n)).tocsr()
    _count, comp = connected_components(graph, directed=False)
    if anchored.any():
        good = np.zeros(_count, dtype=bool)
        good[np.unique(comp[anchored])] = True
    else:
        good = np.bincount(comp, minlength=_count) == np.bincount(comp).max()
        good &= np.cumsum(good) == 1  # the first largest only
    return ~good[comp]


def _renumber_kept(pairs: np.ndarray, keep_rows: np.ndarray, new_index: np.ndarray, chunk: int = 1 << 22) -> np.ndarray:
    """``new_index[pairs[keep_rows]]`` without pair-sized temporaries (pairs is overwritten).

    Renumbering in place chunk by chunk, then selecting rows through a one-word-per-row view,
    keeps the peak at the result's size: at 30 million springs the plain expression needs three
    more arrays of 240 MB each.
    """
    for start in range(0, pairs.shape[0], chunk):
        block = pairs[start : start + chunk]
        block[...] = new_index[block]
    rows = np.ascontiguousarray(pairs).view(np.dtype((np.void, 2 * pairs.itemsize))).ravel()
    return rows[keep_rows].view(pairs.dtype).reshape(-1, 2)


def build_model(field_: PhaseField, params: ModelParams) -> ParticleModel:
    """Build the particle model of a phase field (see the module docstring)."""
    n_phases = field_.n_phases
    params.validate(n_phases)
    lattice = fit_lattice(params.lattice, field_.extent)
    bond_types = params.springs.resolve(n_phases, lattice.shell_distances)
    regions = [notch.region(field_.extent) for notch in params.notches]
    atom_types = _atom_types(n_phases, params)

    pos = lattice.positions()
    n_sites = pos.shape[0]
    label = field_.sample(pos)
    site_counts = np.bincount(label, minlength=n_phases + 1)
    shifts = sampling_shift_count(n_sites)
    spread = sampling_error(field_, lattice, shifts)
    roles = clamp_roles(pos, lattice.spacing, params.clamps)
    keep = label > 0
    topo = lattice.topology()
    pairs, shell = topo.pairs, topo.shell
    n_lattice_springs = pairs.shape[0]
    reach = max(lattice.shell_distances)

    cut = np.zeros(pairs.shape[0], dtype=bool)
    notch_stats = []
    for number, (notch, region) in enumerate(zip(params.notches, regions), start=1):
        inside = region.contains(pos)
        removed = int(np.count_nonzero(inside & keep))
        near = region.near(pos, reach)
        candidates = np.flatnonzero(near[pairs[:, 0]] | near[pairs[:, 1]])
        a, b = pairs[candidates, 0], pairs[candidates, 1]
        meets = region.meets(pos[a], pos[b])
        outside_both = keep[a] & keep[b] & ~inside[a] & ~inside[b]
        newly_cut = candidates[meets & outside_both & ~cut[candidates]]
        cut[newly_cut] = True
        if removed == 0 and newly_cut.size == 0:
            raise NotchError(f"notch {number} ({notch.kind}) removes no particle and cuts no spring")
        keep &= ~inside
        notch_stats.append(NotchStats(describe(notch), removed, int(newly_cut.size)))

    if not keep.any():
        raise ModelError("no particles left in the model (all void or notched)")
    bond_keep = keep[pairs[:, 0]] & keep[pairs[:, 1]] & ~cut
    new_index = (np.cumsum(keep, dtype=np.int64) - 1).astype(pairs.dtype)
    bonds = _renumber_kept(pairs, bond_keep, new_index)
    bond_shell = shell[bond_keep]
    del pairs, shell, bond_keep, cut
    site = np.flatnonzero(keep).astype(index_dtype(n_sites))
    phase = label[keep]
    role = roles[keep]
    xy = pos[keep]
    del pos, label, roles

    floating_removed = 0
    if params.drop_floating:
        drop = _floating(site.size, bonds, role != INTERIOR)
        floating_removed = int(drop.sum())
        if floating_removed:
            if floating_removed == site.size:
                raise ModelError("no particles left after removing floating clusters")
            keep2 = ~drop
            renum = (np.cumsum(keep2, dtype=np.int64) - 1).astype(bonds.dtype)
            bkeep = keep2[bonds[:, 0]] & keep2[bonds[:, 1]]
            bonds, bond_shell = renum[bonds[bkeep]], bond_shell[bkeep]
            site, phase, role, xy = site[keep2], phase[keep2], role[keep2], xy[keep2]

    if params.clamps.enabled:
        names = params.clamps.role_names()
        for value, name in ((LOWER, names[0]), (UPPER, names[1])):
            if not np.any(role == value):
                raise ModelError(f"{name.replace('_', ' ')} has no particles (its margin is void or notched)")

    atom_type = np.where(role == INTERIOR, phase.astype(np.int32), np.int32(n_phases) + role.astype(np.int32))
    bond_type = bond_types_of(phase[bonds[:, 0]], phase[bonds[:, 1]], bond_shell, n_phases)
    bonded = np.zeros(site.size, dtype=bool)  # a mask, not bincount: no 8-byte copy of every spring end
    bonded[bonds[:, 0]] = True
    bonded[bonds[:, 1]] = True
    isolated = int(site.size - np.count_nonzero(bonded))
    if isolated:
        log.warning("%d particle(s) have no spring", isolated)

    particle_counts = np.bincount(phase, minlength=n_phases + 1)[1:]
    stats = ModelStats(
        lattice_sites=n_sites,
        lattice_springs=n_lattice_springs,
        void_sites=int(site_counts[0]),
        notches=tuple(notch_stats),
        floating_removed=floating_removed,
        isolated_particles=isolated,
        image_fractions=tuple(float(f) for f in field_.area_fractions()),
        site_fractions=tuple(float(c) / n_sites for c in site_counts),
        fraction_error_bound=tuple(float(e) for e in fraction_error_bound(field_, lattice)),
        fraction_sampling_error=tuple(float(e) for e in spread),
        sampling_shifts=shifts,
        particle_fractions=tuple(float(c) / site.size for c in particle_counts),
    )
    lx, ly = field_.extent[0], field_.extent[1]
    half = params.thickness / 2.0
    return ParticleModel(
        positions=xy,
        phase=phase,
        atom_type=atom_type,
        site=site,
        bonds=bonds,
        bond_type=bond_type,
        box=((0.0, float(lx)), (0.0, float(ly)), (-half, half)),
        atom_types=atom_types,
        bond_types=bond_types,
        n_phases=n_phases,
        lattice=lattice,
        stats=stats,
    )
