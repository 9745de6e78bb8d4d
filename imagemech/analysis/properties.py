"""Stress-strain curves from clamp reactions, and the material properties read from them.

Units are those of the scene (LAMMPS ``units lj``); in 2D a stress is a force per unit length of
cross-section (thickness 1), so modulus and strength are energy/length^2, toughness (area under
the curve) is energy/length^2 as well, and the fracture energy is energy per crack length.

Conventions: loading along ``axis`` between a ``left`` and a ``right`` clamp type;
strain = (d_right - d_left) / L0 with L0 the initial clamp separation; stress = the mean of the
two reactions' magnitudes along the axis, (f_left - f_right) / 2 / width, positive in tension
(a stretched specimen pulls the right clamp back, f_right < 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from imagemech.io.datafile import LatticeData


@dataclass(frozen=True)
class StressStrainCurve:
    step: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    length0: float
    width: float
    axis: str


Side = int | Sequence[int]


def _types(side: Side) -> tuple[int, ...]:
    t = (side,) if isinstance(side, (int, np.integer)) else tuple(int(x) for x in side)
    if not t:
        raise ValueError("a clamp side needs at least one particle type")
    return t


def gauge_length(x: np.ndarray, types: np.ndarray, left: int, right: int, axis: int) -> float:
    """Free length along ``axis`` between two rigid clamps: the distance between their inner faces.

    Clamps are rigid, so only the lattice between the innermost clamp particles deforms; the
    centroid distance would count half of each clamp's width and overestimate the modulus by
    about clamp width / length. The two types may be given in either order.
    """
    xl, xr = x[types == left, axis], x[types == right, axis]
    if xl.size == 0 or xr.size == 0:
        raise ValueError(f"clamp types {left} and {right} need particles")
    if xl.mean() > xr.mean():  # "left" is the one at larger coordinate: mirror
        xl, xr = -xl, -xr
    return float(xr.min() - xl.max())


def clamp_separation(data: LatticeData, left: Side, right: Side, axis: str = "x") -> float:
    """Initial gauge length along ``axis`` (:func:`gauge_length`) of a data file's clamps.

    A side given as several types (e.g. grips moved affinely, one type per column) is gauged by
    its first type.
    """
    try:
        return gauge_length(data.x, data.types, _types(left)[0], _types(right)[0], "xyz".index(axis))
    except ValueError as exc:
        raise ValueError(f"{data.source}: {exc}") from None


def lattice_cross_section(data: LatticeData, axis: str = "x", spacing: float | None = None,
                          lattice: str = "triangular") -> float:
    """Width normal to ``axis``: particle extent plus one row spacing (N rows x row spacing).

    Triangular lattices have their rows along x (as img2particle lays them): rows sqrt(3)/2 a
    apart across x loading, particles a apart across y loading; square lattices a either way.
    The lattice spacing a defaults to the median spring length.
    """
    a = float(np.median(data.bond_lengths())) if spacing is None else float(spacing)
    row_spacing = 0.5 * np.sqrt(3.0) * a if (lattice == "triangular" and axis == "x") else a
    return float(np.ptp(data.x[:, 1 if axis == "x" else 0]) + row_spacing)


def stress_strain_from_thermo(thermo: pd.DataFrame, left: Side, right: Side, *, length0: float,
                              width: float, axis: str = "x") -> StressStrainCurve:
    """Curve from thermo columns ``d{axis}_T`` and ``f{axis}_T`` of the clamp types.

    strain = (d_right - d_left) / length0 of the first (gauge) type of each side; stress = the
    mean of the two sides' reactions along ``axis`` (each summed over the side's types) per
    width, positive in tension.
    """
    tl, tr = _types(left), _types(right)
    need = [f"d{axis}_{tl[0]}", f"d{axis}_{tr[0]}"] + [f"f{axis}_{t}" for t in tl + tr]
    missing = [c for c in need if c not in thermo.columns]
    if missing:
        raise KeyError(f"{thermo.attrs.get('source', 'thermo')}: missing columns {missing} "
                       "(a displacement column exists only for a prescribed component)")
    if not (length0 > 0 and width > 0):
        raise ValueError(f"length0 and width must be > 0, got {length0}, {width}")
    strain = (thermo[need[1]].to_numpy() - thermo[need[0]].to_numpy()) / length0
    fl = sum(thermo[f"f{axis}_{t}"].to_numpy() for t in tl)
    fr = sum(thermo[f"f{axis}_{t}"].to_numpy() for t in tr)
    stress = 0.5 * (fl - fr) / width
    return StressStrainCurve(thermo["step"].to_numpy(), strain, stress, float(length0), float(width), axis)


def crack_length(data: LatticeData, broken: np.ndarray, axis: str = "x") -> float:
    """Projected length of the crack normal to the loading ``axis``: the extent of the broken
    springs' midpoints (reference positions) along the other in-plane axis.  0 when none broke.
    """
    other = 1 if axis == "x" else 0
    mask = np.asarray(broken, dtype=bool)
    if mask.shape != (data.nbonds,):
        raise ValueError(f"broken mask has shape {mask.shape}, expected ({data.nbonds},)")
    if not mask.any():
        return 0.0
    bi = data.bond_indices()[mask]
    mid = 0.5 * (data.x[bi[:, 0], other] + data.x[bi[:, 1], other])
    return float(np.ptp(mid))


DEFAULT_MIN_FIT_R2 = 0.9  # the schema's default of analysis.min_fit_r2


@dataclass(frozen=True)
class MaterialProperties:
    youngs_modulus: float | None  # slope of a linear fit over fit_window; None: not determined (modulus_note)
    fit_window: tuple[float, float]
    fit_r2: float
    tensile_strength: float      # peak stress
    strain_at_peak: float
    toughness: float             # area under the curve up to failure (or the end)
    failure_strain: float        # first strain after the peak with stress < failure_fraction * peak
    fracture_energy: float | None  # released elastic energy per crack length; None: no crack (fracture_energy_note)
    modulus_note: str | None = None          # why youngs_modulus is None
    fracture_energy_note: str | None = None  # why fracture_energy is None

    UNITS = {"youngs_modulus": "energy/length^2", "tensile_strength": "energy/length^2",
             "strain_at_peak": "1", "toughness": "energy/length^2", "failure_strain": "1",
             "fracture_energy": "energy/length", "fit_r2": "1"}
    NOTES = {"youngs_modulus": "modulus_note", "fracture_energy": "fracture_energy_note"}


def youngs_modulus(curve: StressStrainCurve, window: tuple[float, float]) -> tuple[float, float]:
    """Least-squares slope (with intercept) of stress vs strain for strain in ``window``; and R^2.

    The intercept absorbs the constant lag of a dynamically loaded specimen (its stress trails
    the grip strain by the wave transit time).
    """
    lo, hi = window
    sel = (curve.strain >= lo) & (curve.strain <= hi)
    if np.count_nonzero(sel) < 3:
        raise ValueError(f"fewer than 3 points with strain in [{lo}, {hi}]")
    e, s = curve.strain[sel], curve.stress[sel]
    ss = np.sum((s - s.mean()) ** 2)
    if ss == 0:  # a constant stress: slope exactly 0 (polyfit would give round-off, 1e-16, of either sign)
        return 0.0, 1.0
    slope, icpt = np.polyfit(e, s, 1)
    resid = s - (slope * e + icpt)
    return float(slope), float(1.0 - np.sum(resid**2) / ss)


def modulus_rejection(slope: float, r2: float, window: tuple[float, float], min_r2: float) -> str | None:
    """Why a fitted slope is not a Young's modulus (None: it is one).

    A negative or zero slope is never a stiffness, and a poor fit (a dynamically loaded specimen's
    clamp reaction is mostly stress waves) gives a number that changes sign with the window: both
    are reported as not determined rather than as a value.
    """
    if not 0.0 <= min_r2 <= 1.0:
        raise ValueError(f"min_fit_r2 must be in [0, 1], got {min_r2}")
    why = ([] if slope > 0 else ["slope not positive"]) + ([] if r2 >= min_r2 else [f"R^2 below {min_r2:g}"])
    if not why:
        return None
    return (f"not determined: the linear fit over strain {window[0]:.4g}..{window[1]:.4g} has slope {slope:.3g} "
            f"and R^2 {r2:.3g} ({'; '.join(why)})")


def material_properties(curve: StressStrainCurve, *, fit_window: tuple[float, float],
                        failure_fraction: float = 0.1, thermo: pd.DataFrame | None = None,
                        crack_length: float | None = None,
                        min_fit_r2: float = DEFAULT_MIN_FIT_R2) -> MaterialProperties:
    """E, strength, strain at peak, toughness and (with ``thermo`` and ``crack_length``) G.

    E is None, with ``modulus_note`` saying why, unless the fit has a positive slope and
    R^2 >= ``min_fit_r2`` (:func:`modulus_rejection`); G is None without a crack.

    Fracture energy: (PE at the peak-stress step - PE at failure) / crack_length, the elastic
    energy the crack released per unit crack length (kinetic energy radiated is not subtracted:
    with damping it is dissipated; without, it is part of the release).
    """
    slope, r2 = youngs_modulus(curve, fit_window)
    modulus_note = modulus_rejection(slope, r2, fit_window, min_fit_r2)
    ipk = int(np.argmax(curve.stress))
    after = np.flatnonzero(curve.stress[ipk:] < failure_fraction * curve.stress[ipk])
    ifail = ipk + int(after[0]) if after.size else curve.stress.size - 1
    e, s = curve.strain[: ifail + 1], curve.stress[: ifail + 1]
    toughness = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(e)))
    G: float | None = None
    G_note: str | None = "not determined: no crack (crack length 0, or no energies given)"
    if thermo is not None and crack_length is not None:
        if crack_length <= 0:
            raise ValueError(f"crack_length must be > 0, got {crack_length}")
        pe = thermo.set_index("step")["pe"]
        G, G_note = float((pe.loc[curve.step[ipk]] - pe.loc[curve.step[ifail]]) / crack_length), None
    return MaterialProperties(None if modulus_note else slope, fit_window, r2, float(curve.stress[ipk]),
                              float(curve.strain[ipk]), toughness, float(curve.strain[ifail]), G,
                              modulus_note, G_note)


def properties_table(props: MaterialProperties, provenance: dict[str, str]) -> pd.DataFrame:
    """One row per property: quantity, value, unit, note, then one column per provenance key.

    A quantity not determined has an empty value and its reason in ``note`` (empty otherwise).
    """
    fields = asdict(props)
    rows = []
    for name in (k for k in fields if k in MaterialProperties.UNITS):
        note = fields.get(MaterialProperties.NOTES.get(name, ""))
        rows.append({"quantity": name, "value": fields[name], "unit": MaterialProperties.UNITS[name],
                     "note": note or ""})
    df = pd.DataFrame(rows)
    for k, v in provenance.items():
        df[k] = v
    df["fit_window"] = f"{props.fit_window[0]:g}..{props.fit_window[1]:g}"
    return df
