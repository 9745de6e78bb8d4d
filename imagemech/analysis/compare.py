"""CuLSM-vs-LAMMPS comparisons: each returns numbers and a matplotlib figure.

Numbers come in two kinds: *differences* (0 for identical inputs: relative differences, the
Hausdorff distance) and *agreements* (1 for identical inputs: Jaccard index, broken-fraction
ratio, and ``agreement = 1 - min(rel_diff, 1)`` for curves and fields).  Figures use the Agg
backend and are named after the paper figure they correspond to (:data:`FIGURE_NAMES`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from imagemech.analysis.fields import GridField  # noqa: E402
from imagemech.analysis.fracture import FractureMetrics, fracture_metrics, midpoints  # noqa: E402
from imagemech.analysis.properties import (DEFAULT_MIN_FIT_R2, MaterialProperties,  # noqa: E402
                                           StressStrainCurve, material_properties)
from imagemech.io.datafile import LatticeData  # noqa: E402

FIGURE_NAMES = {
    "energies": "fig4b_energies",
    "fracture": "fig5_fracture_patterns",
    "fields": "fig6_stress_strain_fields",
    "stress_strain": "stress_strain_curves",
}


def save_figure(fig: Figure, outdir: Path | str, kind: str, suffix: str = "", fmt: str = "png") -> Path:
    """Save ``fig`` as ``outdir/<paper figure name>[_suffix].fmt`` and close it."""
    name = FIGURE_NAMES[kind] + (f"_{suffix}" if suffix else "")
    path = Path(outdir) / f"{name}.{fmt}"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return path


def _rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| relative to the largest |b| of the curve (a curve's own scale, not pointwise)."""
    scale = np.max(np.abs(b)) if b.size else 0.0
    return np.abs(a - b) / scale if scale > 0 else np.abs(a - b)


def _agreement(rel: float) -> float:
    return 1.0 - min(rel, 1.0) if np.isfinite(rel) else 0.0


@dataclass(frozen=True)
class EnergyComparison:
    max_rel_pe: float               # over all common steps
    max_rel_ke: float
    max_rel_pe_before_break: float  # steps before either engine reports a broken spring
    max_rel_ke_before_break: float
    first_break_step: int | None
    n_steps: int

    @property
    def agreement(self) -> float:
        return _agreement(max(self.max_rel_pe, self.max_rel_ke))


def compare_energies(a: pd.DataFrame, b: pd.DataFrame, *, labels: tuple[str, str] = ("CuLSM", "LAMMPS"),
                     strain: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[EnergyComparison, Figure]:
    """PE and KE of two thermo tables on their common steps (relative to each curve's max |b|).

    ``strain`` optionally gives the x axis as (steps, strain) pairs; otherwise steps are used.
    """
    m = a.merge(b, on="step", suffixes=("_a", "_b"))
    if m.empty:
        raise ValueError("the two thermo tables share no steps")
    rp = _rel(m["pe_a"].to_numpy(), m["pe_b"].to_numpy())
    rk = _rel(m["ke_a"].to_numpy(), m["ke_b"].to_numpy())
    first = None
    if "broken_a" in m and "broken_b" in m:
        br = np.flatnonzero((m["broken_a"] > 0) | (m["broken_b"] > 0))
        first = int(m["step"].iloc[br[0]]) if br.size else None
    pre = m["step"].to_numpy() < first if first is not None else np.ones(len(m), bool)
    res = EnergyComparison(float(rp.max()), float(rk.max()),
                           float(rp[pre].max()) if pre.any() else float("nan"),
                           float(rk[pre].max()) if pre.any() else float("nan"), first, len(m))
    x = m["step"].to_numpy().astype(float)
    xlabel = "step"
    if strain is not None:
        x = np.interp(x, strain[0], strain[1])
        xlabel = "engineering strain"
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True, height_ratios=(2, 1))
    for col, color in (("pe", "C0"), ("ke", "C1")):
        ax1.plot(x, m[f"{col}_a"], color=color, lw=1.5, label=f"{col.upper()} {labels[0]}")
        ax1.plot(x, m[f"{col}_b"], color=color, lw=1.5, ls="--", label=f"{col.upper()} {labels[1]}")
    if first is not None:
        ax1.axvline(x[np.searchsorted(m["step"].to_numpy(), first)], color="grey", lw=0.8, ls=":")
    ax1.set_ylabel("energy")
    ax1.legend(fontsize=8)
    ax2.semilogy(x, np.maximum(rp, 1e-17), label="PE")
    ax2.semilogy(x, np.maximum(rk, 1e-17), label="KE")
    ax2.set_ylabel(f"|{labels[0]} - {labels[1]}| / max")
    ax2.set_xlabel(xlabel)
    ax2.legend(fontsize=8)
    fig.suptitle(f"Energies: {labels[0]} vs {labels[1]} (cf. paper Fig. 4B)")
    return res, fig


@dataclass(frozen=True)
class FieldComparison:
    names: tuple[str, ...]
    rel_l2: tuple[float, ...]       # ||a - b||_2 / ||b||_2 over bins filled in both
    max_abs: tuple[float, ...]
    max_rel: tuple[float, ...]      # max |a - b| / max |b|

    @property
    def agreement(self) -> float:
        return _agreement(max(self.rel_l2))


def compare_fields(fa: GridField, fb: GridField, *, labels: tuple[str, str] = ("CuLSM", "LAMMPS")
                   ) -> tuple[FieldComparison, Figure]:
    """Component-wise differences of two fields on the same grid, with a/b/difference maps."""
    if fa.values.shape != fb.values.shape or fa.names != fb.names \
            or not (np.allclose(fa.xedges, fb.xedges) and np.allclose(fa.yedges, fb.yedges)):
        raise ValueError("fields must share grid and components")
    l2, mabs, mrel = [], [], []
    for k in range(len(fa.names)):
        A, B = fa.values[k], fb.values[k]
        ok = np.isfinite(A) & np.isfinite(B)
        d = A[ok] - B[ok]
        nb = np.linalg.norm(B[ok])
        l2.append(float(np.linalg.norm(d) / nb) if nb > 0 else float(np.linalg.norm(d)))
        mabs.append(float(np.abs(d).max()) if d.size else 0.0)
        mb = float(np.abs(B[ok]).max()) if d.size else 0.0
        mrel.append(mabs[-1] / mb if mb > 0 else mabs[-1])
    res = FieldComparison(fa.names, tuple(l2), tuple(mabs), tuple(mrel))
    nk = len(fa.names)
    fig, axes = plt.subplots(3, nk, figsize=(4 * nk, 7.5), squeeze=False)
    for k, name in enumerate(fa.names):
        lim = np.nanmax(np.abs(np.concatenate([fa.values[k].ravel(), fb.values[k].ravel()])))
        lim = lim if np.isfinite(lim) and lim > 0 else 1.0
        for row, (vals, title) in enumerate(((fa.values[k], labels[0]), (fb.values[k], labels[1]))):
            im = axes[row, k].imshow(vals, origin="lower", extent=fa.extent, cmap="RdBu_r", vmin=-lim, vmax=lim)
            axes[row, k].set_title(f"{name} {title}", fontsize=9)
            fig.colorbar(im, ax=axes[row, k], shrink=0.8)
        diff = fa.values[k] - fb.values[k]
        dl = np.nanmax(np.abs(diff))
        dl = dl if np.isfinite(dl) and dl > 0 else 1.0
        im = axes[2, k].imshow(diff, origin="lower", extent=fa.extent, cmap="PuOr", vmin=-dl, vmax=dl)
        axes[2, k].set_title(f"{name} difference (rel L2 {l2[k]:.2e})", fontsize=9)
        fig.colorbar(im, ax=axes[2, k], shrink=0.8)
    fig.suptitle(f"Fields ({fa.local_volume}) (cf. paper Fig. 6)")
    return res, fig


def compare_fracture(data: LatticeData, broken_a: np.ndarray, broken_b: np.ndarray, *,
                     labels: tuple[str, str] = ("CuLSM", "LAMMPS")) -> tuple[FractureMetrics, Figure]:
    """Jaccard, Hausdorff crack-path distance and broken fractions, with both crack maps."""
    res = fracture_metrics(data, broken_a, broken_b)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.scatter(data.x[:, 0], data.x[:, 1], s=1, c="0.8")
    pa, pb = midpoints(data, broken_a), midpoints(data, broken_b)
    ax.scatter(pa[:, 0], pa[:, 1], s=14, marker="o", facecolors="none", edgecolors="C3", label=labels[0])
    ax.scatter(pb[:, 0], pb[:, 1], s=6, marker="x", c="C0", label=labels[1])
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"Broken springs: Jaccard {res.jaccard:.3f}, Hausdorff {res.hausdorff:.3g} "
                 f"(cf. paper Fig. 5)", fontsize=9)
    return res, fig


@dataclass(frozen=True)
class StressStrainComparison:
    rel_l2_stress: float           # on the common strain range, b interpolated at a's strains
    properties_a: MaterialProperties
    properties_b: MaterialProperties

    def rel_diff(self, name: str) -> float:
        """|a - b| / |b|; NaN where either engine's value is not determined (None)."""
        va, vb = getattr(self.properties_a, name), getattr(self.properties_b, name)
        if va is None or vb is None:
            return float("nan")
        return abs(va - vb) / abs(vb) if vb else abs(va - vb)

    @property
    def agreement(self) -> float:
        return _agreement(self.rel_l2_stress)


def _modulus_label(p: MaterialProperties) -> str:
    return "E not determined" if p.youngs_modulus is None else f"E = {p.youngs_modulus:.4g}"


def compare_stress_strain(ca: StressStrainCurve, cb: StressStrainCurve, *, fit_window: tuple[float, float],
                          labels: tuple[str, str] = ("CuLSM", "LAMMPS"), failure_fraction: float = 0.1,
                          min_fit_r2: float = DEFAULT_MIN_FIT_R2,
                          startup_steps: int = 0) -> tuple[StressStrainComparison, Figure]:
    """Stress-strain curves from clamp reactions and the properties read from each
    (:func:`~imagemech.analysis.properties.material_properties`, with the same fit window and
    start-up transient for both)."""
    lo = max(ca.strain.min(), cb.strain.min())
    hi = min(ca.strain.max(), cb.strain.max())
    sel = (ca.strain >= lo) & (ca.strain <= hi)
    order = np.argsort(cb.strain, kind="stable")
    sb = np.interp(ca.strain[sel], cb.strain[order], cb.stress[order])
    nb = np.linalg.norm(sb)
    rel = float(np.linalg.norm(ca.stress[sel] - sb) / nb) if nb > 0 else float(np.linalg.norm(ca.stress[sel] - sb))
    pa, pb = (material_properties(c, fit_window=fit_window, failure_fraction=failure_fraction, min_fit_r2=min_fit_r2,
                                  startup_steps=startup_steps) for c in (ca, cb))
    res = StressStrainComparison(rel, pa, pb)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(ca.strain, ca.stress, lw=1.5, label=f"{labels[0]} ({_modulus_label(pa)})")
    ax.plot(cb.strain, cb.stress, lw=1.5, ls="--", label=f"{labels[1]} ({_modulus_label(pb)})")
    ax.axvspan(*fit_window, color="0.9", zorder=0, label="modulus fit window")
    ax.set_xlabel("engineering strain")
    ax.set_ylabel("stress (force / width)")
    ax.legend(fontsize=8)
    ax.set_title(f"Stress-strain from clamp reactions (rel L2 {rel:.2e})", fontsize=9)
    return res, fig
