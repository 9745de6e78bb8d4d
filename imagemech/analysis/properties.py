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


@dataclass(frozen=True)
class MaterialProperties:
    youngs_modulus: float        # slope of a linear fit over fit_window
    fit_window: tuple[float, float]
    fit_r2: float
    tensile_strength: float      # peak stress
    strain_at_peak: float
    toughness: float             # area under the curve up to failure (or the end)
    failure_strain: float        # first strain after the peak with stress < failure_fraction * peak
    fracture_energy: float       # released elastic energy per crack length (NaN if not given)

    UNITS = {"youngs_modulus": "energy/length^2", "tensile_strength": "energy/length^2",
             "strain_at_peak": "1", "toughness": "energy/length^2", "failure_strain": "1",
             "fracture_energy": "energy/length", "fit_r2": "1"}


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
    slope, icpt = np.polyfit(e, s, 1)
    resid = s - (slope * e + icpt)
    ss = np.sum((s - s.mean()) ** 2)
    return float(slope), float(1.0 - np.sum(resid**2) / ss) if ss > 0 else 1.0


def material_properties(curve: StressStrainCurve, *, fit_window: tuple[float, float],
                        failure_fraction: float = 0.1, thermo: pd.DataFrame | None = None,
                        crack_length: float | None = None) -> MaterialProperties:
    """E, strength, strain at peak, toughness and (with ``thermo`` and ``crack_length``) G.

    Fracture energy: (PE at the peak-stress step - PE at failure) / crack_length, the elastic
    energy the crack released per unit crack length (kinetic energy radiated is not subtracted:
    with damping it is dissipated; without, it is part of the release).
    """
    E, r2 = youngs_modulus(curve, fit_window)
    ipk = int(np.argmax(curve.stress))
    after = np.flatnonzero(curve.stress[ipk:] < failure_fraction * curve.stress[ipk])
    ifail = ipk + int(after[0]) if after.size else curve.stress.size - 1
    e, s = curve.strain[: ifail + 1], curve.stress[: ifail + 1]
    toughness = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(e)))
    G = float("nan")
    if thermo is not None and crack_length is not None:
        if crack_length <= 0:
            raise ValueError(f"crack_length must be > 0, got {crack_length}")
        pe = thermo.set_index("step")["pe"]
        G = float((pe.loc[curve.step[ipk]] - pe.loc[curve.step[ifail]]) / crack_length)
    return MaterialProperties(E, fit_window, r2, float(curve.stress[ipk]), float(curve.strain[ipk]),
                              toughness, float(curve.strain[ifail]), G)


def properties_table(props: MaterialProperties, provenance: dict[str, str]) -> pd.DataFrame:
    """One row per property: quantity, value, unit, then one column per provenance key."""
    rows = []
    for name, value in asdict(props).items():
        if name == "fit_window":
            continue
        rows.append({"quantity": name, "value": value, "unit": MaterialProperties.UNITS.get(name, "")})
    df = pd.DataFrame(rows)
    for k, v in provenance.items():
        df[k] = v
    df["fit_window"] = f"{props.fit_window[0]:g}..{props.fit_window[1]:g}"
    return df
