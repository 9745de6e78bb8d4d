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

from collections.abc import Mapping, Sequence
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


def longitudinal_wave_speed(data: LatticeData, stiffness: Mapping[int, float], axis: str = "x",
                            exclude_types: Sequence[int] = ()) -> float:
    """Fastest long-wavelength longitudinal wave along ``axis``: the maximum over particles i of

        c_i = sqrt( sum_j K_ij r_ij^2 n_ij^4 / (2 m_i) ),   n_ij the bond direction's ``axis`` cosine,

    the Born (Cauchy) longitudinal modulus C_aaaa = sum_j K r^2 n^4 / (2 A) of the site's springs over
    its density m / A. For a homogeneous Bravais lattice of central springs this is exact (triangular,
    nearest neighbours: a sqrt(9 K / 8 m); square with diagonals: a sqrt((K1 + K2) / m)) and, its
    acoustic branch being concave, no wave packet travels faster. For a composite, the maximum over
    sites is the stiffest, lightest phase's speed: an upper bound, so L / c is a lower bound on the
    time any signal needs to cross a length L. ``stiffness`` maps bond type to K; particles of
    ``exclude_types`` (prescribed clamps, whose mass does not set a wave) are left out.
    """
    a = "xyz".index(axis)
    bi = data.bond_indices()
    if bi.size == 0:
        raise ValueError(f"{data.source}: no springs, so no wave speed")
    missing = sorted(set(np.unique(data.bond_types).tolist()) - set(int(k) for k in stiffness))
    if missing:
        raise ValueError(f"{data.source}: no spring constant for bond types {missing}")
    k = np.array([float(stiffness[int(t)]) for t in data.bond_types])
    d = data.x[bi[:, 1]] - data.x[bi[:, 0]]
    r2 = np.einsum("ij,ij->i", d, d)
    w = k * d[:, a] ** 4 / np.where(r2 > 0, r2, 1.0)  # K r^2 n^4 = K d_a^4 / r^2
    per_site = np.bincount(bi[:, 0], w, data.natoms) + np.bincount(bi[:, 1], w, data.natoms)
    keep = ~np.isin(data.types, np.asarray(exclude_types, dtype=np.int64))
    if not keep.any():
        raise ValueError(f"{data.source}: every particle is of an excluded type")
    return float(np.sqrt(np.max(per_site[keep] / (2.0 * data.mass_per_atom()[keep]))))


DEFAULT_MIN_FIT_R2 = 0.9  # the schema's default of analysis.min_fit_r2


@dataclass(frozen=True)
class MaterialProperties:
    youngs_modulus: float | None  # slope of a linear fit over fit_window; None: not determined (modulus_note)
    fit_window: tuple[float, float]
    fit_r2: float | None          # None: fewer than 3 points in the window
    tensile_strength: float | None  # peak stress after the start-up transient; None: no row after it (strength_note)
    strain_at_peak: float | None
    toughness: float             # area under the curve up to failure (or the end)
    failure_strain: float | None  # first strain after the peak with stress < failure_fraction * peak
    fracture_energy: float | None  # released elastic energy per crack length; None: not determined (fracture_energy_note)
    modulus_note: str | None = None          # why youngs_modulus is None
    fracture_energy_note: str | None = None  # why fracture_energy is None
    strength_note: str | None = None         # why tensile_strength is None, or what the peak search left out

    UNITS = {"youngs_modulus": "energy/length^2", "tensile_strength": "energy/length^2",
             "strain_at_peak": "1", "toughness": "energy/length^2", "failure_strain": "1",
             "fracture_energy": "energy/length", "fit_r2": "1"}
    NOTES = {"youngs_modulus": "modulus_note", "fracture_energy": "fracture_energy_note",
             "tensile_strength": "strength_note", "strain_at_peak": "strength_note",
             "failure_strain": "strength_note"}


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
    _check_min_r2(min_r2)
    why = ([] if slope > 0 else ["slope not positive"]) + ([] if r2 >= min_r2 else [f"R^2 below {min_r2:g}"])
    if not why:
        return None
    return (f"not determined: the linear fit over strain {window[0]:.4g}..{window[1]:.4g} has slope {slope:.3g} "
            f"and R^2 {r2:.3g} ({'; '.join(why)})")


def _check_min_r2(min_r2: float) -> None:
    if not 0.0 <= min_r2 <= 1.0:  # NaN fails too
        raise ValueError(f"min_fit_r2 must be in [0, 1], got {min_r2}")


def _fit_modulus(curve: StressStrainCurve, window: tuple[float, float],
                 min_r2: float) -> tuple[float | None, float | None, str | None]:
    """(E or None, R^2 or None, why E is None): a window with too few points is not determined."""
    _check_min_r2(min_r2)  # a bad setting is an error even where no fit is made
    n = int(np.count_nonzero((curve.strain >= window[0]) & (curve.strain <= window[1])))
    if n < 3:
        return None, None, (f"not determined: {n} thermo row{'s' * (n != 1)} with strain in "
                            f"{window[0]:.4g}..{window[1]:.4g}, a linear fit needs 3")
    slope, r2 = youngs_modulus(curve, window)
    why = modulus_rejection(slope, r2, window, min_r2)
    return (None if why else slope), r2, why


def _peak(curve: StressStrainCurve, startup_steps: int) -> tuple[int | None, str | None]:
    """Index of the peak stress at or after ``startup_steps`` steps from the curve's start, and a note.

    Until the waves the two grips launch have crossed the specimen, its clamp reaction is the
    impedance of a suddenly moved grip (about rho c v), not the material's response: at a high
    loading rate that start-up reaction is the largest stress of the run and breaks springs
    next to the grips. So the peak is searched after it; the note says when a larger start-up
    reaction was left out (or that nothing is left after it).
    """
    if startup_steps < 0:
        raise ValueError(f"startup_steps must be >= 0, got {startup_steps}")
    after = np.flatnonzero(curve.step - curve.step[0] >= startup_steps)
    if after.size == 0:
        return None, (f"not determined: the run ends within its start-up transient (the first {startup_steps} "
                      "steps)")
    ipk = int(after[0] + np.argmax(curve.stress[after[0]:]))
    before = curve.stress[: after[0]]
    if before.size and before.max() > curve.stress[ipk]:
        i0 = int(np.argmax(before))
        return ipk, (f"the start-up reaction, {before.max():.4g} at strain {curve.strain[i0]:.3g} (within the first "
                     f"{startup_steps} steps, the start-up transient), is the grips' impact, not "
                     "the material's strength, and is left out")
    return ipk, None


def material_properties(curve: StressStrainCurve, *, fit_window: tuple[float, float],
                        failure_fraction: float = 0.1, thermo: pd.DataFrame | None = None,
                        crack_length: float | None = None,
                        min_fit_r2: float = DEFAULT_MIN_FIT_R2, startup_steps: int = 0) -> MaterialProperties:
    """E, strength, strain at peak, toughness and (with ``thermo`` and ``crack_length``) G.

    E is None, with ``modulus_note`` saying why, unless the fit has at least 3 points, a positive
    slope and R^2 >= ``min_fit_r2`` (:func:`modulus_rejection`). The peak (strength, strain at
    peak, failure) is searched after the first ``startup_steps`` steps (:func:`_peak`; 0: the whole
    curve).

    Fracture energy: (PE at the peak-stress step - PE at failure) / crack_length, the elastic
    energy the crack released per unit crack length (kinetic energy radiated is not subtracted:
    with damping it is dissipated; without, it is part of the release). It is None without a
    crack, and when the PE did not fall (the grips did more work than the crack released: no
    fracture energy can be read from such a run).
    """
    E, r2, modulus_note = _fit_modulus(curve, fit_window, min_fit_r2)
    ipk, strength_note = _peak(curve, startup_steps)
    ifail = curve.stress.size - 1
    if ipk is not None:
        after = np.flatnonzero(curve.stress[ipk:] < failure_fraction * curve.stress[ipk])
        ifail = ipk + int(after[0]) if after.size else ifail
    e, s = curve.strain[: ifail + 1], curve.stress[: ifail + 1]
    toughness = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(e)))
    G: float | None = None
    G_note: str | None = "not determined: no crack (crack length 0, or no energies given)"
    if thermo is not None and crack_length is not None:
        if crack_length <= 0:
            raise ValueError(f"crack_length must be > 0, got {crack_length}")
        if ipk is None:
            G_note = "not determined: no peak stress after the start-up transient"
        else:
            pe = thermo.set_index("step")["pe"]
            released = float(pe.loc[curve.step[ipk]] - pe.loc[curve.step[ifail]])
            if released > 0:
                G, G_note = released / crack_length, None
            else:
                G_note = (f"not determined: the potential energy rose by {-released:.3g} from the peak (step "
                          f"{int(curve.step[ipk])}) to failure (step {int(curve.step[ifail])}); the grips' work "
                          "outweighs what the crack released")
    peak = (None, None, None) if ipk is None else (float(curve.stress[ipk]), float(curve.strain[ipk]),
                                                   float(curve.strain[ifail]))
    return MaterialProperties(E, fit_window, r2, peak[0], peak[1], toughness, peak[2], G,
                              modulus_note, G_note, strength_note)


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
