"""Quasi-static loading in LAMMPS: the twin of CuLSM's ``quasistatic`` command.

CuLSM (``min_modify [break one|all] [dt DT] [dmax D]``, ``quasistatic DLOAD NINC FTOL MAXITER
[ETOL]``): each of NINC increments moves every prescribed clamp component by DLOAD times its
velocity, relaxes the free particles with FIRE, then breaks the intact irreversible springs
longer than RC (policy ``all``: every one at once; ``one``: the one with the largest r^2 / RC^2,
ties to the lowest index in the data file's bond order) and relaxes again, until no spring at
that load is beyond RC.  This module runs the same protocol in one LAMMPS process through the
``lammps`` Python module (see docs/lammps-matching.md, "Quasi-static twin"):

* springs during relaxation: ``leb``/``lecs`` as ``bond_style harmonic`` with K/2 (linear at any
  length: whether a spring breaks is decided on the relaxed state), ``cut`` as
  ``harmonic/shift/cut`` (reversible), the types of :func:`imagemech.lammps.styles.bond_type_map`;
* a clamp type is a group; its prescribed components move by ``displace_atoms ... units box``
  (x += DLOAD V, CuLSM's arithmetic) and are held by ``fix setforce 0.0`` (free components NULL);
  the fix's global vector, the force on the group before it is zeroed, is the reaction;
* ``minimize ETOL FTOL MAXITER MAXEVAL`` with ``min_style fire`` (LAMMPS' FIRE parameters, which
  CuLSM copies) or ``cg``, ``min_modify norm max`` (FTOL bounds the largest per-particle force),
  and CuLSM's FIRE time step and move limit (its defaults when the scene leaves them unset);
* springs beyond RC are found in numpy from the relaxed positions (r^2 > RC^2, as CuLSM compares)
  and removed with ``delete_bonds GROUP multi remove`` on a group of their atoms; the groups are
  chosen so that no other bond has both atoms in them.

Outputs: a thermo table with CuLSM's columns (``step`` = increment, ``time`` = step x DLOAD, then
``iterations, breaks, fmax, converged`` summed since the previous row), the broken springs in the
order they broke, dumps and the final data file as the scene asks, and ``in.quasistatic``: every
command sent to LAMMPS, so that ``lmp -in in.quasistatic`` repeats the run.
"""

from __future__ import annotations

import contextlib
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from imagemech.io.datafile import LatticeData, read_data
from imagemech.io.thermo import write_thermo_csv
from imagemech.lammps.input import lammps_dump_pattern, reference_length, thermo_columns
from imagemech.lammps.runner import LammpsError, _version_from_log
from imagemech.lammps.styles import BondTypeMap, bond_type_map
from imagemech.scene import STRESS_COLUMNS, QuasiStatic, Scene, SceneError

Minimizer = Literal["fire", "cg"]
MINIMIZERS: tuple[str, ...] = ("fire", "cg")
QUASISTATIC_COLUMNS = ("iterations", "breaks", "fmax", "converged")
BROKEN_COLUMNS = ("step", "relaxation", "bond", "bond_id", "atom1", "atom2", "type", "r", "rc")
# CuLSM's default move limit per FIRE iteration: this fraction of the shortest rest length.
DMAX_OF_REST_LENGTH = 0.01
# LAMMPS min_style fire as CuLSM runs it (LAMMPS' defaults, spelled out so that a change of
# LAMMPS' defaults cannot change the twin).
FIRE_TMAX = 10.0  # LAMMPS' and CuLSM's tmax: FIRE's largest step is tmax times its initial one
FIRE_SETTINGS = (f"integrator eulerimplicit tmax {FIRE_TMAX!r} tmin 0.02 delaystep 20 dtgrow 1.1 dtshrink 0.5 "
                 "alpha0 0.25 alphashrink 0.99 vdfmax 2000 halfstepback yes initialdelay yes")
# LAMMPS' stopping criteria that mean "at equilibrium" (CuLSM: FTOL or ETOL).
CONVERGED_STOPS = frozenset({"force tolerance", "energy tolerance", "forces are zero"})
_STOP = re.compile(r"Stopping criterion = (.+)")
_STRESS_INDEX = {c: i + 1 for i, c in enumerate(STRESS_COLUMNS)}
_BREAK_GROUP = "qs_break"


# --- springs in numpy ------------------------------------------------------------------------

@dataclass(frozen=True)
class SpringTable:
    """The springs of a data file with CuLSM's parameters, in the data file's bond order."""

    index: np.ndarray       # (M, 2) array indices of the two particles (first, second in the file)
    atom_ids: np.ndarray    # (M, 2) their atom ids
    bond_ids: np.ndarray    # (M,) bond ids
    types: np.ndarray       # (M,) CuLSM spring types
    k: np.ndarray           # (M,) stiffness K (F = K (r - R0))
    r0: np.ndarray          # (M,) rest length (lecs: the initial length)
    rc: np.ndarray          # (M,) breaking / disengaging length RC
    rc2: np.ndarray         # (M,) RC * RC, the number r^2 is compared with
    breakable: np.ndarray   # (M,) True for leb / lecs (irreversible), False for cut

    @property
    def count(self) -> int:
        return int(self.k.size)


def _pair_r2(x: np.ndarray, index: np.ndarray, dimension: int) -> np.ndarray:
    i, j = index[:, 0], index[:, 1]
    r2 = np.zeros(index.shape[0])
    for c in range(dimension):
        d = x[j, c] - x[i, c]
        r2 = r2 + d * d
    return r2


def squared_lengths(x: np.ndarray, springs: SpringTable, dimension: int = 2) -> np.ndarray:
    """r^2 of every spring at positions ``x`` (N, 3): d = x_second - x_first, sum of d_c d_c in
    component order, CuLSM's rounding."""
    return _pair_r2(x, springs.index, dimension)


def spring_table(scene: Scene, data: LatticeData) -> SpringTable:
    """K, R0 and RC of every spring (lecs: R0 = initial length, RC = R0 (1 + EPSC), as CuLSM)."""
    missing = sorted({int(t) for t in np.unique(data.bond_types)} - set(scene.springs))
    if missing:
        raise SceneError(f"{data.source}: bond types {missing} have no spring in the scene")
    index = data.bond_indices()
    m = data.nbonds
    k, r0, rc = np.empty(m), np.empty(m), np.empty(m)
    breakable = np.zeros(m, dtype=bool)
    initial = np.sqrt(_pair_r2(data.x, index, scene.dimension))
    for t, spring in scene.springs.items():
        sel = data.bond_types == t
        k[sel] = spring.k
        breakable[sel] = spring.style != "cut"
        if spring.style == "lecs":
            if np.any(initial[sel] <= 0):
                raise SceneError(f"{data.source}: a lecs spring of type {t} has zero initial length")
            r0[sel] = initial[sel]
            rc[sel] = initial[sel] * (1.0 + spring.epsc)  # type: ignore[operator]
        else:
            r0[sel], rc[sel] = spring.r0, spring.rc
    return SpringTable(index, data.bonds.copy(), data.bond_ids.copy(), data.bond_types.copy(), k, r0, rc,
                       rc * rc, breakable)


@dataclass(frozen=True)
class SpringState:
    """Forces and energy of the springs under the equilibrium law, computed in numpy."""

    forces: np.ndarray     # (N, 3) sum of the spring forces on each particle
    energy: float          # CuLSM's pe: 0.5 K dr^2, cut springs minus 0.5 K (RC - R0)^2
    engaged: np.ndarray    # (M,) springs that carry force


def spring_state(x: np.ndarray, springs: SpringTable, intact: np.ndarray, dimension: int = 2) -> SpringState:
    """The springs at positions ``x``: an intact breakable spring is linear at any length, a cut
    spring carries force while r^2 <= RC^2 (CuLSM's law at rest; an oracle for the LAMMPS run)."""
    r2 = squared_lengths(x, springs, dimension)
    engaged = np.where(springs.breakable, intact, r2 <= springs.rc2)
    r = np.sqrt(r2)
    dr = r - springs.r0
    factor = np.where(engaged, springs.k * dr / np.where(r > 0, r, 1.0), 0.0)
    energy = 0.5 * springs.k * dr * dr
    energy = energy - np.where(springs.breakable, 0.0, 0.5 * springs.k * (springs.rc - springs.r0) ** 2)
    i, j = springs.index[:, 0], springs.index[:, 1]
    d = x[j] - x[i]
    pull = factor[:, None] * d
    forces = np.zeros_like(x)
    np.add.at(forces, i, pull)
    np.add.at(forces, j, -pull)
    return SpringState(forces, float(np.sum(np.where(engaged, energy, 0.0))), engaged)


def to_break(r2: np.ndarray, springs: SpringTable, intact: np.ndarray, policy: str) -> np.ndarray:
    """Indices of the springs that break now: intact irreversible ones with r^2 > RC^2; policy
    ``one``: only the largest r^2 / RC^2 (the first of equals in bond order)."""
    over = springs.breakable & intact & (r2 > springs.rc2)
    if not over.any():
        return np.empty(0, dtype=np.int64)
    if policy == "all":
        return np.flatnonzero(over)
    ratio = np.where(over, r2 / springs.rc2, -np.inf)
    return np.array([int(np.argmax(ratio))], dtype=np.int64)  # argmax: the first of equals


# --- FIRE parameters -------------------------------------------------------------------------

def type_masses(scene: Scene, data: LatticeData) -> dict[int, float]:
    masses = {**data.masses, **scene.masses}
    missing = sorted(set(range(1, data.natomtypes + 1)) - set(masses))
    if missing:
        raise SceneError(f"{data.source}: atom types {missing} have no mass (data file Masses or scene masses)")
    return masses


def fully_prescribed_types(scene: Scene) -> set[int]:
    return {c.type for c in scene.clamps if all(v is not None for v in c.velocity[: scene.dimension])}


def default_fire_dt(scene: Scene, data: LatticeData, springs: SpringTable) -> float:
    """CuLSM's FIRE time step without ``min_modify dt``: the Gershgorin bound of the velocity
    Verlet limit, 2 / sqrt(max over not fully prescribed particles of sum_s K (1/m_i + 1/sqrt(m_i m_j))),
    over tmax, so that FIRE's largest step is the bound."""
    masses = type_masses(scene, data)
    m = np.array([masses[int(t)] for t in data.types])
    i, j = springs.index[:, 0], springs.index[:, 1]
    cross = springs.k / np.sqrt(m[i] * m[j])
    row = np.zeros(data.natoms)
    np.add.at(row, i, springs.k / m[i] + cross)
    np.add.at(row, j, springs.k / m[j] + cross)
    free = ~np.isin(data.types, list(fully_prescribed_types(scene)))
    bound = float(row[free].max()) if free.any() else 0.0
    return 2.0 / math.sqrt(bound) / FIRE_TMAX if bound > 0 else 1.0


def default_dmax(springs: SpringTable) -> float:
    """CuLSM's FIRE move limit without ``min_modify dmax``: 1% of the shortest rest length."""
    return DMAX_OF_REST_LENGTH * float(springs.r0.min()) if springs.count else 0.1


def fire_parameters(scene: Scene, data: LatticeData, springs: SpringTable) -> tuple[float, float]:
    """(initial time step, move limit) of the scene's FIRE: the scene's, else CuLSM's defaults."""
    qs = _quasistatic(scene)
    dt = qs.fire_dt if qs.fire_dt is not None else default_fire_dt(scene, data, springs)
    dmax = qs.dmax if qs.dmax is not None else default_dmax(springs)
    return dt, dmax


def _quasistatic(scene: Scene) -> QuasiStatic:
    if scene.quasistatic is None:
        raise SceneError("the scene has no quasistatic loading (Scene.quasistatic is None)")
    return scene.quasistatic


# --- the LAMMPS input --------------------------------------------------------------------------

def _num(x: float) -> str:
    return repr(float(x))


def _bond_lines(tmap: BondTypeMap) -> list[str]:
    method = "harmonic+break"  # harmonic K/2 for leb/lecs, harmonic/shift/cut for cut
    styles = sorted({bt.lammps_style(method) for bt in tmap.types})
    if len(styles) == 1:
        return [f"bond_style {styles[0]}"] + [f"bond_coeff {t} {bt.coeff_args(method)}"
                                               for t, bt in enumerate(tmap.types, start=1)]
    return ["bond_style hybrid " + " ".join(styles)] + [
        f"bond_coeff {t} {bt.lammps_style(method)} {bt.coeff_args(method)}" for t, bt in enumerate(tmap.types, start=1)]


def minimizer_lines(minimizer: Minimizer, dt: float, dmax: float) -> list[str]:
    if minimizer == "fire":
        return ["min_style fire", f"min_modify {FIRE_SETTINGS} dmax {_num(dmax)} norm max", f"timestep {_num(dt)}"]
    if minimizer == "cg":
        return ["min_style cg", f"min_modify dmax {_num(dmax)} line quadratic norm max"]
    raise SceneError(f"unknown minimizer {minimizer!r}; choose from {MINIMIZERS}")


def setup_lines(scene: Scene, data: LatticeData, tmap: BondTypeMap, data_path: Path,
                minimizer: Minimizer, dt: float, dmax: float) -> list[str]:
    """The LAMMPS commands before the first increment."""
    r0 = reference_length(data)
    lines = ["units lj", "dimension 2", "boundary s s p", "atom_style bond",
             "atom_modify map array sort 0 0.0",  # one summation order throughout
             f"read_data {data_path.resolve()}"]
    lines += [f"mass {t} {_num(m)}" for t, m in sorted(scene.masses.items())]
    lines += _bond_lines(tmap)
    lines += [f"neighbor {_num(0.3 * r0)} bin", "neigh_modify every 1 delay 0 check yes",
              f"comm_modify cutoff {_num(4.0 * r0)}"]
    for c in sorted(scene.clamps, key=lambda c: c.type):
        held = " ".join("NULL" if v is None else "0.0" for v in c.velocity[:2])
        lines += [f"group clamp_{c.type} type {c.type}", f"fix hold_{c.type} clamp_{c.type} setforce {held} NULL"]
    folders = sorted({str(Path(d.pattern).parent) for d in scene.dumps} - {"."})
    if folders:
        lines.append("shell mkdir " + " ".join(folders))  # so that a replay of the commands finds them
    if any(d.wants_stress for d in scene.dumps):
        lines.append("compute stress all stress/atom NULL")
    lines += ["thermo_style custom step pe", "thermo_modify norm no format float %.17g", "thermo 0"]
    lines += minimizer_lines(minimizer, dt, dmax)
    return lines


def check_scene(scene: Scene, data: LatticeData) -> QuasiStatic:
    qs = _quasistatic(scene)
    if scene.dimension != 2:
        raise SceneError("the LAMMPS quasi-static twin is written for dimension 2 only")
    present = set(np.unique(data.types).tolist())
    for c in scene.clamps:
        if c.type not in present:
            raise SceneError(f"{data.source}: clamp type {c.type} has no particles")
    pairs = np.sort(data.bonds, axis=1)
    if data.nbonds and np.unique(pairs, axis=0).shape[0] < data.nbonds:
        raise SceneError(f"{data.source}: two springs join the same pair of atoms; the LAMMPS twin removes "
                         "bonds by atom pair and cannot tell them apart")
    return qs


# --- removal of bonds ---------------------------------------------------------------------------

def deletion_batches(chosen: Sequence[int], springs: SpringTable, exists: np.ndarray) -> list[list[int]]:
    """Split the springs to delete into groups whose atoms share no other existing spring.

    ``delete_bonds GROUP multi remove`` removes every bond with both atoms in GROUP, so the group
    made of the atoms of some springs may only hold those springs.  Greedy, in the given order."""
    if len(chosen) == 1:
        return [[int(chosen[0])]]  # one pair of atoms holds one spring (check_scene)
    ends = springs.index[np.asarray(chosen, dtype=np.int64)]
    touched = np.zeros(int(springs.index.max()) + 1, dtype=bool)
    touched[ends.ravel()] = True
    partners: dict[int, dict[int, int]] = {}
    for s in np.flatnonzero(exists & touched[springs.index[:, 0]] & touched[springs.index[:, 1]]):
        a, b = (int(v) for v in springs.index[s])
        partners.setdefault(a, {})[b] = int(s)
        partners.setdefault(b, {})[a] = int(s)
    batches: list[tuple[list[int], set[int]]] = []
    for s in (int(v) for v in chosen):
        pair = {int(v) for v in springs.index[s]}
        for batch, atoms in batches:
            if _fits(pair, atoms | pair, set(batch) | {s}, partners):
                batch.append(s)
                atoms |= pair
                break
        else:
            batches.append(([s], set(pair)))
    return [batch for batch, _ in batches]


def _fits(pair: set[int], atoms: set[int], wanted: set[int], partners: dict[int, dict[int, int]]) -> bool:
    """No spring between an atom of ``pair`` and an atom of ``atoms`` is outside ``wanted``."""
    return all(other in wanted for a in pair for b, other in partners.get(a, {}).items() if b in atoms)


# --- the run ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Relaxation:
    """One minimisation: at which increment and which round of it (1: after the displacement,
    k > 1: after the (k-1)-th breaking), how long, why it stopped, the largest force left."""

    step: int
    round: int
    iterations: int
    stop: str
    fmax: float

    @property
    def converged(self) -> bool:
        return self.stop in CONVERGED_STOPS


@dataclass
class _Tally:
    """What a thermo row adds, since the previous row."""

    iterations: int = 0
    breaks: int = 0
    fmax: float = 0.0
    converged: bool = True

    def add(self, r: Relaxation) -> None:
        self.iterations += r.iterations
        self.fmax = r.fmax
        self.converged = self.converged and r.converged


@dataclass(frozen=True)
class QuasiStaticResult:
    thermo: pd.DataFrame          # CuLSM's quasistatic thermo columns, one row per thermo step
    broken: pd.DataFrame          # BROKEN_COLUMNS, one row per broken spring in breaking order
    x: np.ndarray                 # (N, 3) final positions, data-file (id) order
    intact: np.ndarray            # (M,) springs not broken at the end, data-file bond order
    springs: SpringTable
    workdir: Path
    thermo_csv: Path
    broken_csv: Path
    input_path: Path              # every command sent to LAMMPS
    log_path: Path
    version: str
    wall_s: float
    halted: bool
    relaxations: tuple[Relaxation, ...] = field(repr=False, default=())


class _Lammps:
    """One LAMMPS instance; every command is kept so the run can be replayed."""

    def __init__(self, log_path: Path) -> None:
        from imagemech.lammps import load_lammps

        self.log_path = log_path
        self.commands: list[str] = []
        self._log_offset = 0
        self.lmp = load_lammps().lammps(cmdargs=["-log", str(log_path), "-screen", "none", "-nocite"])

    def __call__(self, *lines: str) -> None:
        for line in lines:
            self.commands.append(line)
            try:
                self.lmp.command(line)
            except Exception as exc:  # the lammps module raises a bare Exception subclass
                msg = " | ".join(str(exc).split("\n")).strip()
                raise LammpsError(f"{self.log_path}: `{line}`: {msg}") from exc

    def close(self) -> None:
        self.lmp.close()

    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    def last_stop(self) -> str:
        """The stopping criterion of the last minimisation, from the log."""
        self.lmp.flush_buffers()
        with self.log_path.open(encoding="utf-8", errors="replace") as fh:
            fh.seek(self._log_offset)
            text = fh.read()
            self._log_offset = fh.tell()
        found = _STOP.findall(text)
        if not found:
            raise LammpsError(f"{self.log_path}: no 'Stopping criterion' line after a minimization")
        return found[-1].strip()

    def atoms(self, what: str, order: np.ndarray) -> np.ndarray:
        """A per-atom array (x, v, f) in the order ``order`` of LAMMPS' local atoms (one rank)."""
        nlocal = int(self.lmp.extract_global("nlocal"))
        return np.array(self.lmp.numpy.extract_atom(what)[:nlocal])[order]

    def order_of(self, ids: np.ndarray, source: str) -> np.ndarray:
        """The permutation of LAMMPS' local atoms into ascending ``ids`` (the data file's)."""
        nlocal = int(self.lmp.extract_global("nlocal"))
        local = np.array(self.lmp.numpy.extract_atom("id")[:nlocal])
        order = np.argsort(local, kind="stable")
        if not np.array_equal(local[order], ids):
            raise LammpsError(f"{self.log_path}: LAMMPS holds other atom ids than {source}")
        return order

    def reaction(self, clamp_type: int) -> tuple[float, float]:
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

        return tuple(float(self.lmp.extract_fix(f"hold_{clamp_type}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k))
                     for k in range(2))  # type: ignore[return-value]

    def pe(self) -> float:
        return float(self.lmp.get_thermo("pe"))

    def nbonds(self) -> int:
        return int(self.lmp.extract_global("nbonds"))


class QuasiStaticRun:
    """The increments of one quasi-static scene in one LAMMPS instance (see the module text)."""

    def __init__(self, scene: Scene, data: LatticeData, workdir: Path, minimizer: Minimizer) -> None:
        self.scene, self.data, self.workdir, self.minimizer = scene, data, workdir, minimizer
        self.qs = check_scene(scene, data)
        self.springs = spring_table(scene, data)
        self.tmap = bond_type_map(scene, data, "harmonic+break")
        self.dt, self.dmax = fire_parameters(scene, data, self.springs)
        self.intact = np.ones(self.springs.count, dtype=bool)
        self.clamps = sorted(scene.clamps, key=lambda c: c.type)
        self.anchor = {c.type: int(np.flatnonzero(data.types == c.type)[0]) for c in self.clamps}
        self.masses = type_masses(scene, data)
        self.rows: list[dict[str, Any]] = []
        self.broken: list[dict[str, Any]] = []
        self.relaxations: list[Relaxation] = []
        self.tally = _Tally()
        self.peak = 0.0
        self.halted = False
        self.lmp = _Lammps(workdir / "log.lammps")
        self.order = np.arange(data.natoms)  # LAMMPS' local atoms -> data order, set by start()
        # CuLSM's secant predictor: the positions before the last increment (None: none yet).
        self.x_prev: np.ndarray | None = None
        prescribed = {c.type: [v is not None for v in c.velocity[:2]] for c in self.clamps}
        self.free = np.array([[not p for p in prescribed.get(int(t), [False, False])] for t in data.types])

    def positions(self) -> np.ndarray:
        return self.lmp.atoms("x", self.order)

    def start(self, data_path: Path) -> None:
        """Set-up, and row 0 (and dumps of step 0) of the state as read, before any relaxation."""
        self.lmp(*setup_lines(self.scene, self.data, self.tmap, data_path, self.minimizer, self.dt, self.dmax))
        self.order = self.lmp.order_of(self.data.ids, self.data.source)
        self.lmp("run 0 post no")  # forces, energy and reactions of the initial state
        v = self.lmp.atoms("v", self.order)
        m = np.array([self.masses[int(t)] for t in self.data.types])
        self.record(0, ke=float(0.5 * np.sum(m[:, None] * v[:, :2] ** 2)))
        self.dump(0)

    # -- one increment --
    def predict(self) -> None:
        """CuLSM's predictor (culsm_src/README.md): every free component first repeats its move over
        the previous increment, x + (x - x_prev), with CuLSM's rounding; x_prev takes x."""
        x = self.positions()
        if self.x_prev is not None:
            moved = x[:, :2].copy()
            moved[self.free] = x[:, :2][self.free] + (x[:, :2][self.free] - self.x_prev[:, :2][self.free])
            nlocal = int(self.lmp.lmp.extract_global("nlocal"))
            local = self.lmp.lmp.numpy.extract_atom("x")[:nlocal]
            local[self.order, :2] = moved  # a view into LAMMPS' own positions
            # The same moves as commands in the replay file (in.quasistatic), exact in repr.
            for k in np.flatnonzero(self.free.any(axis=1)):
                self.lmp.commands.append(f"set atom {int(self.data.ids[k])} x {_num(moved[k, 0])} y {_num(moved[k, 1])}")
        self.x_prev = x

    def forget(self) -> None:
        """After an increment that broke springs the next one starts without extrapolation."""
        self.x_prev = self.positions()

    def displace(self) -> None:
        for c in self.clamps:
            d = [0.0 if v is None else self.qs.dload * v for v in c.velocity[:2]]
            if any(d):
                self.lmp(f"displace_atoms clamp_{c.type} move {_num(d[0])} {_num(d[1])} 0.0 units box")

    def relax(self, step: int, round_: int) -> Relaxation:
        qs = self.qs
        maxeval = min(10 * qs.maxiter + 10, 2**31 - 1)
        before = self.lmp.step()
        self.lmp(f"minimize {_num(qs.etol)} {_num(qs.ftol)} {qs.maxiter} {maxeval}")
        f = self.lmp.atoms("f", self.order)  # after fix setforce: the prescribed components are 0
        fmax = float(np.sqrt(np.max(np.sum(f * f, axis=1))))
        r = Relaxation(step, round_, self.lmp.step() - before, self.lmp.last_stop(), fmax)
        self.relaxations.append(r)
        self.tally.add(r)
        return r

    def break_springs(self, step: int, round_: int) -> int:
        """Breaks by the policy the springs beyond RC after relaxation ``round_``; how many."""
        x = self.positions()
        r2 = squared_lengths(x, self.springs)
        chosen = to_break(r2, self.springs, self.intact, self.qs.policy)
        if chosen.size == 0:
            return 0
        for batch in deletion_batches(chosen.tolist(), self.springs, self.intact):
            ids = sorted({int(a) for s in batch for a in self.springs.atom_ids[s]})
            self.lmp(f"group {_BREAK_GROUP} id " + " ".join(map(str, ids)),
                     f"delete_bonds {_BREAK_GROUP} multi remove", f"group {_BREAK_GROUP} clear")
        self.intact[chosen] = False
        if self.lmp.nbonds() != int(self.intact.sum()):
            raise LammpsError(f"{self.lmp.log_path}: LAMMPS holds {self.lmp.nbonds()} bonds after deleting, "
                              f"expected {int(self.intact.sum())}")
        sp = self.springs
        for s in chosen.tolist():
            self.broken.append({"step": step, "relaxation": round_, "bond": s, "bond_id": int(sp.bond_ids[s]),
                                "atom1": int(sp.atom_ids[s, 0]), "atom2": int(sp.atom_ids[s, 1]),
                                "type": int(sp.types[s]), "r": float(np.sqrt(r2[s])), "rc": float(sp.rc[s])})
        self.tally.breaks += int(chosen.size)
        return int(chosen.size)

    def increment(self, step: int) -> None:
        self.predict()
        self.displace()
        round_ = 1
        self.relax(step, round_)
        while self.break_springs(step, round_):
            round_ += 1
            self.relax(step, round_)
        if round_ > 1:
            self.forget()

    # -- outputs --
    def record(self, step: int, ke: float = 0.0) -> None:
        """The thermo row of ``step`` (CuLSM's columns; ke is 0 once relaxed: the state is static)."""
        x = self.positions()
        r2 = squared_lengths(x, self.springs)
        engaged = np.where(self.springs.breakable, self.intact, r2 <= self.springs.rc2)
        pe = self.lmp.pe()
        row: dict[str, Any] = {"step": step, "time": step * self.qs.dload, "pe": pe, "ke": ke, "etotal": pe + ke,
                               "intact": int(engaged.sum()), "broken": int((~engaged).sum())}
        for c in self.clamps:
            a = self.anchor[c.type]
            for k, axis in enumerate("xy"):
                if c.velocity[k] is not None:
                    row[f"d{axis}_{c.type}"] = float(x[a, k] - self.data.x[a, k])
            fx, fy = self.lmp.reaction(c.type)
            row[f"fx_{c.type}"], row[f"fy_{c.type}"] = fx, fy
        t = self.tally
        row.update(iterations=t.iterations, breaks=t.breaks, fmax=t.fmax, converged=int(t.converged))
        self.rows.append(row)
        self.tally = _Tally()

    def check_halt(self, row: dict[str, Any]) -> None:
        """CuLSM's `halt failure`: stop once the mean reaction magnitude of the clamp types with a
        prescribed component falls below the fraction of its peak so far."""
        fraction = self.scene.halt_failure
        fixed = [c for c in self.clamps if any(v is not None for v in c.velocity[:2])]
        if fraction is None or not fixed:
            return
        load = sum(math.hypot(row[f"fx_{c.type}"], row[f"fy_{c.type}"]) for c in fixed) / len(fixed)
        self.peak = max(self.peak, load)
        self.halted = self.peak > 0 and load < fraction * self.peak

    def dump(self, step: int) -> None:
        """The scene's dumps due at ``step``, written by LAMMPS (a set-up-only run computes the
        per-atom stress of the relaxed state)."""
        due = [d for d in self.scene.dumps if step % d.every == 0]
        if not due:
            return
        if step > 0:  # FIRE leaves velocities; CuLSM zeroes them after relaxing
            self.lmp("velocity all set 0.0 0.0 0.0 units box")
        self.lmp(f"reset_timestep {step}")  # the dump's TIMESTEP is the increment
        for n, d in enumerate(due, start=1):
            cols = [f"c_stress[{_STRESS_INDEX[c]}]" if c in _STRESS_INDEX else c for c in d.columns]
            path = lammps_dump_pattern(d.pattern).replace("*", str(step))
            names = " ".join(f"colname {lc} {c}" for lc, c in zip(cols, d.columns) if lc != c)
            self.lmp(f"dump qs_dump_{n} all custom 1 {path} " + " ".join(cols),
                     f"dump_modify qs_dump_{n} sort id format float %.17g" + (f" {names}" if names else ""))
        self.lmp("run 0 post no", *(f"undump qs_dump_{n}" for n in range(1, len(due) + 1)))

    def run(self) -> None:
        """The increments, a thermo row every ``thermo_every`` of them and at the last one (every
        one when the scene has no thermo output), then the final data file."""
        every = self.scene.thermo_every or 1
        n = self.qs.increments
        for step in range(1, n + 1):
            self.increment(step)
            if step % every == 0 or step == n:
                self.record(step)
                if step % every == 0:  # CuLSM looks at the load at thermo steps
                    self.check_halt(self.rows[-1])
            self.dump(step)
            if self.halted:
                break
        if self.scene.write_data:
            self.lmp("velocity all set 0.0 0.0 0.0 units box", f"write_data {self.scene.write_data} nocoeff")

    def thermo(self) -> pd.DataFrame:
        cols = thermo_columns(self.scene) + list(QUASISTATIC_COLUMNS)
        return pd.DataFrame(self.rows, columns=cols)

    def broken_table(self) -> pd.DataFrame:
        return pd.DataFrame(self.broken, columns=list(BROKEN_COLUMNS))


def _lammps_data_path(data: LatticeData, tmap: BondTypeMap, scene: Scene, workdir: Path) -> Path:
    if tmap.is_identity:
        return scene.data_file
    from imagemech.lammps.scene_run import write_lammps_data

    return write_lammps_data(data, tmap, workdir / "lammps_bond_types.data")


def run_quasistatic(scene: Scene, workdir: Path | str, *, minimizer: Minimizer = "fire",
                    data: LatticeData | None = None, thermo_csv: Path | str | None = None,
                    broken_csv: Path | str | None = "broken.csv") -> QuasiStaticResult:
    """Run ``scene`` (which has ``quasistatic``) in LAMMPS in ``workdir``.

    Writes the thermo table in CuLSM's CSV layout (default ``workdir/scene.thermo_file``), the
    broken springs (``broken_csv``, relative to ``workdir``), the scene's dumps and final data
    file (relative to ``workdir``), ``in.quasistatic`` and ``log.lammps``.
    """
    if minimizer not in MINIMIZERS:
        raise SceneError(f"unknown minimizer {minimizer!r}; choose from {MINIMIZERS}")
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    data = read_data(scene.data_file) if data is None else data
    t0 = time.perf_counter()
    qrun = QuasiStaticRun(scene, data, workdir, minimizer)
    try:
        with contextlib.chdir(workdir):
            qrun.start(_lammps_data_path(data, qrun.tmap, scene, workdir))
            qrun.run()
            x = qrun.positions()
    finally:
        input_path = workdir / "in.quasistatic"
        input_path.write_text("\n".join(qrun.lmp.commands) + "\n", encoding="utf-8")
        qrun.lmp.close()
    wall = time.perf_counter() - t0
    version = _version_from_log(qrun.lmp.log_path)
    provenance = (f"lammps {version} ranks 1 quasistatic {minimizer} policy {qrun.qs.policy} "
                  f"input {input_path.name}")
    thermo = qrun.thermo()
    thermo.attrs["provenance"] = provenance
    csv = write_thermo_csv(thermo, workdir / (thermo_csv or scene.thermo_file), provenance)
    broken = qrun.broken_table()
    bpath = workdir / (broken_csv or "broken.csv")
    broken.to_csv(bpath, index=False, float_format="%.17g")
    return QuasiStaticResult(thermo, broken, x, qrun.intact.copy(), qrun.springs, workdir, csv, bpath, input_path,
                             qrun.lmp.log_path, version, wall, qrun.halted, tuple(qrun.relaxations))


def broken_pairs(result: QuasiStaticResult | pd.DataFrame) -> set[tuple[int, int]]:
    """The broken springs as (smaller atom id, larger atom id) pairs."""
    table = result.broken if isinstance(result, QuasiStaticResult) else result
    return {(min(a, b), max(a, b)) for a, b in zip(table["atom1"].tolist(), table["atom2"].tolist())}
