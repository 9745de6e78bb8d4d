"""Numerical stability: the measured blow-up time step against 2/omega_max, and long NVE runs.

Threshold. For M x'' = -H x velocity Verlet multiplies each mode by the roots of
lambda^2 - (2 - h^2) lambda + 1 = 0, h = omega dt: |lambda| = 1 for h <= 2, and for h = 2 (1 + eps)
|lambda| ~ 1 + 2 sqrt(2 eps), so the highest mode grows like exp(2 sqrt(2 eps) n). A run is called
unstable when the engine stops with exit 3, or when its total energy exceeds ``growth`` times the
initial energy within ``steps`` steps. Random initial velocities put ~1/n_dof of the energy into
the highest mode, so detection needs |lambda|^(2 steps) > growth * n_dof, i.e.

    eps > (ln(growth * n_dof) / (4 steps))^2 / 2        (~5e-7 for growth 1e4, 1e3 dofs, 4000 steps)

and on the stable side the measured (synchronised) energy of a mode at h = 2 (1 - eps) fluctuates
by at most 1 / (2 eps) of its share, which reaches growth * E0 only for eps < 1 / (2 growth n_dof)
(~5e-8). Both are far below the bisection tolerance, so the measured threshold is 2/omega_max of
the linearised lattice to about ``rtol`` as long as the motion stays linear: the velocities are
small enough that strains stay ~1e-6 (frequency shifts of that order) and springs never break.
The engine refuses a run above its sharp (Lanczos) limit before the first step, so the unstable
end of the bracket is now that refusal (``refused_trials``): the measured threshold is the
engine's limit, checked against eigsh, and the stable trials below it still run.

Long runs: a clamped lattice with random velocities and unbreakable springs, NVE (no damping, no
prescribed motion), ``steps`` steps with a thermo row every ``every``; the relative energy error
(E(t) - E(0)) / E(0) and its secular drift (least-squares slope times the run length).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.io.datafile import LatticeData, write_data
from imagemech.scene import Clamp, Scene, Spring
from imagemech.studies import lattices
from imagemech.studies.engine import (OK, REFUSED, UNSTABLE, Capabilities, engine_dt_estimate, nonfinite_outputs,
                                      run_scene)
from imagemech.studies.modes import gershgorin_omega_max, omega_max


@dataclass(frozen=True)
class StabilityScene:
    """A small clamped lattice: phases, spring constants per phase pair, masses per phase."""

    name: str
    nx: int = 24
    ny: int = 14
    stiffness: Mapping[tuple[int, int], float] = dataclasses.field(default_factory=lambda: {(1, 1): 1.0})
    masses: Mapping[int, float] = dataclasses.field(default_factory=dict)   # phase -> mass
    inclusion_radius: float = 0.0      # > 0: phase 2 inside a central disc (in r0)
    velocity: float = 1e-6             # rms initial velocity per component (r0 per time unit)
    seed: int = 1
    description: str = ""

    @property
    def n_phases(self) -> int:
        return 2 if self.inclusion_radius > 0 else 1


def build_scene(s: StabilityScene, folder: Path | str) -> tuple[Scene, LatticeData]:
    """Data file (with Velocities) and Scene: clamps held still, springs that never break."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cx, cy = 0.5 * (s.nx - 0.5), 0.5 * (s.ny - 1) * math.sqrt(3.0) / 2.0
    phase = lattices.disc(cx, cy, s.inclusion_radius) if s.n_phases == 2 else None
    spec = lattices.LatticeSpec(nx=s.nx, ny=s.ny, n_phases=s.n_phases, phase_of=phase, clamp_columns=1,
                                masses={int(p): float(m) for p, m in s.masses.items()})
    data = lattices.build(spec)
    clamped = data.types > s.n_phases
    data.v = np.zeros_like(data.x)
    data.v[:, :2] = lattices.random_velocities(data.natoms, s.velocity, s.seed, clamped)
    path = write_data(folder / f"{s.name}.data", data)
    springs = {}
    for a in range(1, s.n_phases + 1):
        for b in range(a, s.n_phases + 1):
            k = s.stiffness.get((a, b), s.stiffness.get((b, a)))
            if k is None:
                raise ValueError(f"stability scene {s.name}: no stiffness for phases ({a}, {b})")
            # RC = 2 R0: at strains ~1e-6 no spring comes near it, even after a 1e4 energy growth
            springs[lattices.pair_type(a, b, s.n_phases)] = Spring("leb", float(k), 1.0, 2.0)
    clamps = (Clamp(spec.left_type, (0.0, 0.0, None)), Clamp(spec.right_type, (0.0, 0.0, None)))
    scene = Scene(data_file=path, springs=springs, dt=1.0, steps=0, clamps=clamps, thermo_every=0)
    return scene, data


@dataclass(frozen=True)
class Trial:
    dt: float
    unstable: bool
    status: str
    growth: float        # max etotal / etotal(0) over the run (inf after an exit 3)
    nonfinite: int       # non-finite numbers in the outputs (must be 0)


def trial(scene: Scene, dt: float, workdir: Path, *, caps: Capabilities, steps: int, growth: float,
          threads: int = 1) -> Trial:
    """One run of ``steps`` steps at ``dt``: unstable if exit 3 (the engine stopped it, or refused
    it before the first step because dt is above its sharp limit) or energy growth > ``growth``."""
    every = max(1, steps // 100)
    run = dataclasses.replace(scene, dt=float(dt), steps=int(steps), thermo_every=every, thermo_file="thermo.csv")
    out = run_scene(run, workdir, binary=caps.binary, caps=caps, threads=threads, header=f"stability dt {dt!r}")
    bad = len(nonfinite_outputs(workdir))
    if out.status in (UNSTABLE, REFUSED):  # stopped during the run, or refused before it
        return Trial(dt, True, out.status, math.inf, bad)
    if out.status != OK or out.thermo is None:
        raise RuntimeError(f"{workdir}: stability trial at dt {dt} failed: {out.status} {out.message}")
    e = out.thermo["etotal"].to_numpy()
    g = float(np.max(np.abs(e)) / abs(e[0])) if e[0] != 0 else math.inf
    return Trial(dt, g > growth, OK, g, bad)


@dataclass(frozen=True)
class Threshold:
    dt_measured: float        # midpoint of the final bracket
    bracket: tuple[float, float]
    trials: tuple[Trial, ...]

    @property
    def nonfinite(self) -> int:
        return sum(t.nonfinite for t in self.trials)


def bisect_threshold(run_trial: Callable[[float], Trial], start: float, *, rtol: float = 1e-4,
                     expand: float = 1.5, max_expand: int = 12) -> Threshold:
    """Largest stable dt, bracketed from ``start`` (stable: expand up; unstable: shrink down) and
    bisected until the bracket's relative width is below ``rtol``."""
    trials: list[Trial] = []

    def go(dt: float) -> Trial:
        t = run_trial(dt)
        trials.append(t)
        return t

    first = go(start)
    lo, hi = (start, None) if not first.unstable else (None, start)
    for _ in range(max_expand):
        if lo is not None and hi is not None:
            break
        if hi is None:
            dt = lo * expand  # type: ignore[operator]
            if go(dt).unstable:
                hi = dt
            else:
                lo = dt
        else:
            dt = hi / expand
            if go(dt).unstable:
                hi = dt
            else:
                lo = dt
    if lo is None or hi is None:
        raise RuntimeError(f"no stable/unstable bracket within {expand}^{max_expand} of dt {start}")
    while (hi - lo) / lo > rtol:
        mid = 0.5 * (lo + hi)
        if go(mid).unstable:
            hi = mid
        else:
            lo = mid
    return Threshold(0.5 * (lo + hi), (lo, hi), tuple(trials))


def threshold_study(s: StabilityScene, workdir: Path | str, *, caps: Capabilities, steps: int = 4000,
                    growth: float = 1e4, rtol: float = 1e-4) -> dict[str, Any]:
    """Measured threshold, 2/omega_max (eigsh), the engine's estimate and the numpy Gershgorin bound."""
    workdir = Path(workdir)
    scene, data = build_scene(s, workdir)
    spectrum = omega_max(data, scene)
    engine_dt = engine_dt_estimate(scene, workdir / "estimate", binary=caps.binary)
    gersh = gershgorin_omega_max(data, scene)
    counter = iter(range(10**6))

    def run_trial(dt: float) -> Trial:
        return trial(scene, dt, workdir / f"trial{next(counter):03d}", caps=caps, steps=steps, growth=growth)

    th = bisect_threshold(run_trial, engine_dt, rtol=rtol)
    dt_eig = spectrum.dt_critical
    return {
        "scene": s.name, "description": s.description, "natoms": data.natoms, "nbonds": data.nbonds,
        "dofs": spectrum.dofs, "steps": steps, "growth": growth, "rtol": rtol,
        "dt_measured": th.dt_measured, "bracket": list(th.bracket), "dt_eigsh": dt_eig,
        "dt_engine": engine_dt, "dt_gershgorin_numpy": 2.0 / gersh,
        "measured_over_eigsh": th.dt_measured / dt_eig, "engine_over_measured": engine_dt / th.dt_measured,
        "engine_over_eigsh": engine_dt / dt_eig,
        "engine_stable": not th.trials[0].unstable,
        "refused_trials": sum(t.status == REFUSED for t in th.trials),
        "trials": [dataclasses.asdict(t) for t in th.trials], "nonfinite": th.nonfinite,
    }


# --- long NVE runs ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Drift:
    max_rel_error: float       # max |E - E0| / |E0|
    drift: float               # least-squares slope of (E - E0)/E0 times the run length
    early_max: float           # max |E - E0| / |E0| over the first tenth of the run
    late_max: float            # ... over the last tenth


def energy_drift(thermo: pd.DataFrame) -> Drift:
    e = thermo["etotal"].to_numpy(dtype=float)
    t = thermo["step"].to_numpy(dtype=float)
    rel = (e - e[0]) / abs(e[0])
    slope = float(np.polyfit(t, rel, 1)[0]) if len(t) > 2 else 0.0
    tenth = max(2, len(rel) // 10)
    return Drift(float(np.max(np.abs(rel))), slope * float(t[-1] - t[0]),
                 float(np.max(np.abs(rel[:tenth]))), float(np.max(np.abs(rel[-tenth:]))))


def nve_run(s: StabilityScene, dt_fraction: float, workdir: Path | str, *, caps: Capabilities,
            precision: str, steps: int, every: int, threads: int = 1) -> dict[str, Any]:
    """One long NVE run at ``dt_fraction`` x 2/omega_max; the thermo table and its drift numbers."""
    workdir = Path(workdir)
    scene, data = build_scene(s, workdir / "model")
    dt = dt_fraction * omega_max(data, scene).dt_critical
    run = dataclasses.replace(scene, dt=dt, steps=int(steps), thermo_every=int(every), thermo_file="thermo.csv")
    out = run_scene(run, workdir / precision, binary=caps.binary, caps=caps, precision=precision, threads=threads,
                    header=f"nve {precision}")
    doc: dict[str, Any] = {"scene": s.name, "precision": precision, "status": out.status, "dt": dt,
                           "dt_fraction": dt_fraction, "steps": steps, "every": every, "natoms": data.natoms,
                           "wall_s": out.wall_s, "message": out.message}
    if out.ok and out.thermo is not None:
        d = energy_drift(out.thermo)
        doc.update(dataclasses.asdict(d))
        doc["nonfinite"] = len(nonfinite_outputs(workdir / precision))
        doc["thermo"] = out.thermo[["step", "etotal"]]
    return doc
