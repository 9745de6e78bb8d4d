"""CuLSM against its matched LAMMPS twin, and the stress and strain fields (paper Figs. 4-6).

The numbers and figures come from :mod:`imagemech.analysis.compare`; this module picks the steps
(the requested field strains, the crack strain) and writes the tables the report reads. Fields
are binned at the reference (step 0) positions, so both engines' particles share every bin.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from imagemech.pipeline.curves import (available_step, broken_at, curve_of, fit_window, frame_at, min_fit_r2,
                                       startup_steps)
from imagemech.pipeline.scenes import load_analysis, load_scene


def _save(fig, path: str) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def compare_step(scene_json: str, culsm_thermo: str, lammps_thermo: str, initial: str, culsm_dumps: str,
                 lammps_dumps: str, culsm_final: str, lammps_final: str, metrics: str, energies: str,
                 energies_plot: str, fracture_plot: str, curves_plot: str, result: str) -> None:
    """Rule ``compare``: energies (Fig. 4B), crack patterns (Fig. 5), stress-strain curves."""
    from imagemech.analysis.compare import compare_energies, compare_fracture, compare_stress_strain
    from imagemech.analysis.fracture import broken_from_data
    from imagemech.analysis.tables import write_table
    from imagemech.io.datafile import read_data
    from imagemech.io.thermo import read_culsm_thermo

    analysis = load_analysis(scene_json)
    scene = load_scene(scene_json)
    cth, lth = read_culsm_thermo(culsm_thermo), read_culsm_thermo(lammps_thermo)
    ca, cb = curve_of(cth, analysis), curve_of(lth, analysis)
    en, fig = compare_energies(cth, lth, strain=(ca.step, ca.strain))
    _save(fig, energies_plot)
    long = []
    for engine, th, c in (("CuLSM", cth, ca), ("LAMMPS", lth, cb)):
        for q in ("pe", "ke", "etotal"):
            long.append(pd.DataFrame({"step": th["step"], "strain": c.strain, "engine": engine, "quantity": q,
                                      "value": th[q], "unit": "energy (lj)"}))
    write_table(pd.concat(long, ignore_index=True), energies)

    data0 = read_data(initial)
    step = analysis.get("crack_step")
    if step is not None:
        step = min(available_step(culsm_dumps, step), available_step(lammps_dumps, step))
        ba = broken_at(data0, scene, frame_at(culsm_dumps, step))
        bb = broken_at(data0, scene, frame_at(lammps_dumps, step))
        where = f"step {step} (grip strain {step * analysis['strain_per_step']:.4g})"
    else:
        ba = broken_from_data(data0, read_data(culsm_final))
        bb = broken_from_data(data0, read_data(lammps_final))
        where = "end of run"
    fr, fig = compare_fracture(data0, ba, bb)
    fig.axes[0].set_xlabel(f"crack pattern at {where}", fontsize=8)
    _save(fig, fracture_plot)

    window = fit_window(ca, cth, analysis)
    ss, fig = compare_stress_strain(ca, cb, fit_window=window, failure_fraction=analysis["failure_fraction"],
                                    min_fit_r2=min_fit_r2(analysis), startup_steps=startup_steps(analysis))
    _save(fig, curves_plot)

    rows = [("energy_max_rel_pe", en.max_rel_pe), ("energy_max_rel_ke", en.max_rel_ke),
            ("energy_max_rel_pe_before_break", en.max_rel_pe_before_break),
            ("energy_max_rel_ke_before_break", en.max_rel_ke_before_break),
            ("first_break_step", np.nan if en.first_break_step is None else en.first_break_step),
            ("fracture_jaccard", fr.jaccard), ("fracture_hausdorff", fr.hausdorff),
            ("broken_culsm", fr.n_broken_a), ("broken_lammps", fr.n_broken_b),
            ("stress_strain_rel_l2", ss.rel_l2_stress), ("modulus_rel_diff", ss.rel_diff("youngs_modulus")),
            ("strength_rel_diff", ss.rel_diff("tensile_strength"))]
    table = pd.DataFrame(rows, columns=["metric", "value"])
    table["scene"] = analysis["name"]
    write_table(table, metrics)
    before, check = energy_check(max(en.max_rel_pe_before_break, en.max_rel_ke_before_break),
                                 analysis["checks"].get("energy_rel_diff"))
    doc = {"metrics": {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in rows},
           "energy_rel_diff_before_break": before, "fracture_at": where, "check": check}
    Path(result).write_text(json.dumps(doc, indent=2, default=float, allow_nan=False) + "\n", encoding="utf-8")


def energy_check(before: float, tol: float | None) -> tuple[float | None, dict[str, Any] | None]:
    """The pre-fracture energy difference (None where no thermo row precedes the first break)
    and its check: a difference that could not be measured fails, with the reason, never passes."""
    value = float(before) if np.isfinite(before) else None
    if tol is None:
        return value, None
    check: dict[str, Any] = {"name": "energy_rel_diff", "value": value, "tolerance": tol,
                             "passed": value is not None and value <= tol}
    if value is None:
        check["note"] = "no thermo row before the first break: the energies cannot be compared before fracture"
    return value, check


# --- fields (Fig. 6) ---------------------------------------------------------------------------

def auto_bins(x: np.ndarray, spacing: float) -> tuple[int, int]:
    """About three lattice spacings per bin."""
    span = np.ptp(x[:, :2], axis=0)
    return (max(2, int(round(span[0] / (3 * spacing)))), max(2, int(round(span[1] / (3 * spacing)))))


def _extent(x: np.ndarray) -> tuple[float, float, float, float]:
    lo, hi = x[:, :2].min(axis=0), x[:, :2].max(axis=0)
    pad = 1e-6 * np.maximum(hi - lo, 1.0)
    return (float(lo[0] - pad[0]), float(hi[0] + pad[0]), float(lo[1] - pad[1]), float(hi[1] + pad[1]))


def fields_at(frame, ref, analysis: Mapping[str, Any], bins: tuple[int, int], extent) -> dict[str, Any]:
    """Stress (virial / particle area) and Lagrangian strain fields of one frame."""
    from imagemech.analysis.fields import strain_field, stress_field, triangular_atom_area

    if not np.array_equal(frame.ids, ref.ids):
        raise ValueError(f"{frame.source}: particle ids differ from {ref.source}")
    spacing = float(analysis["spacing"])
    area = triangular_atom_area(spacing) if analysis["lattice"] == "triangular" else spacing * spacing
    xr = ref.array("x", "y")
    return {"stress": stress_field(frame, bins, atom_area=area, extent=extent, positions=xr),
            "strain": strain_field(xr, frame.array("x", "y"), float(analysis["strain_cutoff"]) * spacing, bins,
                                   extent=extent)}


def single_field_figure(field, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(field.names)
    fig, axes = plt.subplots(1, n, figsize=(4 * n, 2.8), squeeze=False)
    for k, name in enumerate(field.names):
        vals = field.values[k]
        lim = np.nanmax(np.abs(vals)) if np.isfinite(vals).any() else 1.0
        im = axes[0, k].imshow(vals, origin="lower", extent=field.extent, cmap="RdBu_r", vmin=-lim, vmax=lim)
        axes[0, k].set_title(name, fontsize=9)
        fig.colorbar(im, ax=axes[0, k], shrink=0.8)
    fig.suptitle(title, fontsize=9)
    return fig


def fields_step(scene_json: str, culsm_dumps: str, lammps_dumps: Any, strain: str, table: str,
                stress_plot: str, strain_plot: str) -> None:
    """Rule ``fields``: Fig. 6 maps at one requested strain; beside LAMMPS when there is a twin."""
    from imagemech.analysis.compare import compare_fields
    from imagemech.analysis.tables import write_table

    analysis = load_analysis(scene_json)
    twin = lammps_dumps if isinstance(lammps_dumps, str) else (str(lammps_dumps[0]) if len(lammps_dumps) else None)
    if strain not in analysis["field_steps"]:
        raise ValueError(f"{analysis['name']}: no field strain {strain} (have {sorted(analysis['field_steps'])})")
    step = available_step(culsm_dumps, int(analysis["field_steps"][strain]))
    if twin:
        step = min(step, available_step(twin, step))
    ref = frame_at(culsm_dumps, 0)
    xr = ref.array("x", "y")
    bins = tuple(analysis["bins"]) if analysis.get("bins") else auto_bins(xr, float(analysis["spacing"]))
    extent = _extent(xr)
    actual = step * analysis["strain_per_step"]
    fc = fields_at(frame_at(culsm_dumps, step), ref, analysis, bins, extent)
    fl = fields_at(frame_at(twin, step), frame_at(twin, 0), analysis, bins, extent) if twin else None
    rows = []
    for kind, png in (("stress", stress_plot), ("strain", strain_plot)):
        base = {"strain_requested": float(strain), "step": step, "strain": actual, "field": kind}
        if fl is not None:
            comp, fig = compare_fields(fc[kind], fl[kind])
            rows += [{**base, "component": n, "rel_l2": l2, "max_rel": mr}
                     for n, l2, mr in zip(comp.names, comp.rel_l2, comp.max_rel)]
        else:
            fig = single_field_figure(fc[kind], "")
            for k, name in enumerate(fc[kind].names):
                v = fc[kind].values[k]
                rows.append({**base, "component": name, "mean": float(np.nanmean(v)),
                             "min": float(np.nanmin(v)), "max": float(np.nanmax(v))})
        engines = "CuLSM (top), LAMMPS, difference" if fl is not None else "CuLSM"
        fig.suptitle(f"{analysis['name']}: {kind} at grip strain {actual:.4g} (step {step}), {engines} "
                     "(cf. paper Fig. 6)", fontsize=9)
        _save(fig, png)
    df = pd.DataFrame(rows)
    df["scene"] = analysis["name"]
    df["bins"] = f"{bins[0]}x{bins[1]}"
    write_table(df, table)
