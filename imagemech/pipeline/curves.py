"""Stress-strain curve, material properties and crack pattern of one CuLSM run.

Stress and strain follow :mod:`imagemech.analysis.properties` (clamp reactions over the
cross-section, grip displacement over the gauge length), with the gauge length of
:mod:`imagemech.pipeline.scenes` (the free length between the clamps). The modulus is checked
against the homogeneous triangular lattice, E = 2 K / sqrt(3) in 2D (thickness 1) for nearest
neighbour springs of constant K; for a composite the ratio E / (2 K11 / sqrt 3) is the stiffness
relative to an all-stiff (phase 1) specimen.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from imagemech.pipeline.scenes import load_analysis, load_scene


def curve_of(thermo: pd.DataFrame, analysis: Mapping[str, Any]):
    from imagemech.analysis.properties import stress_strain_from_thermo

    return stress_strain_from_thermo(thermo, analysis["lower"], analysis["upper"],
                                     length0=analysis["gauge_length"], width=analysis["width"],
                                     axis=analysis["axis"])


def fit_window(curve, thermo: pd.DataFrame, analysis: Mapping[str, Any]) -> tuple[float, float]:
    """The configured window, else 20% to 80% of the strain at the first broken spring.

    Widened to at least five thermo rows, so the fit always has points to work with.
    """
    if analysis.get("fit_window"):
        lo, hi = analysis["fit_window"]
        return float(lo), float(hi)
    broken = np.flatnonzero(thermo["broken"].to_numpy() > 0) if "broken" in thermo else np.array([], int)
    k_break = int(broken[0]) if broken.size else len(curve.strain) - 1
    e_break = float(curve.strain[k_break])
    lo, hi = 0.2 * e_break, 0.8 * e_break
    inside = np.count_nonzero((curve.strain >= lo) & (curve.strain <= hi))
    if inside < 5:
        hi = float(curve.strain[min(max(k_break, 5), len(curve.strain) - 1)])
        lo = float(curve.strain[1]) if len(curve.strain) > 1 else 0.0
    return lo, hi


def min_fit_r2(analysis: Mapping[str, Any]) -> float:
    """The scene's analysis.min_fit_r2; the schema default for a scene.json written before the key
    existed (so finished runs can be re-read without re-simulating them)."""
    from imagemech.analysis.properties import DEFAULT_MIN_FIT_R2

    return float(analysis.get("min_fit_r2", DEFAULT_MIN_FIT_R2))


def startup_steps(analysis: Mapping[str, Any]) -> int:
    """Steps of the grips' start-up transient the peak search skips (0 in a scene.json from before it)."""
    return int(analysis.get("startup_steps", 0))


def modulus_reference(analysis: Mapping[str, Any]) -> float | None:
    """2 K11 / sqrt(3): Young's modulus of an all-phase-1 triangular lattice (None otherwise)."""
    if analysis.get("k11") is None or analysis.get("lattice") != "triangular":
        return None
    return 2.0 * float(analysis["k11"]) / math.sqrt(3.0)


def dump_steps(dumps: str | Path) -> list[int]:
    """Steps of the dump files ``dumps/dump.<step>``, ascending."""
    steps = []
    for p in Path(dumps).glob("dump.*"):
        tail = p.name.split(".", 1)[1]
        if tail.isdigit():
            steps.append(int(tail))
    return sorted(steps)


def available_step(dumps: str | Path, step: int) -> int:
    """The last dump step at or before ``step`` (a run halted at failure stops dumping early)."""
    before = [s for s in dump_steps(dumps) if s <= step]
    if not before:
        raise FileNotFoundError(f"{dumps}: no dump at or before step {step}")
    return before[-1]


def frame_at(dumps: str | Path, step: int):
    from imagemech.io.dump import read_dump

    return read_dump(Path(dumps) / f"dump.{step}")[0]


def broken_at(initial, scene, frame) -> np.ndarray:
    """Springs beyond their breaking length in a dump frame (the crack at that step)."""
    from imagemech.analysis.fracture import overstretched

    if not np.array_equal(frame.ids, initial.ids):
        raise ValueError(f"{frame.source}: particle ids differ from {initial.source}")
    return overstretched(initial, scene, frame.array("x", "y"))


def crack_figure(initial, broken: np.ndarray, x: np.ndarray, title: str, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imagemech.analysis.fracture import midpoints

    fig, ax = plt.subplots(figsize=(8, 8 * max(np.ptp(x[:, 1]), 1.0) / max(np.ptp(x[:, 0]), 1.0) + 0.8))
    ax.scatter(x[:, 0], x[:, 1], s=max(0.2, min(4.0, 1.5e4 / len(x))), c="0.75", linewidths=0)
    mid = midpoints(initial, broken, x)
    ax.scatter(mid[:, 0], mid[:, 1], s=6, c="C3", linewidths=0, label=f"{len(mid)} broken springs")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def curve_figure(curve, window: tuple[float, float], slope: float | None, icpt: float | None, props, path: str,
                 ref: float | None) -> None:
    """The curve, the modulus fit over ``window`` (dash-dotted red and labelled rejected when the
    fit gave no modulus; absent when the window had too few points), the reference slope through
    the same intercept, and the peak."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(curve.strain, curve.stress, lw=1.4, label="CuLSM")
    e = np.linspace(window[0], window[1], 10)
    if slope is not None and icpt is not None:
        if props.youngs_modulus is not None:
            ax.plot(e, slope * e + icpt, "k--", lw=1, label=f"fit E = {props.youngs_modulus:.4g}")
        else:
            ax.plot(e, slope * e + icpt, "-.", color="C3", alpha=0.6, lw=1,
                    label=f"fit rejected (slope {slope:.3g}, R² {props.fit_r2:.3g}): E not determined")
        if ref is not None:
            ax.plot(e, ref * e + icpt, ":", color="0.4", lw=1, label=f"2K11/sqrt(3) = {ref:.4g}")
    ax.axvspan(*window, color="0.92", zorder=0)
    if props.tensile_strength is not None:
        ax.plot([props.strain_at_peak], [props.tensile_strength], "v", color="C3", label="peak")
    ax.set_xlabel("grip strain")
    ax.set_ylabel("stress (force / width)")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def properties_step(scene_json: str, thermo: str, initial: str, final: str, dumps: str, run: str,
                    table: str, curve_table: str, plot: str, crack: str, result: str) -> None:
    """Rule ``properties``: curve, E, strength, toughness, G, crack pattern, modulus check."""
    from imagemech.analysis.fracture import broken_from_data
    from imagemech.analysis.properties import crack_length, material_properties, properties_table
    from imagemech.analysis.tables import provenance, write_table
    from imagemech.io.datafile import read_data
    from imagemech.io.thermo import read_culsm_thermo

    analysis = load_analysis(scene_json)
    scene = load_scene(scene_json)
    th = read_culsm_thermo(thermo)
    curve = curve_of(th, analysis)
    window = fit_window(curve, th, analysis)
    data0 = read_data(initial)
    broken_final = broken_from_data(data0, read_data(final))
    length = crack_length(data0, broken_final, analysis["axis"])
    props = material_properties(curve, fit_window=window, failure_fraction=analysis["failure_fraction"],
                                thermo=th if length > 0 else None, crack_length=length if length > 0 else None,
                                min_fit_r2=min_fit_r2(analysis), startup_steps=startup_steps(analysis))
    sel = (curve.strain >= window[0]) & (curve.strain <= window[1])
    slope, icpt = ((float(v) for v in np.polyfit(curve.strain[sel], curve.stress[sel], 1))
                   if props.fit_r2 is not None else (None, None))
    ref = modulus_reference(analysis)
    ratio = props.youngs_modulus / ref if (ref and props.youngs_modulus is not None) else None
    run_doc = json.loads(Path(run).read_text(encoding="utf-8"))
    prov = provenance(culsm=run_doc.get("provenance", ""), data_sha256=_sha256(initial),
                      seeds=json.dumps(analysis.get("seeds", {}), sort_keys=True))
    df = properties_table(props, {"scene": analysis["name"], **prov})
    df["crack_length"] = length
    write_table(df, table)
    write_table(pd.DataFrame({"step": curve.step, "strain": curve.strain, "stress": curve.stress}), curve_table)
    curve_figure(curve, window, slope, icpt, props, plot, ref)

    step = analysis.get("crack_step")
    if step is not None:
        step = available_step(dumps, step)
        frame = frame_at(dumps, step)
        broken = broken_at(data0, scene, frame)
        crack_figure(data0, broken, frame.array("x", "y"),
                     f"{analysis['name']}: springs beyond RC at grip strain "
                     f"{step * analysis['strain_per_step']:.4g} (step {step}; cf. paper Fig. 5)", crack)
        crack_info = {"step": step, "strain": step * analysis["strain_per_step"], "broken": int(broken.sum())}
    else:
        crack_figure(data0, broken_final, data0.x[:, :2],
                     f"{analysis['name']}: springs broken by the end of the run (reference positions)", crack)
        crack_info = {"step": int(th["step"].iloc[-1]), "strain": float(curve.strain[-1]),
                      "broken": int(broken_final.sum())}

    tol = analysis["checks"].get("modulus_ratio_tolerance")
    check = None
    if tol is not None:
        if ref is None:
            raise ValueError(f"{analysis['name']}: modulus_ratio_tolerance needs a triangular lattice with a (1,1) spring")
        if ratio is None:  # a modulus that was not measured fails its check, with the reason
            check = {"name": "modulus_ratio", "value": None, "tolerance": tol, "passed": False,
                     "note": f"Young's modulus {props.modulus_note}"}
        else:
            check = {"name": "modulus_ratio", "value": ratio, "tolerance": tol, "passed": bool(abs(ratio - 1.0) <= tol)}
    doc = {"properties": {k: v for k, v in props.__dict__.items()}, "fit_window": list(window),
           "fit_intercept": icpt if props.youngs_modulus is not None else None, "modulus_reference": ref,
           "modulus_ratio": ratio, "crack_length": length,
           "broken_final": int(broken_final.sum()), "crack": crack_info, "natoms": analysis["natoms"],
           "nbonds": analysis["nbonds"], "steps_run": int(th["step"].iloc[-1]), "halted": bool(run_doc.get("halted")),
           "final_strain": float(curve.strain[-1]), "check": check}
    # allow_nan=False: a quantity not measured is null with a note, and a NaN left anywhere stops here
    Path(result).write_text(json.dumps(doc, indent=2, default=float, allow_nan=False) + "\n", encoding="utf-8")
