"""Rate independence: dynamic loading at falling strain rates against the quasi-static curve.

Specimen. A small edge-notched composite plate (:func:`imagemech.studies.griffith.build_plate`:
rows along x, grips = bottom and top rows, held along y and free along x): soft discs (phase 2)
in a stiff matrix (phase 1), springs ``leb`` with R0 = a and RC = a (1 + eps_c) per phase pair,
masses 1, an edge crack of ``notch`` x W from the left edge on the middle row line.

Protocols. Quasi-static: ``quasistatic`` (each increment relaxed with FIRE, breaks resolved one
at a time at fixed grips, ``break one``) to ``final_strain``. Dynamic: ``run`` with the top grip
at constant velocity rate x H from rest, light viscous damping ``damp GAMMA`` on every particle,
dt = ``dt_fraction`` x the engine's stability estimate, one run per strain rate. All stop at
``halt failure`` (the mean grip reaction below ``halt`` of its peak) or at ``final_strain``.

Measured on every curve (strain = top grip displacement / H, stress = mean of the two grips'
reaction magnitudes / W: the mean cancels, to first order, the share of the grips' reactions that
accelerates or drags the specimen): the modulus (least-squares slope over ``fit_window`` x the
quasi-static peak strain) and the peak stress, each relative to the quasi-static one. The
dynamic stress differs from the quasi-static one by the wave (the grip's step in velocity sends
a stress front of impedance x velocity, ringing with period 2 H / c), inertia and the damping
drag (both ~ rate), so the differences should fall with the rate; ``transits`` (the time to the
peak in units of H / c_l, c_l the matrix's longitudinal wave speed) says how many wave crossings
the loading spans.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.io.datafile import write_data
from imagemech.scene import Clamp, QuasiStatic, Scene, Spring
from imagemech.studies import griffith, lattices
from imagemech.studies.engine import Capabilities, engine_dt_estimate, run_scene

QUASISTATIC = "quasistatic"
CURVE_COLUMNS = ("protocol", "step", "strain", "stress", "displacement", "pe", "broken")


@dataclass(frozen=True)
class RateSettings:
    nx: int = 40
    aspect: float = 1.0               # H / W
    a: float = 1.0
    notch: float = 0.25               # edge crack depth / W
    inclusion_radius: float = 3.0     # in a
    inclusion_fraction: float = 0.2   # area fraction of the discs (random sequential, non-overlapping)
    seed: int = 1
    springs: Mapping[str, Mapping[str, float]] = field(default_factory=lambda: {
        "1-1": {"k": 1.0, "eps_c": 0.01}, "1-2": {"k": 0.3, "eps_c": 0.02}, "2-2": {"k": 0.1, "eps_c": 0.05}})
    damping: float = 0.01
    dt_fraction: float = 0.1          # of the engine's stability estimate (Gershgorin 2/omega_max)
    rates: Sequence[float] = (1e-4, 1e-5, 1e-6)
    final_strain: float = 0.012
    halt: float = 0.2
    thermo_rows: int = 2000           # dynamic thermo rows up to final_strain
    increments: int = 2400            # quasi-static increments up to final_strain
    ftol_fraction: float = 1e-5       # FTOL = this x the smallest breaking force K (RC - R0)
    maxiter: int = 200000
    fit_window: Sequence[float] = (0.1, 0.5)

    @property
    def ny(self) -> int:
        return griffith.ny_for(self.nx, self.aspect, self.a)

    def spring_types(self) -> dict[int, Spring]:
        out = {}
        for key, s in self.springs.items():
            p, q = int(key[0]), int(key[2])
            out[lattices.pair_type(p, q, 2)] = Spring("leb", float(s["k"]), self.a, self.a * (1.0 + float(s["eps_c"])))
        missing = {1, 2, 3} - set(out)
        if missing:
            raise ValueError(f"rate specimen: springs for every phase pair needed, missing types {sorted(missing)}")
        return out

    @property
    def ftol(self) -> float:
        return self.ftol_fraction * min(s.k * (s.rc - s.r0) for s in self.spring_types().values())  # type: ignore[operator]

    @property
    def wave_speed(self) -> float:
        """Longitudinal wave speed of the matrix: sqrt((lambda + 2 mu) / rho), lambda = mu =
        sqrt(3) K / 4, rho = m / (sqrt(3)/2 a^2)."""
        k = float(self.springs["1-1"]["k"])
        return math.sqrt((3.0 * math.sqrt(3.0) * k / 4.0) / (1.0 / (math.sqrt(3.0) / 2.0 * self.a**2)))


def settings_of(section: Mapping[str, Any]) -> RateSettings:
    keys = RateSettings.__dataclass_fields__
    vals = {k: v for k, v in section.items() if k in keys}
    for k in ("rates", "fit_window"):
        if k in vals:
            vals[k] = tuple(float(x) for x in vals[k])
    return RateSettings(**vals)


def disc_centres(width: float, height: float, radius: float, fraction: float, seed: int,
                 attempts: int = 20000) -> np.ndarray:
    """Non-overlapping discs (gap >= 1 between rims) placed at random until their area reaches
    ``fraction`` of width x height; kept one radius clear of the grips."""
    rng = np.random.default_rng(seed)
    target = fraction * width * height / (math.pi * radius**2)
    centres: list[tuple[float, float]] = []
    for _ in range(attempts):
        if len(centres) >= target:
            break
        x = rng.uniform(0.0, width)
        y = rng.uniform(2.0 * radius, height - 2.0 * radius)
        if all((x - cx) ** 2 + (y - cy) ** 2 >= (2.0 * radius + 1.0) ** 2 for cx, cy in centres):
            centres.append((x, y))
    return np.array(centres, dtype=float).reshape(-1, 2)


def specimen(st: RateSettings) -> griffith.Plate:
    spec0 = griffith.PlateSpec(nx=st.nx, ny=st.ny, a=st.a)
    centres = disc_centres(spec0.width, spec0.height, st.inclusion_radius, st.inclusion_fraction, st.seed)

    def phase(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        inside = np.zeros_like(x, dtype=bool)
        for cx, cy in centres:
            inside |= (x - cx) ** 2 + (y - cy) ** 2 <= st.inclusion_radius**2
        return np.where(inside, 2, 1)

    n = max(1, int(round(2.0 * st.notch * spec0.width / st.a)))
    spec = dataclasses.replace(spec0, crack_springs=n, edge=True, n_phases=2, phase_of=phase)
    return griffith.build_plate(spec, title="rate study: notched composite")


def protocol_name(rate: float | None) -> str:
    return QUASISTATIC if rate is None else f"rate{rate:.0e}"


def protocols(section: Mapping[str, Any]) -> list[str]:
    return [QUASISTATIC] + [protocol_name(float(r)) for r in section["rates"]]


def parse_protocol(name: str) -> float | None:
    return None if name == QUASISTATIC else float(name[len("rate"):])


def run_protocol(st: RateSettings, name: str, workdir: Path | str, *, caps: Capabilities,
                 threads: int = 1) -> tuple[dict[str, Any], pd.DataFrame]:
    """One run of the specimen: ``quasistatic`` or ``rate<r>``; its row and its curve."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    plate = specimen(st)
    spec = plate.spec
    path = write_data(workdir / "specimen.data", plate.data)
    springs = st.spring_types()
    rate = parse_protocol(name)
    final_u = st.final_strain * spec.height
    row: dict[str, Any] = {"protocol": name, "rate": rate, "particles": plate.data.natoms,
                           "springs": plate.data.nbonds, "notch_springs": len(plate.removed),
                           "inclusion_particles": int((plate.data.types == 2).sum()), "width": spec.width,
                           "height": spec.height, "damping": None, "dt": None}
    if rate is None:
        clamps = (Clamp(spec.bottom_type, (None, 0.0, 0.0)), Clamp(spec.top_type, (None, 1.0, 0.0)))
        qs = QuasiStatic(dload=final_u / st.increments, increments=st.increments, ftol=st.ftol, maxiter=st.maxiter,
                         policy="one")
        scene = Scene(data_file=path, springs=springs, dt=1.0, steps=0, clamps=clamps, thermo_every=1,
                      halt_failure=st.halt, quasistatic=qs)
        row.update(dload=final_u / st.increments, ftol=st.ftol)
    else:
        v = rate * spec.height
        clamps = (Clamp(spec.bottom_type, (None, 0.0, 0.0)), Clamp(spec.top_type, (None, v, 0.0)))
        probe_scene = Scene(data_file=path, springs=springs, dt=1.0, steps=0, clamps=clamps)
        estimate = engine_dt_estimate(probe_scene, workdir / "estimate", binary=caps.binary)
        dt = st.dt_fraction * estimate
        steps = int(math.ceil(final_u / (v * dt)))
        every = max(1, steps // st.thermo_rows)
        scene = Scene(data_file=path, springs=springs, dt=dt, steps=steps, clamps=clamps, damping=st.damping,
                      thermo_every=every, halt_failure=st.halt)
        row.update(damping=st.damping, dt=dt, dt_estimate=estimate, steps=steps, thermo_every=every, velocity=v)
    out = run_scene(scene, workdir / "run", binary=caps.binary, caps=caps, threads=threads, header=f"rate study {name}")
    row.update(status=out.status, wall_s=out.wall_s, message=out.message)
    if not out.ok or out.thermo is None:
        return row, pd.DataFrame()
    cv = griffith.curve(out.thermo, spec)
    cv.insert(0, "protocol", name)
    k = int(cv["stress"].to_numpy().argmax())
    row.update(peak_stress=float(cv["stress"].iloc[k]), peak_strain=float(cv["strain"].iloc[k]),
               broken_at_peak=int(cv["broken"].iloc[k]), final_strain=float(cv["strain"].iloc[-1]),
               broken_final=int(cv["broken"].iloc[-1]), rows=len(cv))
    broke = np.flatnonzero(cv["broken"].to_numpy() > 0)
    if len(broke) and broke[0] > 0:   # the last row before the first break
        row.update(first_break_stress=float(cv["stress"].iloc[broke[0] - 1]),
                   first_break_strain=float(cv["strain"].iloc[broke[0] - 1]))
    if rate is not None:
        row["steps_run"] = int(cv["step"].iloc[-1])   # halt failure ends a run before its planned steps
        t_peak = float(cv["strain"].iloc[k]) / rate
        row["transits"] = t_peak * st.wave_speed / spec.height
    else:
        row["converged"] = bool((cv["converged"] == 1).all())
        row["iterations"] = int(cv["iterations"].sum())
    return row, cv


def modulus(cv: pd.DataFrame, lo: float, hi: float) -> float:
    """Least-squares slope of stress against strain for lo <= strain <= hi (nan with < 3 rows)."""
    w = cv[(cv["strain"] >= lo) & (cv["strain"] <= hi)]
    if len(w) < 3:
        return float("nan")
    return float(np.polyfit(w["strain"], w["stress"], 1)[0])


def rate_table(rows: Sequence[Mapping[str, Any]], curves: pd.DataFrame, st: RateSettings) -> pd.DataFrame:
    """Every protocol's modulus and peak stress, and their ratios to the quasi-static ones."""
    df = pd.DataFrame(list(rows))
    qs = df[df["protocol"] == QUASISTATIC]
    if qs.empty or qs["status"].iloc[0] != "ok":
        raise ValueError("the quasi-static run is missing or failed: nothing to compare with")
    eps_p = float(qs["peak_strain"].iloc[0])
    lo, hi = st.fit_window[0] * eps_p, st.fit_window[1] * eps_p
    df["modulus"] = [modulus(curves[curves["protocol"] == p], lo, hi) if s == "ok" else float("nan")
                     for p, s in zip(df["protocol"], df["status"])]
    ref = df[df["protocol"] == QUASISTATIC].iloc[0]
    df["modulus_over_qs"] = df["modulus"] / ref["modulus"]
    df["peak_over_qs"] = df["peak_stress"] / ref["peak_stress"]
    df["peak_strain_over_qs"] = df["peak_strain"] / ref["peak_strain"]
    if "first_break_stress" in df:
        df["first_break_over_qs"] = df["first_break_stress"] / ref["first_break_stress"]
    df["modulus_error"] = (df["modulus_over_qs"] - 1.0).abs()
    df["peak_error"] = (df["peak_over_qs"] - 1.0).abs()
    df["fit_window"] = f"[{lo:.4g}, {hi:.4g}]"
    # the quasi-static peak is the last increment before a break: resolved to one increment
    df["qs_resolution"] = float(qs["dload"].iloc[0]) / float(qs["height"].iloc[0]) / eps_p if "dload" in qs else float("nan")
    order = {QUASISTATIC: -1.0}
    df["_o"] = [order.get(p, -r) for p, r in zip(df["protocol"], df["rate"].fillna(0.0))]
    return df.sort_values("_o").drop(columns="_o").reset_index(drop=True)


def convergence(tab: pd.DataFrame) -> dict[str, Any]:
    """Do the modulus and peak-stress differences fall as the rate falls? (dynamic rows, fastest
    first): the differences, whether each slower rate's is below the faster one's, and the
    log-log slope of the difference against the rate."""
    dyn = tab[tab["protocol"] != QUASISTATIC].sort_values("rate", ascending=False)
    out: dict[str, Any] = {}
    for m in ("modulus_error", "peak_error"):
        e = dyn[m].to_numpy(dtype=float)
        r = dyn["rate"].to_numpy(dtype=float)
        out[m] = e.tolist()
        out[f"{m}_falls"] = bool(len(e) >= 2 and np.all(np.diff(e) < 0))
        ok = e > 0
        out[f"{m}_order"] = float(np.polyfit(np.log(r[ok]), np.log(e[ok]), 1)[0]) if ok.sum() >= 2 else float("nan")
    out["rates"] = dyn["rate"].tolist()
    return out


def figure(curves: pd.DataFrame, tab: pd.DataFrame, path: str | Path) -> None:
    """Stress-strain curves of the dynamic runs and the quasi-static one, and the relative
    differences of modulus and peak stress against the rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    ax = axes[0]
    for _, r in tab.iterrows():
        g = curves[curves["protocol"] == r["protocol"]]
        if g.empty:
            continue
        if r["protocol"] == QUASISTATIC:
            ax.plot(g["strain"], g["stress"], "k-", lw=2.2, label="quasi-static", zorder=5)
        else:
            ax.plot(g["strain"], g["stress"], lw=1, label=f"dynamic, rate {r['rate']:.0e}")
    ax.set_xlabel("strain (grip displacement / H)")
    ax.set_ylabel("stress (mean grip reaction / W)")
    ax.legend(fontsize=8)
    ax = axes[1]
    dyn = tab[tab["protocol"] != QUASISTATIC].sort_values("rate")
    if len(dyn):
        ax.loglog(dyn["rate"], dyn["modulus_error"].clip(lower=1e-6), "o-", label="|modulus / quasi-static - 1|")
        ax.loglog(dyn["rate"], dyn["peak_error"].clip(lower=1e-6), "s-", label="|peak stress / quasi-static - 1|")
        res = float(tab["qs_resolution"].iloc[0])
        if np.isfinite(res):
            ax.axhline(res, color="gray", ls=":", lw=1, label="one quasi-static increment / peak strain")
    ax.set_xlabel("strain rate")
    ax.set_ylabel("relative difference")
    ax.legend(fontsize=8)
    fig.suptitle("notched composite: dynamic loading converges to the quasi-static curve as the rate falls", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- claims and the workflow's rule functions ---------------------------------------------------

def checks(tab: pd.DataFrame, *, tolerance: float) -> pd.DataFrame:
    """The study's claims: the modulus and peak-stress differences fall with every tenfold fall of
    the rate, and the slowest rate is within ``tolerance`` of the quasi-static curve on both."""
    conv = convergence(tab)
    dyn = tab[tab["protocol"] != QUASISTATIC].sort_values("rate")
    out = []
    for m, label in (("modulus_error", "modulus"), ("peak_error", "peak stress")):
        out.append({"study": "rate", "name": f"{label}: |dynamic / quasi-static - 1| falls as the rate falls",
                    "value": ", ".join(f"{e:.2g}" for e in conv[m]), "tolerance": "decreasing",
                    "passed": conv[f"{m}_falls"]})
        if len(dyn):
            slow = dyn.iloc[0]
            out.append({"study": "rate", "name": f"{label} at the slowest rate ({slow['rate']:.0e}) / quasi-static",
                        "value": slow["modulus_over_qs" if m == "modulus_error" else "peak_over_qs"],
                        "tolerance": f"1 +- {tolerance:g}", "passed": bool(slow[m] <= tolerance)})
    return pd.DataFrame(out, columns=["study", "name", "value", "tolerance", "passed"])


def run_step(binary: str, settings: Mapping[str, Any], protocol: str, result: str, curve: str, threads: int = 1) -> None:
    """Rule ``study_rate_run``: the quasi-static run or one dynamic run."""
    import shutil

    from imagemech.analysis.tables import write_table
    from imagemech.studies.engine import probe
    from imagemech.studies.steps import _json_out, _scratch

    work = _scratch(result, f"rate-{protocol}")
    row, cv = run_protocol(settings_of(settings), protocol, work, caps=probe(binary), threads=int(threads))
    write_table(cv if len(cv) else pd.DataFrame(columns=list(CURVE_COLUMNS)), curve)
    _json_out(result, row)
    shutil.rmtree(work, ignore_errors=True)


def table_step(results: Sequence[str], curves: Sequence[str], settings: Mapping[str, Any], table: str,
               curves_out: str, checks_out: str, plot: str) -> None:
    """Rule ``study_rate_table``: the table of moduli and peaks against the quasi-static ones, the
    claims and the figure."""
    import json

    from imagemech.analysis.tables import write_table

    st = settings_of(settings)
    rows = [json.loads(Path(r).read_text(encoding="utf-8")) for r in results]
    cvs = pd.concat([pd.read_csv(c) for c in curves], ignore_index=True)
    tab = rate_table(rows, cvs, st)
    write_table(tab, table)
    write_table(cvs, curves_out)
    write_table(checks(tab, tolerance=float(settings["tolerance"])), checks_out)
    figure(cvs, tab, plot)
