"""Hard cases: the engine must run them correctly, or stop with its instability message.

Each case is a small scene with one difficulty (1e4 stiffness contrast, particles 1e4 times
lighter, every spring breaking in one step, a crack through the whole specimen, fragments
flying off) and an expectation:

``agree``     the run completes and matches the matched LAMMPS twin (``imagemech.lammps``, the
              ``shiftcut+break`` set-up, which reproduces CuLSM's breaking rule): every dump's
              positions, PE and KE within :data:`AGREEMENT_TOL` of their scale, the thermo
              ``broken``/``intact`` counts and the final broken-spring set identical; plus the
              case's own physical check (separation, free flight, momentum).
``unstable``  the time step is beyond 2/omega_max: the engine must stop with exit code 3, either
              refusing the run before the first step (its sharp Lanczos limit, named in the
              message with DT, must be below DT; nothing written) or, after warning that DT
              exceeds its estimate, at a check naming the step and the particle. Finishing with
              exit 0 is a failure (a silently wrong run), whatever it wrote.

In every case every file the engine wrote must be free of non-finite numbers.

Why :data:`AGREEMENT_TOL` = 1e-9 (docs/validation.md): with the matched set-up each spring force
has the same floating-point operations in both engines; they differ only in the order of the
per-particle sums and in how a grip is advanced, ~1e-16 per step, ~1e-13 after thousands of
steps. A single step of one missing spring force moves particles by far more than 1e-9 of the
displacement scale in these scenes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from imagemech.analysis.fracture import broken_from_data
from imagemech.io.datafile import LatticeData, read_data, write_data
from imagemech.io.dump import read_dump_series
from imagemech.scene import Clamp, Dump, Scene, Spring
from imagemech.studies import lattices
from imagemech.studies.engine import (OK, REFUSED, UNSTABLE, Capabilities, nonfinite_outputs, parse_sharp_limit,
                                      run_scene)
from imagemech.studies.modes import omega_max

AGREEMENT_TOL = 1e-9
DUMP = "dumps/dump.%d"
COLUMNS = ("id", "type", "x", "y", "vx", "vy")


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    expect: str                                  # "agree" or "unstable"
    scene: Scene
    data: LatticeData
    check: Callable[[Path, "Case"], dict[str, Any]] | None = None   # the case's own physics check
    info: dict[str, Any] = field(default_factory=dict)


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b| (max |a - b| when b is all zero)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return math.inf
    scale = float(np.abs(b).max()) if b.size else 0.0
    diff = float(np.abs(a - b).max()) if b.size else 0.0
    return diff / scale if scale > 0 else diff


def _scene(path: Path, springs: dict[int, Spring], dt: float, steps: int, clamps: tuple[Clamp, ...],
           every: int, dump_every: int, masses: dict[int, float] | None = None) -> Scene:
    return Scene(data_file=path, springs=springs, dt=dt, steps=steps, clamps=clamps, masses=masses or {},
                 thermo_every=every, dumps=(Dump(DUMP, dump_every, COLUMNS),), write_data="final.data")


def _pull(spec: lattices.LatticeSpec, speed: float) -> tuple[Clamp, Clamp]:
    return (Clamp(spec.left_type, (-speed, 0.0, None)), Clamp(spec.right_type, (speed, 0.0, None)))


def _dt_critical(data: LatticeData, scene: Scene) -> float:
    return omega_max(data, scene).dt_critical


# --- the cases ----------------------------------------------------------------------------------
# Every builder takes the lattice size, so the CI versions (CI_SIZES) run the same case smaller.

def contrast(folder: Path, name: str, *, nx: int = 40, ny: int = 20, ratio: float = 1e4,
             unstable: bool = False) -> Case:
    """Stiff matrix (K = 1) with soft discs (K = 1/ratio), interface K = 1/sqrt(ratio), notched and
    pulled to fracture. Stable: dt = 0.2 x 2/omega_max. Unstable: dt = 0.5 x the soft phase's own
    limit 2/sqrt(6 K_soft / m), what a user sizing dt by the soft phase would pick."""
    h = math.sqrt(3.0) / 2.0
    radius = max(2.0, ny / 5.0)
    centres = ((nx / 4, ny * h / 3), (nx / 2, 0.6 * ny * h), (3 * nx / 4, 0.3 * ny * h))

    def phase(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        inside = np.zeros_like(x, dtype=bool)
        for cx, cy in centres:
            inside |= (x - cx) ** 2 + (y - cy) ** 2 <= radius**2
        return np.where(inside, 2, 1)

    spec = lattices.LatticeSpec(nx=nx, ny=ny, n_phases=2, phase_of=phase, clamp_columns=1,
                                cut=lattices.vertical_cut(nx / 2 - 0.25, ny * h / 5))
    data = lattices.build(spec, title=f"stiffness contrast {ratio:g}")
    path = write_data(folder / "model.data", data)
    ks = 1.0 / ratio
    springs = {1: Spring("leb", 1.0, 1.0, 1.02), 2: Spring("leb", math.sqrt(ks), 1.0, 1.03),
               3: Spring("leb", ks, 1.0, 1.1)}
    speed = 0.002 * 40.0 / nx  # the same strain rate at every size
    dtc = _dt_critical(data, _scene(path, springs, 1.0, 0, _pull(spec, speed), 1, 1))
    if unstable:
        dt = 0.5 * 2.0 / math.sqrt(6.0 * ks)
        scene = _scene(path, springs, dt, 400, _pull(spec, speed), 20, 100)
        return Case(name, f"stiffness contrast {ratio:g}, dt from the soft phase ({dt / dtc:.3g} x 2/omega_max)",
                    "unstable", scene, data, info={"dt_over_critical": dt / dtc})
    dt = 0.2 * dtc
    steps = int(round(0.02 * nx / (2 * speed) / dt))  # 2% grip strain: the crack crosses the notched section
    scene = _scene(path, springs, dt, steps, _pull(spec, speed), max(1, steps // 200), max(1, steps // 20))
    return Case(name, f"stiffness contrast {ratio:g} between phases, pulled to fracture (dt = 0.2 x 2/omega_max)",
                "agree", scene, data, check=_check_broke, info={"dt_over_critical": 0.2})


def light_particles(folder: Path, name: str, *, nx: int = 30, ny: int = 14, ratio: float = 1e4,
                    unstable: bool = False) -> Case:
    """Two bands of particles 1/ratio as heavy as the rest. Stable: dt = 0.2 x 2/omega_max (set by
    the light bands, sqrt(ratio) below the heavy particles' limit); unstable: dt = 0.2 x the limit
    of the heavy particles alone."""
    spec = lattices.LatticeSpec(nx=nx, ny=ny, n_phases=2, phase_of=lattices.stripes(nx / 2), clamp_columns=1,
                                masses={2: 1.0 / ratio})
    data = lattices.build(spec, title=f"light particles 1/{ratio:g}")
    path = write_data(folder / "model.data", data)
    springs = {t: Spring("leb", 1.0, 1.0, 1.02) for t in (1, 2, 3)}
    speed = 0.005 * 30.0 / nx
    dtc = _dt_critical(data, _scene(path, springs, 1.0, 0, _pull(spec, speed), 1, 1))
    if unstable:
        dt = 0.2 * 2.0 / math.sqrt(6.0)
        scene = _scene(path, springs, dt, 400, _pull(spec, speed), 20, 100)
        return Case(name, f"particles 1/{ratio:g} as heavy, dt sized for the heavy ones ({dt / dtc:.3g} x 2/omega_max)",
                    "unstable", scene, data, info={"dt_over_critical": dt / dtc})
    dt = 0.2 * dtc
    steps = int(round(0.034 * nx / (2 * speed) / dt))  # 3.4% grip strain
    scene = _scene(path, springs, dt, steps, _pull(spec, speed), max(1, steps // 200), max(1, steps // 20))
    return Case(name, f"two bands of particles 1/{ratio:g} as heavy, pulled to fracture (dt = 0.2 x 2/omega_max)",
                "agree", scene, data, check=_check_broke, info={"dt_over_critical": 0.2})


def mass_breaking(folder: Path, name: str = "mass_breaking", *, nx: int = 60, ny: int = 40) -> Case:
    """Every spring breaks in step 1: a free lattice pre-stretched uniformly to 99.9% of RC with an
    affine expanding velocity that carries every spring past RC in the first step. Afterwards each
    particle flies freely: x(t) = x(dt) + v (t - dt) exactly, which the case checks."""
    spec = lattices.LatticeSpec(nx=nx, ny=ny, clamp_columns=0)
    rc = 1.01
    scale = 0.999 * rc
    base = lattices.build(spec, scale=scale)
    centre = base.x[:, :2].mean(axis=0)
    dt = 0.2
    rate = 0.01 / dt  # strain 1% per step: every spring is past RC after the drift of step 1
    data = lattices.build(spec, scale=scale, velocities=rate * (base.x[:, :2] - centre),
                          title="every spring breaks in step 1")
    path = write_data(folder / "model.data", data)
    scene = _scene(path, {1: Spring("leb", 1.0, 1.0, rc)}, dt, 200, (), 1, 50)
    return Case(name, f"all {data.nbonds} springs of a {data.natoms}-particle lattice break in one step, "
                "then every particle flies freely", "agree", scene, data, check=_check_mass_breaking)


def through_crack(folder: Path, name: str = "through_crack", *, nx: int = 50, ny: int = 24,
                  dt_over_critical: float = 0.2, strain: float = 0.08) -> Case:
    """An edge-notched homogeneous lattice pulled until the crack has run through the whole width.
    With ``dt_over_critical`` > 1 the same scene is a case the engine must stop (expect unstable)."""
    h = math.sqrt(3.0) / 2.0
    spec = lattices.LatticeSpec(nx=nx, ny=ny, clamp_columns=1, cut=lattices.vertical_cut(nx / 2 - 0.25, ny * h / 5))
    data = lattices.build(spec, title="edge-notched lattice, crack through")
    path = write_data(folder / "model.data", data)
    springs = {1: Spring("leb", 1.0, 1.0, 1.015)}
    speed = 0.004
    dtc = _dt_critical(data, _scene(path, springs, 1.0, 0, _pull(spec, speed), 1, 1))
    dt = dt_over_critical * dtc
    # far past the peak: the last ligaments along a rough crack are slack zigzags that need a
    # few r0 of opening before they too are pulled taut and break
    steps = int(round(strain * nx / (2 * speed) / dt))
    scene = _scene(path, springs, dt, steps, _pull(spec, speed), max(1, steps // 300), max(1, steps // 30))
    if dt_over_critical > 1:
        return Case(name, f"the through-crack scene at dt = {dt_over_critical:g} x 2/omega_max (eigsh): the "
                    "highest modes grow exponentially, the engine must stop", "unstable", scene, data,
                    info={"dt_over_critical": dt_over_critical})
    return Case(name, "edge-notched lattice pulled until the crack runs through the whole width (the halves "
                "separate)", "agree", scene, data, check=_check_separated, info={"dt_over_critical": dt_over_critical})


def flying_fragment(folder: Path, name: str = "flying_fragment", *, nx: int = 30, ny: int = 20,
                    speed: float = 0.05, lengths: float = 5.0) -> Case:
    """A disc joined to a clamped frame by weak springs, launched at ``speed``: the interface
    breaks at once and the disc flies off intact, about ``lengths`` specimen lengths away."""
    h = math.sqrt(3.0) / 2.0
    spec = lattices.LatticeSpec(nx=nx, ny=ny, n_phases=2, phase_of=lattices.disc(nx / 2, (ny - 1) * h / 2, ny / 4),
                                clamp_columns=1)
    base = lattices.build(spec)
    v = np.zeros((base.natoms, 2))
    v[base.types == 2] = (0.6 * speed, 0.8 * speed)
    data = lattices.build(spec, velocities=v, title="flying fragment")
    path = write_data(folder / "model.data", data)
    springs = {1: Spring("leb", 1.0, 1.0, 1.02), 2: Spring("leb", 0.01, 1.0, 1.005), 3: Spring("leb", 1.0, 1.0, 1.5)}
    clamps = (Clamp(spec.left_type, (0.0, 0.0, None)), Clamp(spec.right_type, (0.0, 0.0, None)))
    dt = 0.2 * _dt_critical(data, _scene(path, springs, 1.0, 0, clamps, 1, 1))
    steps = int(round(lengths * nx / (speed * dt)))
    scene = _scene(path, springs, dt, steps, clamps, max(1, steps // 200), max(1, steps // 20))
    return Case(name, "a disc launched out of its frame: the weak interface breaks, the fragment flies off "
                f"intact, ~{lengths:g} specimen lengths", "agree", scene, data, check=_check_fragment,
                info={"lengths": lengths})


CaseBuilder = Callable[..., Case]
CASES: dict[str, tuple[CaseBuilder, dict[str, Any]]] = {
    "contrast_1e4": (contrast, {}),
    "contrast_1e4_soft_dt": (contrast, {"unstable": True}),
    "light_1e4": (light_particles, {}),
    "light_1e4_heavy_dt": (light_particles, {"unstable": True}),
    "mass_breaking": (mass_breaking, {}),
    "through_crack": (through_crack, {}),
    "through_crack_dt_1.2": (through_crack, {"dt_over_critical": 1.2}),
    "flying_fragment": (flying_fragment, {}),
}
# Smaller lattices (LAMMPS costs ~1 ms per step at these sizes) and, for the light particles, a
# contrast of 1e2 instead of 1e4 (1e4 needs 100x more steps than the heavy lattice alone).
CI_SIZES: dict[str, dict[str, Any]] = {
    "contrast_1e4": {"nx": 20, "ny": 10}, "contrast_1e4_soft_dt": {"nx": 20, "ny": 10},
    "light_1e4": {"nx": 16, "ny": 8, "ratio": 1e2}, "light_1e4_heavy_dt": {"nx": 16, "ny": 8},
    "mass_breaking": {"nx": 40, "ny": 30}, "through_crack": {"nx": 24, "ny": 12, "strain": 0.25},
    "through_crack_dt_1.2": {"nx": 24, "ny": 12}, "flying_fragment": {"nx": 16, "ny": 12, "lengths": 2.0},
}


def build_case(name: str, folder: Path | str, *, ci: bool = False) -> Case:
    """The case ``name`` (a key of :data:`CASES`), its files under ``folder``."""
    if name not in CASES:
        raise KeyError(f"unknown hard case {name!r}; known: {', '.join(CASES)}")
    builder, kwargs = CASES[name]
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return builder(folder, name, **kwargs, **(CI_SIZES[name] if ci else {}))


# --- the cases' own checks ----------------------------------------------------------------------

def _final_broken(run_dir: Path, case: Case) -> np.ndarray:
    return broken_from_data(case.data, read_data(run_dir / "final.data"))


def _check_broke(run_dir: Path, case: Case) -> dict[str, Any]:
    n = int(_final_broken(run_dir, case).sum())
    return {"broken_final": n, "passed": bool(n > 0)}


def _check_mass_breaking(run_dir: Path, case: Case) -> dict[str, Any]:
    frames = {f.step: f for f in read_dump_series(run_dir / "dumps" / "dump.*")}
    broken = _final_broken(run_dir, case)
    first, last = frames[min(s for s in frames if s > 0)], frames[max(frames)]
    x1, v1 = first.array("x", "y"), first.array("vx", "vy")
    predicted = x1 + v1 * ((last.step - first.step) * case.scene.dt)
    err = max_rel(last.array("x", "y") - x1, predicted - x1)
    # after step 1 no force acts: free flight is x1 + v t up to the round-off of n additions
    return {"broken_final": int(broken.sum()), "nbonds": case.data.nbonds, "free_flight_rel_error": err,
            "passed": bool(broken.all()) and err < 1e-12}


def _components(case: Case, broken: np.ndarray) -> tuple[int, np.ndarray]:
    bi = case.data.bond_indices()[~broken]
    n = case.data.natoms
    g = sp.coo_matrix((np.ones(len(bi)), (bi[:, 0], bi[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)


def _check_separated(run_dir: Path, case: Case) -> dict[str, Any]:
    broken = _final_broken(run_dir, case)
    _, label = _components(case, broken)
    lo, hi = case.scene.clamp_types
    left = set(label[case.data.types == lo].tolist())
    right = set(label[case.data.types == hi].tolist())
    return {"broken_final": int(broken.sum()), "clamps_connected": bool(left & right),
            "passed": not (left & right)}


def _check_fragment(run_dir: Path, case: Case) -> dict[str, Any]:
    broken = _final_broken(run_dir, case)
    _, label = _components(case, broken)
    disc = case.data.types == 2
    frag = set(label[disc].tolist())
    intact = len(frag) == 1 and int(np.count_nonzero(label == next(iter(frag)))) == int(disc.sum())
    frames = sorted(read_dump_series(run_dir / "dumps" / "dump.*"), key=lambda f: f.step)
    m = case.data.mass_per_atom()[disc]
    p = np.array([(m[:, None] * fr.array("vx", "vy")[disc]).sum(axis=0) for fr in frames])
    # momentum of the free fragment after the interface broke (second half of the run)
    late = p[len(p) // 2:]
    drift = float(np.abs(late - late[0]).max() / np.linalg.norm(late[0]))
    last = frames[-1]
    xy = last.array("x", "y")
    inside = bool(((xy >= last.box[:2, 0]) & (xy <= last.box[:2, 1])).all())
    travelled = float(np.linalg.norm(xy[disc].mean(axis=0) - case.data.x[disc, :2].mean(axis=0)))
    length = float(np.ptp(case.data.x[:, 0]))
    lengths = float(case.info.get("lengths", 1.0))
    # free flight conserves the fragment's momentum to round-off of its internal force sums;
    # it flies at ~0.9 of its launch speed (the interface takes a little), so > lengths / 2
    return {"fragment_intact": intact, "momentum_rel_change": drift, "travelled_lengths": travelled / length,
            "box_contains_particles": inside,
            "passed": bool(intact and drift < 1e-12 and inside and travelled > 0.5 * lengths * length)}


# --- running a case -----------------------------------------------------------------------------

# The sensitivity twin: CuLSM again, every free particle moved by +-TWIN_DELTA r0 (about 1e4 ulp of
# its coordinates). After fracture the trajectory is chaotic: any two runs that differ by round-off
# drift apart exponentially (measured: 1e-12 -> 1e-4 of the displacement scale in 3e4 steps of the
# contrast case), so a fixed 1e-9 bound only holds for a while. The twin measures that growth on the
# same scene: LAMMPS agrees to round-off when its difference from CuLSM never exceeds the twin's
# (or 1e-9). Measured, the LAMMPS difference stays 10 to 30 times below the twin's; a physical
# difference (one missing spring force for one step, ~1e-6) would exceed it by orders of magnitude.
TWIN_DELTA = 1e-12


def sensitivity_twin(case: Case, folder: Path) -> Scene:
    data = dataclasses.replace(case.data, x=case.data.x.copy())
    free = ~np.isin(data.types, case.scene.clamp_types)
    signs = np.random.default_rng(12345).choice([-1.0, 1.0], size=(int(free.sum()), 2))
    data.x[free, :2] += TWIN_DELTA * signs
    path = write_data(folder / "twin.data", data, title="sensitivity twin")
    return dataclasses.replace(case.scene, data_file=path)


def _frames(folder: Path) -> dict[int, Any]:
    return {f.step: f for f in read_dump_series(folder / "dumps" / "dump.*")}


def _per_row_rel(a, b, scale_from) -> np.ndarray:
    scale = float(np.abs(np.asarray(scale_from, dtype=float)).max()) or 1.0
    return np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) / scale


def compare_runs(case: Case, culsm_dir: Path, lammps_dir: Path, twin_dir: Path, cthermo, lthermo,
                 tthermo) -> dict[str, Any]:
    """CuLSM against LAMMPS, measured against the sensitivity twin: per dump the displacement
    difference (relative to the displacement scale), per thermo row PE and KE (relative to their
    scale), the thermo counts and the final broken-spring sets."""
    cf, lf, tf = _frames(culsm_dir), _frames(lammps_dir), _frames(twin_dir)
    x0 = case.data.x[:, :2]
    steps = [s for s in sorted(cf) if s > 0]
    same_steps = sorted(cf) == sorted(lf) == sorted(tf)
    d_l, d_t = [], []
    for s in steps:
        if s not in lf or s not in tf:
            continue
        ref = cf[s].array("x", "y") - x0
        d_l.append(max_rel(lf[s].array("x", "y") - x0, ref))
        d_t.append(max_rel(tf[s].array("x", "y") - x0, ref))
    dl, dt_ = np.array(d_l), np.array(d_t)
    rows = len(cthermo) == len(lthermo) == len(tthermo)
    within = bool(same_steps and dl.size and (dl <= np.maximum(AGREEMENT_TOL, dt_)).all())
    energy: dict[str, float] = {}
    for col in ("pe", "ke"):
        if not rows:
            within = False
            energy[col] = math.inf
            continue
        el = _per_row_rel(lthermo[col], cthermo[col], cthermo[col])
        et = _per_row_rel(tthermo[col], cthermo[col], cthermo[col])
        energy[col] = float(el.max())
        energy[f"{col}_twin"] = float(et.max())
        within &= bool((el <= np.maximum(AGREEMENT_TOL, et)).all())

    def counts_equal(a, b) -> bool:
        return bool(len(a) == len(b) and (a["broken"].to_numpy() == b["broken"].to_numpy()).all()
                    and (a["intact"].to_numpy() == b["intact"].to_numpy()).all())

    bc = broken_from_data(case.data, read_data(culsm_dir / "final.data"))
    bl = broken_from_data(case.data, read_data(lammps_dir / "final.data"))
    bt = broken_from_data(case.data, read_data(twin_dir / "final.data"))
    strict = [s for s, d in zip(steps, dl) if d >= AGREEMENT_TOL]
    out = {
        "dump_steps_equal": same_steps, "positions": float(dl.max()) if dl.size else math.inf,
        "positions_twin": float(dt_.max()) if dt_.size else math.inf,
        "ratio_to_twin": float((dl / np.maximum(AGREEMENT_TOL, dt_)).max()) if dl.size else math.inf,
        "strict_until_step": (strict[0] if strict else steps[-1] if steps else 0),
        **energy,
        "counts_equal": counts_equal(cthermo, lthermo), "counts_equal_twin": counts_equal(cthermo, tthermo),
        "broken_sets_equal": bool(np.array_equal(bc, bl)), "broken_sets_equal_twin": bool(np.array_equal(bc, bt)),
    }
    # a discrete difference (a break one step apart) is allowed only where round-off alone makes one
    discrete = (out["counts_equal"] or not out["counts_equal_twin"]) and \
        (out["broken_sets_equal"] or not out["broken_sets_equal_twin"])
    out["agrees"] = bool(within and discrete)
    return out


def _judge_unstable(doc: dict[str, Any], out, cdir: Path, bad: list) -> dict[str, Any]:
    """An ``unstable`` case passes when the engine refused it before the first step (the sharp
    limit it names is below DT, no file written) or stopped it at a check naming the step and
    the particle after its DT warning."""
    sharp = parse_sharp_limit(out.message) if out.status == REFUSED else None
    if sharp is not None:
        doc["sharp_limit"] = {"dt_lo": sharp[0], "dt_hi": sharp[1], "iterations": sharp[2]}
        written = [str(p.relative_to(cdir)) for p in cdir.rglob("*") if p.is_file() and p.name != "in.culsm"]
        doc["written"] = written
        refused = f"DT {doc['dt']:g} " in out.message and sharp[0] < doc["dt"] and not written
        doc["verdict"] = "refused before the first step" if refused else "FAILED: refusal message or outputs wrong"
        doc["passed"] = refused and not bad
        return doc
    named = out.status == UNSTABLE and "step" in out.message and "particle id" in out.message
    doc["verdict"] = "stopped with the instability message" if named else (
        "FAILED: finished without stopping (silently wrong)" if out.status == OK else f"FAILED: {out.status}")
    doc["passed"] = named and doc["warned"] and not bad
    return doc


def run_case(case: Case, workdir: Path | str, *, caps: Capabilities, lammps_ranks: int = 1,
             neighbor: str = "paper4", threads: int = 1) -> dict[str, Any]:
    """Run one case with CuLSM (and, where it applies, its sensitivity twin and LAMMPS)."""
    from imagemech.lammps import run_lammps_scene

    workdir = Path(workdir)
    cdir = workdir / "culsm"
    out = run_scene(case.scene, cdir, binary=caps.binary, caps=caps, threads=threads, header=case.name)
    bad = nonfinite_outputs(cdir)
    doc: dict[str, Any] = {
        "case": case.name, "description": case.description, "expect": case.expect, "status": out.status,
        "natoms": case.data.natoms, "nbonds": case.data.nbonds, "dt": case.scene.dt, "steps": case.scene.steps,
        "message": out.message, "warned": any("exceeds the stability estimate" in w for w in out.warnings),
        "nonfinite": [dataclasses.asdict(b) for b in bad[:10]], "nonfinite_count": len(bad),
        "wall_s": out.wall_s, **case.info,
    }
    if case.expect == "unstable":
        return _judge_unstable(doc, out, cdir, bad)
    if out.status != OK or out.thermo is None:
        doc.update(verdict=f"FAILED: {out.status} {out.message}", passed=False)
        return doc
    tdir = workdir / "twin"
    twin = run_scene(sensitivity_twin(case, workdir), tdir, binary=caps.binary, caps=caps, threads=threads,
                     header=f"{case.name} sensitivity twin")
    if twin.status != OK or twin.thermo is None:
        doc.update(verdict=f"FAILED: sensitivity twin {twin.status} {twin.message}", passed=False)
        return doc
    ldir = workdir / "lammps"
    (ldir / "dumps").mkdir(parents=True, exist_ok=True)
    lres = run_lammps_scene(case.scene, ldir, nranks=lammps_ranks, neighbor=neighbor)  # type: ignore[arg-type]
    doc["lammps"] = {"ranks": lammps_ranks, "neighbor": neighbor, "version": lres.run.version,
                     "wall_s": lres.run.wall_s}
    cmp_doc = compare_runs(case, cdir, ldir, tdir, out.thermo, lres.thermo, twin.thermo)
    doc["agreement"] = cmp_doc
    own = case.check(cdir, case) if case.check else {"passed": True}
    doc["check"] = own
    doc["passed"] = bool(cmp_doc["agrees"] and own["passed"] and not bad)
    doc["verdict"] = ("ran, agrees with LAMMPS to round-off" if cmp_doc["agrees"] else "FAILED: differs from LAMMPS") + (
        "" if own["passed"] else "; FAILED its own check")
    return doc
