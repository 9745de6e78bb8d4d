"""A small vectorised numpy implementation of the CuLSM contract: the test oracle.

It integrates a :class:`~imagemech.scene.Scene` the way ``culsm_src/README.md`` specifies, with
the step split of LAMMPS (``fix move`` / ``fix nve`` initial_integrate, break check on the new
positions, spring forces, ``fix viscous``, final_integrate), so that it can be compared with both
engines to round-off.  It is slow (a few microseconds per spring-step) and meant for scenes of
a few thousand springs; it is not a second engine.

Per step ``n`` (time t = n dt), with ``dtf = dt/2``:
  1. free components:  v += dtf f / m;  x += dt v.   Clamped components: x = x(0) + V t, v = V.
  2. springs: r = |x_i - x_j|.  leb/lecs: broken |= r > RC (irreversible, every spring in the
     step, no per-particle limit);  cut: active = r <= RC.  F_i = -K (r - R0) (x_i - x_j)/r.
  3. damping: f -= gamma v (all particles; the spring-only sum is kept for the reaction).
  4. free components: v += dtf f / m.
Thermo rows as CuLSM's CSV: ``broken`` counts the springs carrying no force (broken leb/lecs and
cut springs beyond RC), ``d*_T`` only for prescribed components.  ``halt failure`` is not
implemented (the oracle always runs all steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from imagemech.io.datafile import LatticeData
from imagemech.scene import Scene, SceneError


@dataclass
class SpringTable:
    """Per-spring parameters resolved from the scene and the initial lengths."""

    i: np.ndarray       # (M,) particle indices
    j: np.ndarray
    k: np.ndarray       # (M,)
    r0: np.ndarray
    rc: np.ndarray
    breaks: np.ndarray  # (M,) bool: leb/lecs (irreversible) vs cut (re-engaging)
    umin: np.ndarray    # (M,) K (RC - R0)^2 / 2 for cut springs, 0 otherwise


def spring_table(scene: Scene, data: LatticeData) -> SpringTable:
    bi = data.bond_indices()
    length0 = data.bond_lengths()
    m = data.nbonds
    k = np.empty(m)
    r0 = np.empty(m)
    rc = np.empty(m)
    breaks = np.empty(m, dtype=bool)
    for t in np.unique(data.bond_types):
        sel = data.bond_types == t
        if int(t) not in scene.springs:
            raise SceneError(f"{data.source}: bond type {int(t)} has no spring definition in the scene")
        s = scene.springs[int(t)]
        k[sel] = s.k
        if s.style == "lecs":
            r0[sel] = length0[sel]
            rc[sel] = length0[sel] * (1.0 + s.epsc)  # type: ignore[operator]
        else:
            r0[sel] = s.r0
            rc[sel] = s.rc
        breaks[sel] = s.style != "cut"
    umin = np.where(breaks, 0.0, 0.5 * k * (rc - r0) ** 2)
    return SpringTable(bi[:, 0], bi[:, 1], k, r0, rc, breaks, umin)


@dataclass
class ReferenceResult:
    thermo: pd.DataFrame
    frames: dict[int, dict[str, np.ndarray]]   # step -> {'x', 'v', 'stress'} (stress: (N, 6))
    broken: np.ndarray                         # (M,) bool, leb/lecs springs broken at the end
    break_step: np.ndarray                     # (M,) int, step of breaking (-1: intact)
    x: np.ndarray
    v: np.ndarray


def _forces(x: np.ndarray, st: SpringTable, broken: np.ndarray, n: int):
    d = x[st.i] - x[st.j]
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    newly = st.breaks & ~broken & (r > st.rc)
    broken = broken | newly
    active = np.where(st.breaks, ~broken, r <= st.rc)
    dr = r - st.r0
    fbond = np.where(active, -st.k * dr / r, 0.0)     # force on i = fbond * (x_i - x_j)
    e = np.where(active, 0.5 * st.k * dr * dr - st.umin, 0.0)
    fij = fbond[:, None] * d
    f = np.zeros_like(x)
    for a in range(x.shape[1]):
        f[:, a] = np.bincount(st.i, fij[:, a], n) - np.bincount(st.j, fij[:, a], n)
    return f, float(e.sum()), broken, newly, d, fbond, active


def per_atom_virial_stress(x: np.ndarray, v: np.ndarray, mass: np.ndarray, st: SpringTable,
                           d: np.ndarray, fbond: np.ndarray) -> np.ndarray:
    """LAMMPS ``compute stress/atom NULL`` (xx yy zz xy xz yz): -(m v_a v_b + 1/2 sum d_a F_b)."""
    n = x.shape[0]
    dim = x.shape[1]
    pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
    out = np.zeros((n, 6))
    for c, (a, b) in enumerate(pairs):
        if a >= dim or b >= dim:
            continue
        w = 0.5 * d[:, a] * d[:, b] * fbond
        out[:, c] = -(mass * v[:, a] * v[:, b] + np.bincount(st.i, w, n) + np.bincount(st.j, w, n))
    return out


def run_reference(scene: Scene, data: LatticeData, *, frames_every: int = 0,
                  stress: bool = False) -> ReferenceResult:
    """Integrate ``scene`` on ``data``; thermo every ``scene.thermo_every`` steps (and step 0)."""
    dim = scene.dimension
    n = data.natoms
    x = data.x[:, :dim].copy()
    x0 = x.copy()
    v = np.zeros_like(x) if data.v is None else data.v[:, :dim].copy()
    masses = dict(data.masses)
    masses.update(scene.masses)
    missing = sorted(set(np.unique(data.types).tolist()) - set(masses))
    if missing:
        raise SceneError(f"{data.source}: no mass for atom types {missing}")
    mtab = np.zeros(data.natomtypes + 1)
    for t, mm in masses.items():
        if t <= data.natomtypes:
            mtab[t] = mm
    mass = mtab[data.types]
    st = spring_table(scene, data)

    # fixed[p, a]: component a of particle p is prescribed; vfix its velocity.
    fixed = np.zeros_like(x, dtype=bool)
    vfix = np.zeros_like(x)
    clamp_masks = {}
    for c in scene.clamps:
        sel = data.types == c.type
        clamp_masks[c.type] = sel
        for a in range(dim):
            if c.velocity[a] is not None:
                fixed[sel, a] = True
                vfix[sel, a] = c.velocity[a]
    free = ~fixed
    dtf = 0.5 * scene.dt
    dtfm = (dtf / mass)[:, None]

    broken = np.zeros(data.nbonds, dtype=bool)
    break_step = np.full(data.nbonds, -1, dtype=np.int64)
    f_spring, pe, broken, newly, d, fbond, active = _forces(x, st, broken, n)
    break_step[newly] = 0
    f = f_spring - scene.damping * v if scene.damping else f_spring
    rows = []
    frames: dict[int, dict[str, np.ndarray]] = {}

    def record(step: int) -> None:
        ke = 0.5 * float(np.sum(mass[:, None] * v * v))
        # CuLSM's count: a spring is broken while it carries no force (deleted, or cut beyond RC)
        off = int(np.count_nonzero(~active))
        row = {"step": step, "time": step * scene.dt, "pe": pe, "ke": ke, "etotal": pe + ke,
               "intact": data.nbonds - off, "broken": off}
        for c in sorted(scene.clamps, key=lambda c: c.type):
            sel = clamp_masks[c.type]
            disp = (x[sel] - x0[sel]).mean(axis=0)
            fr = f_spring[sel].sum(axis=0)
            for a, name in enumerate("xyz"[:dim]):
                if c.velocity[a] is not None:  # prescribed components only, as CuLSM
                    row[f"d{name}_{c.type}"] = float(disp[a])
            for a, name in enumerate("xyz"[:dim]):
                row[f"f{name}_{c.type}"] = float(fr[a])
        rows.append(row)

    def snapshot(step: int) -> None:
        snap = {"x": x.copy(), "v": v.copy()}
        if stress:
            snap["stress"] = per_atom_virial_stress(x, v, mass, st, d, fbond)
        frames[step] = snap

    if scene.thermo_every:
        record(0)
    if frames_every:
        snapshot(0)
    for step in range(1, scene.steps + 1):
        v = np.where(free, v + dtfm * f, vfix)
        x = np.where(free, x + scene.dt * v, x0 + vfix * (step * scene.dt))
        f_spring, pe, broken, newly, d, fbond, active = _forces(x, st, broken, n)
        break_step[newly] = step
        f = f_spring - scene.damping * v if scene.damping else f_spring
        v = np.where(free, v + dtfm * f, v)
        if scene.thermo_every and (step % scene.thermo_every == 0 or step == scene.steps):
            record(step)  # both engines also report the last step of a run
        if frames_every and step % frames_every == 0:
            snapshot(step)
    return ReferenceResult(pd.DataFrame(rows), frames, broken, break_step, x, v)
