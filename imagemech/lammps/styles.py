"""Which LAMMPS bond style (and fix) reproduces each CuLSM spring style; see docs/lammps-matching.md.

CuLSM: F = -K (r - R0), E = K (r - R0)^2 / 2.  LAMMPS ``harmonic``: E = K_l (r - r0)^2, so
K_l = K / 2 (exact in binary floating point).  ``harmonic/shift/cut`` (Umin, r0, rc):
E = Umin/(rc - r0)^2 [(r - r0)^2 - (rc - r0)^2] for r <= rc, 0 beyond, so Umin = K (RC - R0)^2 / 2
gives the same force and CuLSM's ``cut`` energy (offset -Umin against ``leb``).  LAMMPS stores
k = Umin / (r0 - rc)^2; :func:`shift_cut_umin` picks the float64 Umin for which that quotient is
K/2 exactly (when one exists), so each spring's force has the same bits as CuLSM's K (r - R0) / r.

Breakable springs (leb, lecs) have three LAMMPS set-ups (``BreakMethod``):

``shiftcut+break`` (default)
    ``harmonic/shift/cut`` with rc = RC plus ``fix bond/break 1 T RC``.  A spring with r > RC gives
    no force in the very step it first exceeds RC (the shift/cut law), whether or not bond/break
    deletes it in that step, so forces and trajectories follow CuLSM's rule even when one particle
    has several over-stretched springs (bond/break deletes a spring only when it is the longest
    over-stretched spring of its type at both its particles: at most one per particle, type and
    step; the others are deleted in later steps).  Thermo ``pe`` adds back Umin per engaged
    breakable spring and ``broken`` counts the postponed ones, per type, exactly
    (:mod:`imagemech.lammps.input`).
``harmonic+break``
    ``harmonic`` K/2 plus ``fix bond/break 1 T RC``: what a LAMMPS user would write.  Exact until
    a particle has two springs past RC in one step; then the postponed spring still pulls with
    K (r - R0) and the trajectory departs from CuLSM's.
``bpm``
    ``bpm/spring`` (smooth no, normalize no, break yes; k = K, ecrit = RC/R0 - 1, gamma 0): breaks
    every over-stretched spring in the step, but (a) also breaks springs *compressed* beyond
    ecrit, (b) R0 is always the initial length (``leb`` with R0 != initial length cannot be
    expressed), (c) needs ``newton_bond off``, ghost velocities and special_bonds 0 1 1 / 1 1 1,
    (d) cannot share a ``bond_style hybrid`` with harmonic/shift/cut, so no ``cut`` springs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from imagemech.io.datafile import LatticeData
from imagemech.scene import Scene, SceneError, Spring

BreakMethod = Literal["shiftcut+break", "harmonic+break", "bpm"]
BREAK_METHODS: tuple[str, ...] = ("shiftcut+break", "harmonic+break", "bpm")

# Springs of one lecs type whose initial lengths differ by less than this (relative) share one
# LAMMPS bond type with their mean length: lattice generators give lengths equal to ~1e-16, and
# a 1e-12 relative change of R0 moves forces by K R0 1e-12, far below the 1e-9 comparisons.
LENGTH_GROUP_RTOL = 1e-12


@dataclass(frozen=True)
class LammpsBondType:
    """One LAMMPS bond type: which CuLSM type it comes from and its resolved parameters."""

    culsm_type: int
    style: str           # CuLSM style, or "unused" for a type without springs
    k: float
    r0: float
    rc: float
    epsc: float | None = None   # lecs only: bpm/spring takes it directly as ecrit

    @property
    def umin(self) -> float:
        return shift_cut_umin(self.k, self.r0, self.rc)

    def lammps_style(self, method: BreakMethod) -> str:
        if self.style == "unused":  # declared in the data file, no springs: zero stiffness
            return "harmonic" if method == "harmonic+break" else (
                "bpm/spring" if method == "bpm" else "harmonic/shift/cut")
        if self.style == "cut":
            return "harmonic/shift/cut"
        return {"shiftcut+break": "harmonic/shift/cut", "harmonic+break": "harmonic",
                "bpm": "bpm/spring"}[method]

    def coeff_args(self, method: BreakMethod) -> str:
        style = self.lammps_style(method)
        if style == "harmonic/shift/cut":
            return f"{_num(self.umin)} {_num(self.r0)} {_num(self.rc)}"
        if style == "harmonic":
            return f"{_num(0.5 * self.k)} {_num(self.r0)}"
        ecrit = self.epsc if self.epsc is not None else self.rc / self.r0 - 1.0
        return f"{_num(self.k)} {_num(ecrit)} 0.0"

    def uses_bond_break(self, method: BreakMethod) -> bool:
        return self.style in ("leb", "lecs") and method in ("shiftcut+break", "harmonic+break")


@dataclass(frozen=True)
class BondTypeMap:
    """LAMMPS bond type per spring (1-based) and the parameters of each LAMMPS type."""

    per_bond: np.ndarray                   # (M,) LAMMPS bond type of each spring
    types: tuple[LammpsBondType, ...]      # index t-1 describes LAMMPS type t

    @property
    def is_identity(self) -> bool:
        return all(bt.culsm_type == t for t, bt in enumerate(self.types, start=1))


def _num(x: float) -> str:
    return repr(float(x))


def shift_cut_umin(k: float, r0: float, rc: float) -> float:
    """Umin = K (rc - r0)^2 / 2, nudged by ulps so that LAMMPS' k = Umin / (r0 - rc)^2 == K / 2.

    Not every K/2 is reachable (the quotient's steps can be coarser than K/2's ulp); then the
    candidate closest to K/2 is returned: 1 ulp of K at most.
    """
    d2 = (r0 - rc) * (r0 - rc)  # the product LAMMPS forms in BondHarmonicShiftCut::coeff
    target = 0.5 * k
    u = target * d2
    best = u
    for _ in range(8):
        q = u / d2
        if q == target:
            return float(u)
        if abs(q - target) < abs(best / d2 - target):
            best = u
        u = float(np.nextafter(u, np.inf if q < target else -np.inf))
    return float(best)


def _group_lengths(lengths: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Cluster sorted lengths into runs whose spread is below rtol; return labels and means."""
    order = np.argsort(lengths, kind="stable")
    s = lengths[order]
    starts = np.concatenate([[True], np.diff(s) > rtol * s[1:]])
    # split runs whose total spread exceeds rtol (a chain of small gaps)
    label_sorted = np.cumsum(starts) - 1
    first = s[np.flatnonzero(starts)][label_sorted]
    too_wide = s - first > rtol * s
    while too_wide.any():
        starts = starts | (too_wide & ~np.roll(too_wide, 1))
        label_sorted = np.cumsum(starts) - 1
        first = s[np.flatnonzero(starts)][label_sorted]
        too_wide = s - first > rtol * s
    labels = np.empty_like(label_sorted)
    labels[order] = label_sorted
    means = np.bincount(label_sorted, s) / np.bincount(label_sorted)
    return labels, means


def bond_type_map(scene: Scene, data: LatticeData, method: BreakMethod = "shiftcut+break",
                  rtol: float = LENGTH_GROUP_RTOL) -> BondTypeMap:
    """Resolve CuLSM spring types into LAMMPS bond types.

    ``leb``/``cut`` types map one to one.  ``lecs`` has R0 = each spring's initial length but
    LAMMPS coefficients are per type, so a lecs type whose initial lengths differ is split into
    one LAMMPS type per length (within ``rtol``).  With ``method='bpm'`` bpm/spring stores each
    spring's own initial length, so no split is needed, and ``leb`` requires R0 equal to the
    initial lengths.
    """
    if method not in BREAK_METHODS:
        raise SceneError(f"unknown LAMMPS break method {method!r}; choose from {BREAK_METHODS}")
    present = np.unique(data.bond_types)
    missing = [int(t) for t in present if int(t) not in scene.springs]
    if missing:
        raise SceneError(f"{data.source}: bond types {missing} have no spring in the scene")
    lengths = data.bond_lengths()
    per_bond = np.zeros(data.nbonds, dtype=np.int64)
    types: list[LammpsBondType] = []
    for t in range(1, data.nbondtypes + 1):  # LAMMPS needs coefficients for exactly these types
        spring: Spring | None = scene.springs.get(t)
        sel = data.bond_types == t
        if spring is None:  # declared in the data file but unused: keep numbering, zero spring
            types.append(LammpsBondType(t, "unused", 0.0, 1.0, 2.0, 1.0))
            continue
        if method == "bpm" and spring.style == "cut" and sel.any():
            raise SceneError(f"bond type {t} is a cut spring: LAMMPS cannot combine bpm/spring with "
                             "other bond styles (bond_style hybrid: different topology settings); "
                             "use method 'shiftcut+break'")
        if spring.style != "lecs" or method == "bpm" or not sel.any():
            if spring.style == "lecs":
                r0 = float(np.median(lengths[sel])) if sel.any() else 1.0
                rc = r0 * (1.0 + spring.epsc)  # type: ignore[operator]
            else:
                r0, rc = float(spring.r0), float(spring.rc)  # type: ignore[arg-type]
                if method == "bpm" and spring.style == "leb" and sel.any():
                    dev = np.abs(lengths[sel] - r0).max() / r0
                    if dev > rtol:
                        raise SceneError(
                            f"bond type {t}: bpm/spring uses each spring's initial length as R0, but "
                            f"R0={r0} differs from initial lengths by up to {dev:.3g} (relative)")
            per_bond[sel] = len(types) + 1
            types.append(LammpsBondType(t, spring.style, spring.k, r0, rc, spring.epsc))
            continue
        labels, means = _group_lengths(lengths[sel], rtol)
        base = len(types)
        per_bond[sel] = base + 1 + labels
        for r0 in means:
            types.append(LammpsBondType(t, "lecs", spring.k, float(r0),
                                        float(r0) * (1.0 + spring.epsc), spring.epsc))  # type: ignore[operator]
    return BondTypeMap(per_bond, tuple(types))
