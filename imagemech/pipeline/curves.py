"""Stress-strain curve, material properties and crack pattern of one CuLSM run.

Stress and strain follow :mod:`imagemech.analysis.properties` (clamp reactions over the
cross-section, grip displacement over the gauge length), with the gauge length of
:mod:`imagemech.pipeline.scenes` (the free length between the clamps). The modulus is checked
against the homogeneous triangular lattice, E = 2 K / sqrt(3) in 2D (thickness 1) for nearest
neighbour springs of constant K; for a composite the ratio E / (2 K11 / sqrt 3) is the stiffness
relative to an all-stiff (phase 1) specimen. A composite's modulus is also checked against the
affine (Voigt-like) bound 2 K_mean / sqrt(3) and its softest phase's 2 K_min / sqrt(3).

A quasi-static run (scene.json ``analysis.loading: quasistatic``) has a row per load increment,
each an equilibrium: the modulus is fitted on the initial linear branch (before the first break),
Poisson's ratio is read from the dump of ``analysis.poisson_step`` against the initial data file,
and the fracture energy is the work of fracture (:func:`imagemech.analysis.properties.material_properties`).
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


def is_quasistatic(analysis: Mapping[str, Any]) -> bool:
    """Whether the run was loaded by quasi-static increments (False in a scene.json from before)."""
    return analysis.get("loading") == "quasistatic"


def fit_window(curve, thermo: pd.DataFrame, analysis: Mapping[str, Any]) -> tuple[float, float]:
    """The configured window; else, quasi-static, the initial linear branch: from strain 0 to the
    last increment before the first break (the whole curve if nothing broke); else, dynamic, 20%
    to 80% of the strain at the first broken spring, widened to at least five thermo rows, so the
    fit always has points to work with.
    """
    if analysis.get("fit_window"):
        lo, hi = analysis["fit_window"]
        return float(lo), float(hi)
    broken = np.flatnonzero(thermo["broken"].to_numpy() > 0) if "broken" in thermo else np.array([], int)
    if is_quasistatic(analysis):
        last = int(broken[0]) - 1 if broken.size else len(curve.strain) - 1
        return 0.0, float(curve.strain[max(last, 0)])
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


def modulus_bounds(analysis: Mapping[str, Any]) -> tuple[float, float] | None:
    """(2 K_mean / sqrt 3, 2 K_min / sqrt 3) of a triangular lattice of several spring constants
    (None for a homogeneous one, whose bounds coincide, a square lattice or an older scene.json)."""
    from imagemech.analysis.properties import modulus_bounds as bounds

    if analysis.get("lattice") != "triangular" or analysis.get("k_mean") is None:
        return None
    if analysis["k_min"] == analysis["k_max"]:
        return None
    return bounds(float(analysis["k_mean"]), float(analysis["k_min"]))


def relaxation_summary(thermo: pd.DataFrame) -> dict[str, Any] | None:
    """FIRE's work of a quasi-static run from its thermo columns (None for a dynamic one)."""
    if "converged" not in thermo:
        return None
    rows = thermo.iloc[1:]
    return {"increments": int(len(rows)), "fire_iterations": int(rows["iterations"].sum()),
            "unconverged_increments": int((rows["converged"] == 0).sum()),
            "largest_residual_force": float(rows["fmax"].max()) if len(rows) else 0.0}


def poisson_from_dump(analysis: Mapping[str, Any], data0, dumps: str | Path, thermo: pd.DataFrame,
                      curve) -> dict[str, Any]:
    """Poisson's ratio and the middle-half modulus from the dump of ``analysis.poisson_step``.

    Keys poissons_ratio, youngs_modulus_middle (None where not determined) and poisson_note
    (why not), plus the step, strain and measurement where one was made.
    """
    from imagemech.analysis.properties import middle_strain

    if not is_quasistatic(analysis):
        return {"poissons_ratio": None, "youngs_modulus_middle": None, "poisson_note": (
            "not determined: dynamic loading, whose elastic branch is a wave response; it is measured on a "
            "quasi-static run (loading.mode: quasistatic)")}
    step = analysis.get("poisson_step")
    if step is None:
        return {"poissons_ratio": None, "youngs_modulus_middle": None,
                "poisson_note": "not determined: the run wrote no dump of its elastic branch"}
    step = available_step(dumps, int(step))
    row = thermo.index[thermo["step"] == step]
    why = _not_elastic(step, thermo, row, curve)
    if why:
        return {"poissons_ratio": None, "youngs_modulus_middle": None, "poisson_note": f"not determined: {why}"}
    strain = float(curve.strain[row[0]])
    frame = frame_at(dumps, step)
    if not np.array_equal(frame.ids, data0.ids):
        raise ValueError(f"{frame.source}: particle ids differ from {data0.source}")
    m = middle_strain(data0, frame.array("x", "y"), analysis["lower"], analysis["upper"], analysis["axis"])
    out = {"poissons_ratio": m.poissons_ratio, "youngs_modulus_middle": float(curve.stress[row[0]]) / m.axial_strain,
           "poisson_note": None, "poisson_step": step, "poisson_strain": strain, "middle_axial_strain": m.axial_strain,
           "middle_green_axial": m.green_axial, "middle_green_transverse": m.green_transverse,
           "middle_particles": m.particles}
    if analysis.get("transverse") == "fixed":
        out.update(poissons_ratio=None, poisson_note=(
            "not determined: the grips hold the transverse motion (loading.transverse: fixed), which restrains "
            f"the lateral contraction (measured {m.poissons_ratio:.4g} in the middle half); loading.transverse: free "
            "measures it"))
    return out


def _not_elastic(step: int, thermo: pd.DataFrame, row: pd.Index, curve) -> str | None:
    """Why the dump of ``step`` cannot give the elastic constants (None: it can)."""
    if step == 0:
        return "no dump after the start"
    if not len(row):
        return f"no thermo row at increment {step}"
    broken = int(thermo.loc[row[0], "broken"])
    if broken:
        return (f"{broken} springs had broken by increment {step} (grip strain {float(curve.strain[row[0]]):.4g}), so "
                "its dump is past the elastic branch; a smaller analysis.poisson_strain")
    return None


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
                 ref: float | None, bounds: tuple[float, float] | None = None) -> None:
    """The curve, the modulus fit over ``window`` (dash-dotted red and labelled rejected when the
    fit gave no modulus; absent when the window had too few points), the reference slope through
    the same intercept, a composite's bounds, and the peak."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    quasistatic = props.loading == "quasistatic"
    ax.plot(curve.strain, curve.stress, ".-" if quasistatic else "-", lw=1.4, ms=3,
            label="CuLSM" + (" (quasi-static increments)" if quasistatic else ""))
    e = np.linspace(window[0], window[1], 10)
    if slope is not None and icpt is not None:
        if props.youngs_modulus is not None:
            ax.plot(e, slope * e + icpt, "k--", lw=1, label=f"fit E = {props.youngs_modulus:.4g}")
        else:
            ax.plot(e, slope * e + icpt, "-.", color="C3", alpha=0.6, lw=1,
                    label=f"fit rejected (slope {slope:.3g}, R² {props.fit_r2:.3g}): E not determined")
        if ref is not None and bounds is None:
            ax.plot(e, ref * e + icpt, ":", color="0.4", lw=1, label=f"2K11/sqrt(3) = {ref:.4g}")
        if bounds is not None:
            for k, (value, name) in enumerate(zip(bounds, ("2 K_mean/sqrt(3)", "2 K_min/sqrt(3)"))):
                ax.plot(e, value * e + icpt, ":", color=("0.3", "0.6")[k], lw=1, label=f"{name} = {value:.4g}")
    ax.axvspan(*window, color="0.92", zorder=0)
    if props.tensile_strength is not None:
        ax.plot([props.strain_at_peak], [props.tensile_strength], "v", color="C3", label="peak")
    top = np.nanmax(curve.stress) if curve.stress.size else 1.0
    if top > 0:
        ax.set_ylim(min(0.0, float(np.nanmin(curve.stress))), 1.15 * top)
    ax.set_xlabel("grip strain")
    ax.set_ylabel("stress (force / width)")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _fracture_inputs(data0, scene, final: str) -> tuple[np.ndarray, float]:
    """(springs broken by the end of the run, their stored energy at breaking)."""
    from imagemech.analysis.fracture import broken_from_data
    from imagemech.analysis.properties import broken_spring_energy
    from imagemech.io.datafile import read_data

    broken = broken_from_data(data0, read_data(final))
    return broken, broken_spring_energy(data0, scene.springs, broken)


def _checks(analysis: Mapping[str, Any], props, ref: float | None, ratio: float | None,
            bounds: tuple[float, float] | None) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """The modulus-ratio check (where configured) and a composite's bounds check."""
    from imagemech.analysis.properties import bounds_check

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
    # bounds: where a modulus was measured, or a quasi-static run should have given one
    wanted = bounds is not None and (props.youngs_modulus is not None or is_quasistatic(analysis))
    bcheck = bounds_check(props.youngs_modulus, *bounds, note=props.modulus_note) if wanted else None  # type: ignore[misc]
    return check, bcheck


def properties_step(scene_json: str, thermo: str, initial: str, final: str, dumps: str, run: str,
                    table: str, curve_table: str, plot: str, crack: str, result: str) -> None:
    """Rule ``properties``: curve, E, nu, strength, toughness, G, crack pattern, modulus checks."""
    import dataclasses

    from imagemech.analysis.properties import crack_length, linear_fit, material_properties, properties_table
    from imagemech.analysis.tables import provenance, write_table
    from imagemech.io.datafile import read_data
    from imagemech.io.thermo import read_culsm_thermo
    from imagemech.pipeline.units import physical_scales

    analysis = load_analysis(scene_json)
    scene = load_scene(scene_json)
    th = read_culsm_thermo(thermo)
    curve = curve_of(th, analysis)
    window = fit_window(curve, th, analysis)
    data0 = read_data(initial)
    broken_final, spring_energy = _fracture_inputs(data0, scene, final)
    length = crack_length(data0, broken_final, analysis["axis"])
    cracked = length > 0
    props = material_properties(curve, fit_window=window, failure_fraction=analysis["failure_fraction"],
                                thermo=th if cracked else None, crack_length=length if cracked else None,
                                min_fit_r2=min_fit_r2(analysis), startup_steps=startup_steps(analysis),
                                quasistatic=is_quasistatic(analysis), spring_energy=spring_energy if cracked else None)
    nu = poisson_from_dump(analysis, data0, dumps, th, curve)
    props = dataclasses.replace(props, **{k: nu[k] for k in ("poissons_ratio", "youngs_modulus_middle",
                                                              "poisson_note")})
    slope, icpt = (linear_fit(curve, window)[:2] if props.fit_r2 is not None else (None, None))
    ref = modulus_reference(analysis)
    bounds = modulus_bounds(analysis)
    ratio = props.youngs_modulus / ref if (ref and props.youngs_modulus is not None) else None
    run_doc = json.loads(Path(run).read_text(encoding="utf-8"))
    prov = provenance(culsm=run_doc.get("provenance", ""), data_sha256=_sha256(initial),
                      seeds=json.dumps(analysis.get("seeds", {}), sort_keys=True))
    physical = physical_scales(analysis.get("units"))
    df = properties_table(props, {"scene": analysis["name"], **prov}, physical)
    df["crack_length"] = length
    if physical is not None:
        df["crack_length_um"] = length * float(analysis["units"]["length_um"])
    write_table(df, table)
    write_table(pd.DataFrame({"step": curve.step, "strain": curve.strain, "stress": curve.stress}), curve_table)
    curve_figure(curve, window, slope, icpt, props, plot, ref, bounds)
    crack_info = _crack_pattern(analysis, scene, data0, dumps, th, curve, broken_final, crack)
    check, bcheck = _checks(analysis, props, ref, ratio, bounds)
    doc = {"properties": {k: v for k, v in props.__dict__.items()}, "fit_window": list(window),
           "fit_intercept": icpt if props.youngs_modulus is not None else None, "modulus_reference": ref,
           "modulus_ratio": ratio, "modulus_bounds": {"upper": bounds[0], "lower": bounds[1]} if bounds else None,
           "crack_length": length, "broken_final": int(broken_final.sum()), "crack": crack_info,
           "natoms": analysis["natoms"], "nbonds": analysis["nbonds"], "steps_run": int(th["step"].iloc[-1]),
           "halted": bool(run_doc.get("halted")), "final_strain": float(curve.strain[-1]),
           "loading": props.loading, "poisson": {k: v for k, v in nu.items() if k not in props.__dict__},
           "relaxation": relaxation_summary(th), "check": check, "units": units_doc(analysis, physical),
           "checks": [c for c in (check, bcheck) if c is not None]}
    # allow_nan=False: a quantity not measured is null with a note, and a NaN left anywhere stops here
    Path(result).write_text(json.dumps(doc, indent=2, default=float, allow_nan=False) + "\n", encoding="utf-8")


def units_doc(analysis: Mapping[str, Any], physical: Mapping[str, tuple[float, str]] | None) -> dict[str, Any] | None:
    """properties.json's ``units``: the calibration's scale factors and each quantity's physical
    unit and scale (None: model units)."""
    if physical is None:
        return None
    return {"calibration": dict(analysis["units"]),
            "quantities": {q: {"unit": unit, "per_model_unit": factor} for q, (factor, unit) in physical.items()}}


def _crack_pattern(analysis: Mapping[str, Any], scene, data0, dumps: str, th: pd.DataFrame, curve,
                   broken_final: np.ndarray, path: str) -> dict[str, Any]:
    """The crack figure at analysis.crack_step (the last dump before it), else at the end."""
    step = analysis.get("crack_step")
    if step is not None:
        step = available_step(dumps, step)
        frame = frame_at(dumps, step)
        broken = broken_at(data0, scene, frame)
        crack_figure(data0, broken, frame.array("x", "y"),
                     f"{analysis['name']}: springs beyond RC at grip strain "
                     f"{step * analysis['strain_per_step']:.4g} ({_step_word(analysis)} {step}; cf. paper Fig. 5)",
                     path)
        return {"step": step, "strain": step * analysis["strain_per_step"], "broken": int(broken.sum())}
    crack_figure(data0, broken_final, data0.x[:, :2],
                 f"{analysis['name']}: springs broken by the end of the run (reference positions)", path)
    return {"step": int(th["step"].iloc[-1]), "strain": float(curve.strain[-1]), "broken": int(broken_final.sum())}


def _step_word(analysis: Mapping[str, Any]) -> str:
    return "increment" if is_quasistatic(analysis) else "step"
