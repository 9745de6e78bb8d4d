"""One table and plots over a parameter grid: a row per grid point, a column per axis and property."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

PROPERTIES = ("youngs_modulus", "tensile_strength", "toughness", "failure_strain", "strain_at_peak",
              "poissons_ratio", "fracture_energy")


def sweep_table(points: Mapping[str, Mapping[str, Any]], results: Sequence[str]) -> pd.DataFrame:
    rows = []
    for path in results:
        scene = Path(path).parent.parent.name  # RESULTS/scenes/<scene>/properties/properties.json
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        row: dict[str, Any] = {"scene": scene, **points[scene]}
        row.update({k: doc["properties"].get(k) for k in PROPERTIES})  # older runs lack the newer ones
        # a modulus not determined is an empty cell (None), its reason in modulus_note
        row.update({"modulus_ratio": doc["modulus_ratio"], "modulus_note": doc["properties"].get("modulus_note"),
                    "natoms": doc["natoms"], "broken_final": doc["broken_final"], "halted": doc["halted"],
                    "final_strain": doc["final_strain"]})
        rows.append(row)
    return pd.DataFrame(rows)


def sweep_figure(df: pd.DataFrame, axes_labels: Sequence[str], path: str,
                 props: Sequence[str] = ("youngs_modulus", "tensile_strength", "toughness"),
                 title: str = "Sweep: mean over the other axes, bars from min to max") -> None:
    """For each axis with more than one value: mean (and spread over the other axes) of ``props``
    (modulus, strength and toughness unless told); a log axis where the values span a decade or
    more. Points whose property was not determined are left out of its mean, and counted in its
    label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [a for a in axes_labels if df[a].nunique() > 1] or list(axes_labels[:1])
    fig, axes = plt.subplots(len(props), len(labels), figsize=(3.6 * len(labels), 2.6 * len(props)), squeeze=False)
    for j, label in enumerate(labels):
        numeric = pd.api.types.is_numeric_dtype(df[label])
        for i, prop in enumerate(props):
            ax = axes[i, j]
            values = df[prop].astype(float)  # None (not determined) -> NaN, which the mean skips
            g = values.groupby(df[label]).agg(["mean", "min", "max"]).sort_index()
            x = g.index.to_numpy(dtype=float) if numeric else np.arange(len(g), dtype=float)
            ax.errorbar(x, g["mean"], yerr=[g["mean"] - g["min"], g["max"] - g["mean"]], fmt="o-", capsize=3)
            if numeric and x.min() > 0 and x.max() / x.min() >= 10:
                ax.set_xscale("log")
            if not numeric:
                ax.set_xticks(x, [str(v) for v in g.index])
            if i == len(props) - 1:
                ax.set_xlabel(label)
            if j == 0:
                missing = int(df[prop].isna().sum())
                note = f"\n({missing} of {len(df)} not determined)" if missing else ""
                ax.set_ylabel(prop.replace("_", " ") + note, fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def sweep_step(points: Mapping[str, Mapping[str, Any]], axes: Sequence[str], results: Sequence[str],
               table: str, plot: str) -> None:
    """Rule ``sweep_table``: aggregate the grid's properties into one table and plots."""
    from imagemech.analysis.tables import write_table

    df = sweep_table(points, [str(p) for p in results])
    write_table(df, table)
    sweep_figure(df, list(axes), plot)


# --- area-ratio series --------------------------------------------------------------------------

AREA_RATIO_NAME = re.compile(r"^(?P<series>.+)_rho(?P<value>[0-9]+(?:\.[0-9]+)?)$")
AREA_RATIO_PROPERTIES = ("youngs_modulus", "tensile_strength", "fracture_energy")


def area_ratio_points(scenes: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """The quasi-static lattice scenes named ``PREFIX_rhoVALUE`` (VALUE the inclusion area ratio
    rho_A), as ``{scene: {"rho_A": VALUE, "series": PREFIX}}``; empty unless there are two or
    more. Dynamic scenes are left out: their modulus is not a material property."""
    points: dict[str, dict[str, Any]] = {}
    for name, scene in scenes.items():
        m = AREA_RATIO_NAME.match(name)
        loading = scene.get("loading") or {}
        if m and scene.get("kind", "lattice") == "lattice" and loading.get("mode") == "quasistatic":
            points[name] = {"rho_A": float(m["value"]), "series": m["series"]}
    return points if len(points) >= 2 else {}


def area_ratio_step(points: Mapping[str, Mapping[str, Any]], results: Sequence[str], table: str,
                    plot: str) -> None:
    """Rule ``area_ratio``: modulus, tensile strength and fracture energy (and the other
    properties in the table) of the quasi-static composites against the area ratio rho_A."""
    from imagemech.analysis.tables import write_table

    df = sweep_table(points, [str(p) for p in results]).sort_values("rho_A", kind="stable").reset_index(drop=True)
    write_table(df, table)
    sweep_figure(df, ["rho_A"], plot, props=AREA_RATIO_PROPERTIES,
                 title="Quasi-static composites against the inclusion area ratio rho_A "
                       "(mean over series, bars from min to max)")
