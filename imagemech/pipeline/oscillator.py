"""The two-particle oscillator against its analytic solution (paper Fig. 3).

Particle 2 (type 1, mass m) is tied to particle 1 (type 2, held at the origin) by a spring of
constant k and rest length r0, and released at rest at x0:

    x(t) = r0 + (x0 - r0) cos(omega t),    omega = sqrt(k / m).

Velocity Verlet has no amplitude drift but a phase error that grows linearly,
omega_numerical = (2 / dt) asin(omega dt / 2), so the error after time T is about
(x0 - r0) omega T (omega dt)^2 / 24: 4e-5 of the amplitude for the paper's numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from imagemech.pipeline.scenes import load_analysis


def analytic_x(t: np.ndarray, osc: Mapping[str, Any]) -> np.ndarray:
    omega = math.sqrt(float(osc["k"]) / float(osc["mass"]))
    return float(osc["r0"]) + (float(osc["x0"]) - float(osc["r0"])) * np.cos(omega * t)


def verlet_phase_error_bound(osc: Mapping[str, Any]) -> float:
    """Expected |x - x_analytic| / amplitude at the end: omega T (omega dt)^2 / 24 (to leading order)."""
    omega = math.sqrt(float(osc["k"]) / float(osc["mass"]))
    return omega * float(osc["duration"]) * (omega * float(osc["dt"])) ** 2 / 24.0


def trajectory(dumps: str | Path, dt: float) -> pd.DataFrame:
    """Time, x and vx of the free particle (id 2) from the dump series."""
    from imagemech.io.dump import read_dump_series

    rows = []
    for f in read_dump_series(Path(dumps) / "dump.%d"):
        i = int(np.flatnonzero(f.ids == 2)[0])
        rows.append((f.step, f.step * dt, f["x"][i], f["vx"][i] if f.has("vx") else np.nan))
    return pd.DataFrame(rows, columns=["step", "time", "x", "vx"])


def compare(traj: pd.DataFrame, osc: Mapping[str, Any]) -> dict[str, float]:
    exact = analytic_x(traj["time"].to_numpy(), osc)
    err = np.abs(traj["x"].to_numpy() - exact)
    amp = abs(float(osc["x0"]) - float(osc["r0"]))
    return {"max_abs_error": float(err.max()), "max_rel_error": float(err.max() / amp),
            "final_rel_error": float(err[-1] / amp), "expected_rel_error": verlet_phase_error_bound(osc),
            "amplitude": amp, "omega": math.sqrt(float(osc["k"]) / float(osc["mass"])), "samples": int(len(traj))}


def figure(traj: pd.DataFrame, osc: Mapping[str, Any], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = traj["time"].to_numpy()
    fine = np.linspace(0.0, t.max(), 2000)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 5.5), sharex=True, height_ratios=(2, 1))
    ax1.plot(fine, analytic_x(fine, osc), color="0.3", lw=1.2, label="analytic")
    ax1.plot(t, traj["x"], "o", ms=3, mfc="none", color="C3", label="CuLSM")
    ax1.set_ylabel("x of the free particle")
    ax1.legend(fontsize=8)
    ax2.semilogy(t, np.maximum(np.abs(traj["x"] - analytic_x(t, osc)), 1e-17), color="C0")
    ax2.set_ylabel("|x - analytic|")
    ax2.set_xlabel("time")
    fig.suptitle(f"Harmonic oscillator: m={osc['mass']:g}, k={osc['k']:g}, r0={osc['r0']:g}, x0={osc['x0']:g}, "
                 f"dt={osc['dt']:g} (cf. paper Fig. 3)", fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def oscillator_step(scene_json: str, dumps: str, table: str, plot: str, result: str) -> None:
    """Rule ``oscillator``: trajectory table, Fig. 3 and the error numbers (with the check)."""
    from imagemech.analysis.tables import write_table

    analysis = load_analysis(scene_json)
    osc = analysis["oscillator"]
    traj = trajectory(dumps, float(osc["dt"]))
    traj["x_analytic"] = analytic_x(traj["time"].to_numpy(), osc)
    write_table(traj, table)
    figure(traj, osc, plot)
    numbers = compare(traj, osc)
    tol = analysis["checks"].get("oscillator_error")
    numbers["check"] = {"name": "oscillator_error", "value": numbers["max_rel_error"], "tolerance": tol,
                        "passed": None if tol is None else bool(numbers["max_rel_error"] <= tol)}
    Path(result).write_text(json.dumps(numbers, indent=2) + "\n", encoding="utf-8")
