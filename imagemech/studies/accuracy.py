"""Run time against error: sweeps of dt, precision, backend, threads and output cadence.

For one reference scene (a :class:`~imagemech.scene.Scene` and its ``analysis`` mapping from
``scene.json``: clamp types, gauge length, width, axis, optional fit window):

* every time step is dt = tau / n for integers n, tau the thermo interval in time units, so
  all runs have thermo rows at the same times k tau and the same end time T (the scene's duration
  rounded down to a multiple of tau); dt values come from ``dt_fractions`` of the engine's own
  estimate (the number a user sees in its warning), from well below it to above 2/omega_max;
* the reference is float64 on the CPU at dt_ref = (smallest swept dt) / ``refinement``: with a
  second-order integrator its own error is refinement^-2 (1/64 for 8) of the finest swept run's,
  so the measured errors are those of the swept runs to within ~2%;
* errors against the reference (all relative, on the quantity's own scale):
    position      max |x - x_ref| / max |x_ref - x0| at t_pos = a fixed time before the reference's
                  first break (``position_fraction`` of it, a multiple of tau): the smooth regime
                  where the integrator's order shows
    energy        max |E - E_ref| / max |E_ref| over the thermo rows before the reference's first break
    peak_stress   |s_peak - s_peak_ref| / s_peak_ref (clamp-reaction stress over the whole run)
    modulus       |E - E_ref| / (2 K11 / sqrt 3), both fitted over the reference's window (the
                  all-stiff lattice's modulus as the scale: a fast-pulled specimen's fitted
                  modulus is partly a wave and can be near zero)
    jaccard       1 - J(broken springs at T, reference's), the crack-pattern disagreement
    first_break   |t_fb - t_fb_ref| / t_fb_ref (resolution tau / t_fb_ref, also reported)
* timings: ``repeats`` interleaved runs per variant, the median wall time of the engine process
  (what the user waits for) and of its time loop; the outputs of the first repeat are analysed,
  the others are only compared with it byte for byte (determinism).

A combination this build cannot run is a row with status ``unsupported`` or ``no GPU here`` and
no numbers; a run the engine stops is ``unstable`` (exit 3) with no numbers, and one it refuses
before the first step (DT above its sharp stability limit, exit 3) is ``refused by the engine``,
also with no numbers.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.analysis.fracture import broken_from_data, hausdorff, jaccard, midpoints
from imagemech.analysis.properties import youngs_modulus
from imagemech.io.datafile import read_data
from imagemech.io.dump import read_dump
from imagemech.pipeline.curves import curve_of, fit_window
from imagemech.scene import Dump, Scene, to_culsm_script
from imagemech.studies.engine import OK, Capabilities, engine_dt_estimate, run_script
from imagemech.studies.modes import omega_max
from imagemech.studies.timing import interleaved, load_average, median_of

METRICS = ("position", "energy", "peak_stress", "modulus", "jaccard", "first_break", "crack_distance")
TITLES = {"position": "position at t_pos", "energy": "total energy before the first break",
          "peak_stress": "peak stress", "modulus": "modulus", "jaccard": "crack pattern: 1 - Jaccard",
          "first_break": "time of first break", "crack_distance": "crack path: Hausdorff distance / r0"}
POSITION_DUMP = "position/dump.%d"
CADENCE_DUMP = "cadence/dump.%d"


@dataclass(frozen=True)
class Settings:
    thermo_time: float
    dt_fractions: tuple[float, ...]
    refinement: int = 8
    position_fraction: float = 0.5
    precisions: tuple[str, ...] = ("float64", "mixed")
    backends: tuple[str, ...] = ("cpu", "cuda")
    threads: tuple[int, ...] = (1, 2)
    cadences: Mapping[str, float | None] = field(default_factory=lambda: {"none": None})
    repeats: int = 3
    asymptotic_limit: float = 0.5   # slope fits use dt <= this x 2/omega_max

    def __post_init__(self) -> None:
        if not (self.thermo_time > 0 and self.dt_fractions and all(f > 0 for f in self.dt_fractions)):
            raise ValueError("accuracy: thermo_time and every dt fraction must be > 0")
        if self.refinement < 2 or self.repeats < 1 or not 0 < self.position_fraction < 1:
            raise ValueError("accuracy: refinement >= 2, repeats >= 1, 0 < position_fraction < 1")
        for name, every in self.cadences.items():
            if every is not None and abs(every / self.thermo_time - round(every / self.thermo_time)) > 1e-9:
                raise ValueError(f"accuracy: cadence {name}: {every} is not a multiple of thermo_time {self.thermo_time}")

    @property
    def base(self) -> tuple[str, str, int, str]:
        """(precision, backend, threads, cadence) of the runs the order fits and dt choice use."""
        return ("float64", "cpu", min(self.threads), next(iter(self.cadences)))


@dataclass(frozen=True)
class Variant:
    n: int              # steps per thermo interval: dt = thermo_time / n
    precision: str
    backend: str
    threads: int
    cadence: str

    @property
    def label(self) -> str:
        return f"n{self.n}_{self.precision}_{self.backend}_t{self.threads}_{self.cadence}"


def steps_per_interval(fractions: Sequence[float], dt_estimate: float, thermo_time: float) -> list[int]:
    """n = round(tau / (f dt_est)) per fraction, at least 1, distinct, coarsest dt first."""
    ns = {max(1, int(round(thermo_time / (f * dt_estimate)))) for f in fractions}
    return sorted(ns)


# --- metrics (pure functions of the outputs) ----------------------------------------------------

def position_error(x: np.ndarray, x_ref: np.ndarray, x0: np.ndarray) -> float:
    scale = float(np.abs(x_ref - x0).max())
    return float(np.abs(x - x_ref).max()) / scale if scale > 0 else float("nan")


def first_break_time(thermo: pd.DataFrame, dt: float) -> float:
    """Time of the first thermo row with more broken springs than at step 0 (NaN: none broke)."""
    b = thermo["broken"].to_numpy()
    hit = np.flatnonzero(b > b[0])
    return float(thermo["step"].iloc[hit[0]] * dt) if hit.size else float("nan")


def aligned(thermo: pd.DataFrame, n: int) -> pd.DataFrame:
    """The thermo rows at multiples of n steps (of tau), indexed by k = step / n."""
    steps = thermo["step"].to_numpy()
    sel = steps % n == 0
    out = thermo[sel]
    return out.set_index(pd.Index(steps[sel] // n, name="k"))


def energy_error(th: pd.DataFrame, th_ref: pd.DataFrame, k_max: int) -> float:
    """max |E - E_ref| / max |E_ref| over the common rows with k < k_max (both aligned)."""
    common = th.index.intersection(th_ref.index)
    common = common[common < k_max]
    if len(common) < 2:
        return float("nan")
    e, r = th.loc[common, "etotal"].to_numpy(), th_ref.loc[common, "etotal"].to_numpy()
    scale = float(np.abs(r).max())
    return float(np.abs(e - r).max() / scale) if scale > 0 else float("nan")


def modulus_scale(analysis: Mapping[str, Any], ref: "Reference") -> float:
    """The modulus errors' scale: 2 K11 / sqrt(3), the all-stiff lattice's modulus, where the scene
    has one (a fast-pulled specimen's fitted modulus can be near zero: a wave, not a stiffness),
    else |E_ref|."""
    k11 = analysis.get("k11")
    return 2.0 * float(k11) / math.sqrt(3.0) if k11 else abs(ref.modulus)


def relative(value: float, ref: float) -> float:
    return abs(value - ref) / abs(ref) if ref and math.isfinite(ref) and math.isfinite(value) else float("nan")


@dataclass(frozen=True)
class Reference:
    """What every run is compared with."""

    n: int
    dt: float
    thermo: pd.DataFrame           # aligned
    x_pos: np.ndarray              # positions at t_pos
    k_pos: int                     # t_pos = k_pos tau
    k_break: int                   # first break at k_break tau (rows before it are pre-break)
    first_break: float
    peak_stress: float
    modulus: float
    window: tuple[float, float]
    broken: np.ndarray
    wall_s: float


def _curve_numbers(thermo: pd.DataFrame, analysis: Mapping[str, Any], window: tuple[float, float] | None):
    curve = curve_of(thermo.reset_index(drop=True), analysis)
    if window is None:
        window = fit_window(curve, thermo.reset_index(drop=True), analysis)
    try:
        modulus = youngs_modulus(curve, window)[0]
    except ValueError:
        modulus = float("nan")
    return float(np.max(curve.stress)), modulus, window


# --- runs ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TimeGrid:
    """The times every run of a scene shares, in units of tau."""

    tau: float
    k_end: int                         # the run ends at k_end tau
    k_pos: int | None = None           # positions compared at k_pos tau
    window: tuple[int, int] | None = None   # thermo every step for k_lo tau <= t < k_hi tau


def segmented_script(base: Scene, n: int, grid: TimeGrid, cadence_every: float | None,
                     header: str) -> tuple[str, list[str], list[str]]:
    """(script, thermo files, dump patterns) of the base scene at dt = tau / n: thermo every tau,
    every step inside the first-break window, positions every t_pos, cadence dumps, final data."""
    dt = grid.tau / n
    dumps = []
    if grid.k_pos:
        dumps.append(Dump(POSITION_DUMP, n * grid.k_pos, ("id", "type", "x", "y")))
    if cadence_every is not None:
        dumps.append(Dump(CADENCE_DUMP, n * int(round(cadence_every / grid.tau)), ("id", "type", "x", "y", "vx", "vy")))
    head = dataclasses.replace(base, dt=dt, steps=0, thermo_every=0, dumps=tuple(dumps), halt_failure=None,
                               write_data=None)
    lines = to_culsm_script(head, header=header).rstrip("\n").splitlines()
    if not lines[-1].startswith("run "):
        raise AssertionError("to_culsm_script no longer ends with the run command")
    lines = lines[:-1]
    bounds = [(0, grid.k_end, n)]
    if grid.window is not None:
        lo, hi = max(0, grid.window[0]), min(grid.k_end, grid.window[1])
        bounds = [(0, lo, n), (lo, hi, 1), (hi, grid.k_end, n)]
    files = []
    for a, b, every in bounds:
        if b <= a:
            continue
        files.append(f"thermo{len(files)}.csv")
        lines += [f"thermo {every} {files[-1]}", f"run {dt!r} {(b - a) * n}"]
    lines.append("write_data final.data")
    return "\n".join(lines) + "\n", files, [d.pattern for d in dumps]


def _positions(folder: Path, step: int) -> np.ndarray:
    return read_dump(folder / POSITION_DUMP.replace("%d", str(step)))[0].array("x", "y")


def _run(base: Scene, n: int, grid: TimeGrid, cadence_every: float | None, folder: Path, caps: Capabilities, *,
         backend: str = "cpu", threads: int = 1, precision: str = "float64", header: str = ""):
    script, files, patterns = segmented_script(base, n, grid, cadence_every, header)
    return run_script(script, folder, thermo_files=files, dump_patterns=patterns, binary=caps.binary, caps=caps,
                      backend=backend, threads=threads, precision=precision)


def reference_run(base: Scene, analysis: Mapping[str, Any], settings: Settings, n_ref: int, k_end: int,
                  workdir: Path, caps: Capabilities, threads: int) -> tuple[Reference, TimeGrid]:
    """The converged run, in two passes: the whole run (thermo every tau, the final crack), then
    again up to its first break with thermo every step over the interval that holds it (the first
    break to one reference step) and the positions at t_pos. Returns it with the scene's time grid."""
    tau = settings.thermo_time
    whole = _run(base, n_ref, TimeGrid(tau, k_end), None, workdir / "whole", caps, threads=threads,
                 header="accuracy reference")
    if not whole.ok or whole.thermo is None:
        raise RuntimeError(f"{workdir}: the reference run did not finish: {whole.status} {whole.message}")
    th = aligned(whole.thermo, n_ref)
    dt = tau / n_ref
    t_coarse = first_break_time(whole.thermo, dt)
    if math.isfinite(t_coarse):
        k_break = int(round(t_coarse / tau))        # the break happened in ((k_break - 1) tau, k_break tau]
        k_pos = max(1, int(math.floor(settings.position_fraction * (k_break - 1))))
        part = _run(base, n_ref, TimeGrid(tau, k_break, k_pos, (k_break - 1, k_break)), None, workdir / "first_break",
                    caps, threads=threads, header="accuracy reference, first break")
        if not part.ok or part.thermo is None:
            raise RuntimeError(f"{workdir}: the reference's first-break pass failed: {part.status} {part.message}")
        t_fb = first_break_time(part.thermo, dt)
        x_pos = _positions(workdir / "first_break", k_pos * n_ref)
        grid = TimeGrid(tau, k_end, k_pos, (k_break - 2, k_break + 2))
    else:  # nothing breaks: positions at position_fraction of the run, no first-break window
        k_break, t_fb = k_end + 1, float("nan")
        k_pos = max(1, int(math.floor(settings.position_fraction * k_end)))
        part = _run(base, n_ref, TimeGrid(tau, k_pos, k_pos), None, workdir / "first_break", caps, threads=threads,
                    header="accuracy reference, positions")
        x_pos = _positions(workdir / "first_break", k_pos * n_ref)
        grid = TimeGrid(tau, k_end, k_pos, None)
    peak, modulus, window = _curve_numbers(th, analysis, tuple(analysis["fit_window"]) if analysis.get("fit_window") else None)
    data0 = read_data(base.data_file)
    broken = broken_from_data(data0, read_data(workdir / "whole" / "final.data"))
    wall = whole.wall_s
    for sub in ("whole", "first_break"):
        shutil.rmtree(workdir / sub / "position", ignore_errors=True)
    ref = Reference(n_ref, dt, th, x_pos, k_pos, k_break, t_fb, peak, modulus, window, broken, wall)
    return ref, grid


def metrics(run_dir: Path, thermo: pd.DataFrame, variant: Variant, ref: Reference, grid: TimeGrid,
            analysis: Mapping[str, Any], x0: np.ndarray, data0) -> dict[str, float]:
    th = aligned(thermo, variant.n)
    dt = grid.tau / variant.n
    peak, modulus, _ = _curve_numbers(th, analysis, ref.window)
    broken = broken_from_data(data0, read_data(run_dir / "final.data"))
    t_fb = first_break_time(thermo, dt)
    fine = grid.window is not None and grid.window[0] * grid.tau < t_fb <= grid.window[1] * grid.tau
    r0 = float(np.median(data0.bond_lengths()))
    return {
        "position": position_error(_positions(run_dir, (ref.k_pos or 1) * variant.n), ref.x_pos, x0),
        "energy": energy_error(th, ref.thermo, ref.k_break),
        "peak_stress": relative(peak, ref.peak_stress),
        "modulus": abs(modulus - ref.modulus) / modulus_scale(analysis, ref) if math.isfinite(modulus) else float("nan"),
        "jaccard": 1.0 - jaccard(broken, ref.broken),
        "first_break": relative(t_fb, ref.first_break),
        "first_break_time": t_fb,
        "first_break_resolution": (dt if fine else grid.tau) / ref.first_break if math.isfinite(ref.first_break) else float("nan"),
        "crack_distance": hausdorff(midpoints(data0, broken), midpoints(data0, ref.broken)) / r0,
        "broken_final": int(broken.sum()),
    }


def variants(settings: Settings, ns: Sequence[int]) -> list[Variant]:
    return [Variant(n, p, b, t, c) for n, p, b, t, c in itertools.product(
        ns, settings.precisions, settings.backends, settings.threads, settings.cadences)]


def accuracy_scene(base: Scene, analysis: Mapping[str, Any], settings: Settings, workdir: Path | str, *,
                   caps: Capabilities, keep_runs: bool = False) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The whole sweep for one scene: one row per variant, and the scene's meta data."""
    workdir = Path(workdir)
    data0 = read_data(base.data_file)
    x0 = data0.x[:, :2]
    dt_est = engine_dt_estimate(base, workdir / "estimate", binary=caps.binary)
    spectrum = omega_max(data0, base)
    tau = settings.thermo_time
    k_end = int(math.floor(base.steps * base.dt / tau + 1e-9))
    if k_end < 4:
        raise ValueError(f"{analysis.get('name')}: duration {base.steps * base.dt} holds fewer than 4 thermo intervals {tau}")
    ns = steps_per_interval(settings.dt_fractions, dt_est, tau)
    n_ref = max(ns) * settings.refinement
    # one thread: the same bits as any count, and no OpenMP barrier stalls on a loaded machine
    ref, grid = reference_run(base, analysis, settings, n_ref, k_end, workdir / "reference", caps, min(settings.threads))

    todo = variants(settings, ns)
    runnable = [v for v in todo if caps.unavailable(v.backend, v.precision) is None]
    load_before = load_average()

    def one(v: Variant, r: int):
        folder = workdir / "runs" / v.label / f"r{r}"
        out = _run(base, v.n, grid, settings.cadences[v.cadence], folder, caps, backend=v.backend, threads=v.threads,
                   precision=v.precision, header=f"accuracy {v.label} repeat {r}")
        same = None
        if r > 0:
            first = workdir / "runs" / v.label / "r0" / "final.data"
            mine = folder / "final.data"
            same = bool(first.is_file() and mine.is_file() and first.read_bytes() == mine.read_bytes())
            shutil.rmtree(folder, ignore_errors=True)
        return out, same

    results = interleaved(runnable, one, settings.repeats)
    load_after = load_average()
    rows = []
    for v in todo:
        dt = tau / v.n
        row: dict[str, Any] = {
            "scene": analysis.get("name", base.data_file.stem), "natoms": data0.natoms, "variant": v.label,
            "n": v.n, "dt": dt, "dt_over_estimate": dt / dt_est, "dt_over_critical": dt / spectrum.dt_critical,
            "precision": v.precision, "backend": v.backend, "threads": v.threads, "cadence": v.cadence,
        }
        reason = caps.unavailable(v.backend, v.precision)
        if reason is not None:
            rows.append({**row, "status": reason})
            continue
        outs = results[v]
        first, _ = outs[0]
        walls = median_of([o.wall_s for o, _ in outs])
        loops = median_of([o.loop_s for o, _ in outs])
        cpus = median_of([o.cpu_s for o, _ in outs])
        row.update(status=first.status, message=first.message, wall_s=walls.median_s, wall_spread=walls.spread,
                   loop_s=loops.median_s, cpu_s=cpus.median_s, repeats=len(outs), warned=bool(first.warnings),
                   deterministic=all(s for _, s in outs[1:]) if first.ok else None)
        if first.ok and first.thermo is not None:
            row.update(metrics(first.workdir, first.thermo, v, ref, grid, analysis, x0, data0))
        rows.append(row)
        if not keep_runs:
            shutil.rmtree(first.workdir, ignore_errors=True)
    meta = {
        "scene": analysis.get("name"), "natoms": data0.natoms, "nbonds": data0.nbonds,
        "dt_engine_estimate": dt_est, "dt_critical_eigsh": spectrum.dt_critical, "scene_dt": base.dt,
        "thermo_time": tau, "duration": k_end * tau, "reference_dt": ref.dt, "reference_wall_s": ref.wall_s,
        "t_position": ref.k_pos * tau, "first_break_reference": ref.first_break,
        "first_break_window": [w * tau for w in grid.window] if grid.window else None, "fit_window": list(ref.window),
        "peak_stress_reference": ref.peak_stress, "modulus_reference": ref.modulus,
        "modulus_scale": modulus_scale(analysis, ref),
        "broken_reference": int(ref.broken.sum()), "load_average": [load_before, load_after],
        "capabilities": {"version": caps.version, "backends": list(caps.backends), "cuda_devices": caps.cuda_devices,
                         "precisions": dict(caps.precisions)},
    }
    return pd.DataFrame(rows), meta


# --- analysis of the table ----------------------------------------------------------------------

def base_rows(df: pd.DataFrame, settings: Settings) -> pd.DataFrame:
    p, b, t, c = settings.base
    sel = (df["precision"] == p) & (df["backend"] == b) & (df["threads"] == t) & (df["cadence"] == c)
    return df[sel & (df["status"] == OK)]


@dataclass(frozen=True)
class OrderFit:
    slope: float
    r2: float
    points: int


def order_of_accuracy(df: pd.DataFrame, metric: str, limit: float, floor: float = 1e-13) -> OrderFit:
    """Least-squares slope of log(error) against log(dt) over the rows with dt <= limit x 2/omega_max
    and errors above ``floor`` (round-off level)."""
    d = df[(df["dt_over_critical"] <= limit) & (df[metric] > floor)]
    d = d[np.isfinite(d[metric])] if len(d) else d
    if len(d) < 3:
        return OrderFit(float("nan"), float("nan"), len(d))
    x, y = np.log(d["dt"].to_numpy()), np.log(d[metric].to_numpy())
    slope, icpt = np.polyfit(x, y, 1)
    resid = y - (slope * x + icpt)
    ss = float(np.sum((y - y.mean()) ** 2))
    return OrderFit(float(slope), 1.0 - float(np.sum(resid**2)) / ss if ss > 0 else 1.0, len(d))


def pareto_front(df: pd.DataFrame, metric: str, time: str = "wall_s") -> pd.DataFrame:
    """Rows not dominated in (time, error): no other row is at least as fast and as accurate and
    strictly better in one. Sorted by time."""
    d = df[np.isfinite(df[time]) & np.isfinite(df[metric])].sort_values([time, metric])
    keep, best = [], math.inf
    for idx, err in zip(d.index, d[metric]):
        if err < best:
            keep.append(idx)
            best = err
    return d.loc[keep]


def largest_dt_within(df: pd.DataFrame, targets: Mapping[str, float]) -> pd.Series | None:
    """The base row with the largest dt such that it and every smaller dt meet all targets."""
    d = df.sort_values("dt")
    best = None
    for _, r in d.iterrows():
        if all(np.isfinite(r[m]) and r[m] <= tol for m, tol in targets.items() if m in r):
            best = r
        else:
            break
    return best


def precision_recommendation(df: pd.DataFrame, dt_fraction: float | None,
                             targets: Mapping[str, float]) -> dict[str, str]:
    """Mixed where, up to the recommended dt (``dt_fraction`` of the estimate), it meets every
    target and is faster; the reason gives mixed's largest departure from float64 at equal
    settings, which is what precision changes (the errors against the reference are the dt's)."""
    ok = df[df["status"] == OK]
    keys = ["scene", "dt", "backend", "threads", "cadence"]
    pair = ok[ok["precision"] == "float64"].merge(ok[ok["precision"] == "mixed"], on=keys,
                                                    suffixes=("_f64", "_mixed"))
    t64, tmx = pair["wall_s_f64"].median(), pair["wall_s_mixed"].median()
    departure = max((float((pair[f"{m}_mixed"] - pair[f"{m}_f64"]).abs().max()) for m in targets), default=np.nan)
    upto = pair if dt_fraction is None else pair[pair["dt_over_estimate_f64"] <= dt_fraction * (1 + 1e-9)]
    meets = dt_fraction is not None and not upto.empty and all(
        bool((np.isfinite(upto[f"{m}_mixed"]) & (upto[f"{m}_mixed"] <= tol)).all()) for m, tol in targets.items())
    where = "up to the recommended dt" if dt_fraction is not None else "(no dt meets the targets)"
    return {"setting": "precision", "value": "mixed" if (meets and tmx < t64) else "float64",
            "reason": f"median wall at equal settings: float64 {t64:.3g} s, mixed {tmx:.3g} s; mixed "
                      f"{'meets' if meets else 'misses'} the targets {where}; its errors differ from "
                      f"float64's by at most {departure:.2g} (absolute, any metric, any swept setting)"}


def backend_recommendation(df: pd.DataFrame, settings: Settings, dt_fraction: float | None) -> dict[str, str]:
    """Per scene, the faster backend at the recommended dt (the largest swept dt within
    ``dt_fraction`` of the estimate; all of them when none is recommended), float64, one thread,
    the base cadence; the reason names the machine of each timing (``machine`` column, where rows
    recorded on a GPU machine stand beside this machine's)."""
    _, _, t_base, c_base = settings.base
    ok = df[(df["status"] == OK) & (df["precision"] == "float64") & (df["threads"] == t_base) & (df["cadence"] == c_base)]
    if dt_fraction is not None:
        ok = ok[ok["dt_over_estimate"] <= dt_fraction * (1 + 1e-9)]
    picks, parts = {}, []
    for scene, g in ok.groupby("scene"):
        g = g[g["dt"] == g["dt"].max()] if dt_fraction is not None else g
        backends = dict(tuple(g.groupby("backend")))
        if len(backends) < 2:
            continue
        walls = {b: float(gb["wall_s"].median()) for b, gb in backends.items()}
        picks[scene] = min(walls, key=walls.__getitem__)
        parts.append(f"{scene} ({int(g['natoms'].iloc[0])} particles): " + ", ".join(
            f"{b} {walls[b]:.3g} s" + (f" on {gb['machine'].iloc[0]}" if "machine" in gb else "")
            for b, gb in sorted(backends.items())) + f" -> {picks[scene]}")
    if not picks:
        return {"setting": "backend", "value": "cpu", "reason": "no scene has finished runs on both backends"}
    value = next(iter(picks.values())) if len(set(picks.values())) == 1 else \
        "by scene: " + ", ".join(f"{s} {b}" for s, b in picks.items())
    at = "at the recommended dt" if dt_fraction is not None else "over the swept dt"
    return {"setting": "backend", "value": value,
            "reason": f"median wall time {at} (float64, {t_base} thread, cadence {c_base}); both backends give the "
                      "same errors (the same discrete trajectory): " + "; ".join(parts)}


def recommendations(df: pd.DataFrame, meta: Sequence[Mapping[str, Any]], settings: Settings,
                    targets: Mapping[str, float]) -> pd.DataFrame:
    """One row per setting (dt, precision, backend, threads, output cadence) with the reason."""
    rows = []
    base = base_rows(df, settings)
    fractions, parts = [], []
    for m in meta:
        r = largest_dt_within(base[base["scene"] == m["scene"]], targets)
        if r is None:
            parts.append(f"{m['scene']}: no swept dt meets every target")
            continue
        fractions.append(float(r["dt_over_estimate"]))
        parts.append(f"{m['scene']}: dt = {r['dt']:.4g} ({r['dt_over_estimate']:.3g} x estimate, "
                     f"{r['dt_over_critical']:.3g} x 2/omega_max, {r['wall_s']:.3g} s)")
    tgt = ", ".join(f"{k} <= {v:g}" for k, v in targets.items())
    if fractions:
        rows.append({"setting": "dt", "value": f"{min(fractions):.3g} x the engine's estimate",
                     "reason": f"largest swept dt meeting every target ({tgt}) on every reference scene, "
                               f"with all smaller dt meeting them too; " + "; ".join(parts)})
    else:
        rows.append({"setting": "dt", "value": "none of the swept values",
                     "reason": f"no swept dt met every target ({tgt}): " + "; ".join(parts)})
    status = df[df["backend"] == "cpu"].groupby("precision")["status"].agg(lambda s: ", ".join(sorted(set(s))))
    mixed = status.get("mixed", "not swept")
    if "ok" in str(mixed):
        rows.append(precision_recommendation(df, min(fractions) if fractions else None, targets))
    else:
        rows.append({"setting": "precision", "value": "float64",
                     "reason": f"the only precision this build runs (mixed: {mixed})"})
    cuda = df[df["backend"] == "cuda"]
    if (cuda["status"] == OK).any():
        rows.append(backend_recommendation(df, settings, min(fractions) if fractions else None))
    else:
        rows.append({"setting": "backend", "value": "cpu",
                     "reason": ("cuda: " + ", ".join(sorted(set(cuda["status"]))) + " (culsm --version lists no CUDA device)")
                     if len(cuda) else "cuda not swept"})
    ok = df[(df["status"] == OK) & (df["backend"] == "cpu") & (df["precision"] == "float64")]
    _, _, t_base, c_base = settings.base
    loads = [x for m in meta for x in m.get("load_average", []) if x == x]
    load = (f" Timed at a load average of {min(loads):.1f} to {max(loads):.1f} on {os.cpu_count()} cores: where it "
            "exceeds the cores left beside the threads timed, multi-thread times show the machine, not the engine."
            if loads else "")
    parts = []
    for scene, g in ok[ok["cadence"] == c_base].groupby("scene"):
        per = g.groupby("threads")["wall_s"].sum()
        best = int(per.idxmin())
        parts.append(f"{scene} ({int(g['natoms'].iloc[0])} particles): "
                     + ", ".join(f"{t} thread(s) {s:.3g} s" for t, s in per.items()) + f" -> {best}")
    if parts:
        rows.append({"setting": "threads", "value": "see reason (by scene size)",
                     "reason": f"total wall time of the dt sweep per thread count (cadence {c_base}); results are "
                               "bitwise identical across thread counts (deterministic column); " + "; ".join(parts)
                               + "." + load})
    parts = []
    for scene, g in ok[ok["threads"] == t_base].groupby("scene"):
        per = g.groupby("cadence")["wall_s"].sum()
        if len(per) > 1:
            lo = per.min()
            parts.append(f"{scene}: " + ", ".join(f"{c} +{100 * (s / lo - 1):.0f}%" for c, s in per.items()))
    if parts:
        rows.append({"setting": "output cadence", "value": "only the outputs the analysis needs",
                     "reason": f"extra wall time of each cadence against the cheapest ({t_base} thread; outputs do "
                               "not change the trajectory): " + "; ".join(parts) + "." + load})
    return pd.DataFrame(rows)


# --- figures ------------------------------------------------------------------------------------

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def convergence_figure(df: pd.DataFrame, meta: Sequence[Mapping[str, Any]], settings: Settings, path: str) -> None:
    """Error against dt (base variants) per metric, with the dt^2 slope, the engine's estimate and
    2/omega_max marked."""
    plt = _plt()
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5))
    axes[-1, -1].axis("off")
    base = base_rows(df, settings)
    for ax, metric in zip(axes.ravel(), METRICS):
        for k, (scene, g) in enumerate(base.groupby("scene")):
            g = g.sort_values("dt")
            y = g[metric].where(g[metric] > 0)
            ax.loglog(g["dt_over_critical"], y, "o-", color=f"C{k}", label=scene, ms=4)
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        for k, m in enumerate(meta):
            ax.axvline(m["dt_engine_estimate"] / m["dt_critical_eigsh"], color=f"C{k}", lw=0.7, ls=":")
        lo = base["dt_over_critical"].min()
        if metric in ("position", "energy") and np.isfinite(lo):
            x = np.array([lo, 0.3])
            y0 = base[base["dt_over_critical"] == lo][metric].min()
            if np.isfinite(y0) and y0 > 0:
                ax.loglog(x, y0 * (x / lo) ** 2, color="0.5", lw=0.8, label="slope 2")
        ax.set_title(TITLES[metric], fontsize=9)
        ax.set_xlabel("dt / (2/omega_max)", fontsize=8)
        ax.set_ylabel("r0" if metric == "crack_distance" else "relative error", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Error against the time step (float64, CPU; dashed: 2/omega_max, dotted: the engine's "
                 "estimate per scene)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pareto_figure(df: pd.DataFrame, path: str) -> None:
    """Median wall time against each error for every run that finished; Pareto fronts as lines."""
    plt = _plt()
    ok = df[df["status"] == OK]
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5))
    axes[-1, -1].axis("off")
    marker = {1: "o", 2: "s", 4: "^", 8: "D"}
    for ax, metric in zip(axes.ravel(), METRICS):
        for k, (scene, g) in enumerate(ok.groupby("scene")):
            g = g[g[metric] > 0]
            for (b, t), gt in g.groupby(["backend", "threads"]):
                ax.loglog(gt["wall_s"], gt[metric], "*" if b == "cuda" else marker.get(int(t), "x"), color=f"C{k}", ms=4,
                          alpha=0.6, ls="none",
                          label=(f"{scene}, " + ("cuda" if b == "cuda" else f"{t} thr")) if metric == METRICS[0] else None)
            front = pareto_front(g, metric)
            ax.loglog(front["wall_s"], front[metric], "-", color=f"C{k}", lw=1.2)
        ax.set_title(TITLES[metric], fontsize=9)
        ax.set_xlabel("median wall time (s)", fontsize=8)
        ax.set_ylabel("r0" if metric == "crack_distance" else "relative error", fontsize=8)
    axes[0, 0].legend(fontsize=6)
    hosts = sorted(set(ok["machine"])) if "machine" in ok else []
    fig.suptitle("Run time against error: every configuration that ran; lines are the Pareto fronts"
                 + (f" (timed on: {'; '.join(hosts)})" if len(hosts) > 1 else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
