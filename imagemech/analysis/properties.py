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
# The scene's own (LAMMPS lj-like) units, named as such; a scene with a ``units`` section also
# reports them in MPa, MJ/m^3 and J/m^2 (imagemech.pipeline.units, properties_table's ``physical``).
ENERGY = "model units (energy/length^2)"
ENERGY_PER_LENGTH = "model units (energy/length)"


@dataclass(frozen=True)
class MaterialProperties:
    youngs_modulus: float | None  # slope of a linear fit over fit_window; None: not determined (modulus_note)
    fit_window: tuple[float, float]
    fit_r2: float | None          # None: fewer than 3 points in the window
    tensile_strength: float | None  # peak stress after the start-up transient; None: no row after it (strength_note)
    strain_at_peak: float | None
    toughness: float             # area under the curve up to failure (or the end)
    failure_strain: float | None  # first strain after the peak with stress < failure_fraction * peak
    fracture_energy: float | None  # dynamic: released elastic energy per crack length; quasistatic: work of
                                   # fracture per crack length; None: not determined (fracture_energy_note)
    modulus_note: str | None = None          # why youngs_modulus is None
    fracture_energy_note: str | None = None  # why fracture_energy is None
    strength_note: str | None = None         # why tensile_strength is None, or what the peak search left out
    fit_intercept: float | None = None       # stress at zero strain of the modulus fit (quasistatic: ~0)
    failure_note: str | None = None          # why failure_strain is None
    fracture_energy_springs: float | None = None  # sum of 1/2 K (RC - R0)^2 over broken springs per crack length
    fracture_energy_springs_note: str | None = None
    external_work: float | None = None       # quasistatic: work of the grips up to failure (energy)
    stored_energy: float | None = None       # quasistatic: elastic energy at failure less that at the start
    poissons_ratio: float | None = None      # -transverse / axial strain of the middle half (poisson_note)
    youngs_modulus_middle: float | None = None  # stress / axial strain of the middle half at the same dump
    poisson_note: str | None = None
    loading: str = "dynamic"                 # dynamic or quasistatic: which definitions apply

    UNITS = {"youngs_modulus": ENERGY, "tensile_strength": ENERGY,
             "strain_at_peak": "1", "toughness": ENERGY, "failure_strain": "1",
             "fracture_energy": ENERGY_PER_LENGTH, "fit_r2": "1", "fit_intercept": ENERGY,
             "fracture_energy_springs": ENERGY_PER_LENGTH, "poissons_ratio": "1", "youngs_modulus_middle": ENERGY}
    NOTES = {"youngs_modulus": "modulus_note", "fracture_energy": "fracture_energy_note",
             "tensile_strength": "strength_note", "strain_at_peak": "strength_note",
             "failure_strain": "failure_note", "fit_intercept": "modulus_note",
             "fracture_energy_springs": "fracture_energy_springs_note", "poissons_ratio": "poisson_note",
             "youngs_modulus_middle": "poisson_note"}


# What each reported quantity is (docs/validation.md, "Quasi-static protocol"); the report and
# properties.csv carry the text of the run's loading mode.
DEFINITIONS = {
    "youngs_modulus": "slope of the least-squares line (with intercept) through stress against grip strain over "
                      "the fit window",
    "fit_r2": "R^2 of that line",
    "fit_intercept": "stress at zero strain of that line",
    "tensile_strength": "largest stress (after the start-up transient)",
    "strain_at_peak": "grip strain of the largest stress",
    "toughness": "area under the stress-strain curve up to failure (trapezoid rule)",
    "failure_strain": "first grip strain after the peak with stress below failure_fraction of the peak",
    "fracture_energy": "potential energy released between the peak and failure, per crack length",
    "fracture_energy_springs": "stored energy of the broken springs at breaking, sum of K (RC - R0)^2 / 2, per crack "
                               "length (a lower bound on the work of fracture)",
    "poissons_ratio": "minus transverse over axial Green-Lagrange strain of the particles in the middle half of the "
                      "gauge (least-squares deformation gradient against the initial positions, in the elastic branch)",
    "youngs_modulus_middle": "stress over the axial strain of the middle half of the gauge at the same dump: the "
                             "modulus without the grips' end effect (with a notch or inclusions in the middle, with "
                             "their compliance)",
}
QUASISTATIC_DEFINITIONS = DEFINITIONS | {
    "youngs_modulus": "slope of the least-squares line (with intercept) through stress against grip strain on the "
                      "initial linear branch: from 0 to the last increment before the first break",
    "tensile_strength": "largest stress of the equilibrium curve",
    "fracture_energy": "work of fracture: the grips' work up to failure less the elastic energy still stored there, "
                       "per crack length",
}


def definitions(loading: str) -> dict[str, str]:
    """The definition of each quantity of a run loaded ``dynamic`` or ``quasistatic``."""
    return QUASISTATIC_DEFINITIONS if loading == "quasistatic" else DEFINITIONS


def linear_fit(curve: StressStrainCurve, window: tuple[float, float]) -> tuple[float, float, float]:
    """(slope, intercept, R^2) of the least-squares line through stress vs strain in ``window``."""
    lo, hi = window
    sel = (curve.strain >= lo) & (curve.strain <= hi)
    if np.count_nonzero(sel) < 3:
        raise ValueError(f"fewer than 3 points with strain in [{lo}, {hi}]")
    e, s = curve.strain[sel], curve.stress[sel]
    ss = np.sum((s - s.mean()) ** 2)
    if ss == 0:  # a constant stress: slope exactly 0 (polyfit would give round-off, 1e-16, of either sign)
        return 0.0, float(s.mean()), 1.0
    slope, icpt = np.polyfit(e, s, 1)
    resid = s - (slope * e + icpt)
    return float(slope), float(icpt), float(1.0 - np.sum(resid**2) / ss)


def youngs_modulus(curve: StressStrainCurve, window: tuple[float, float]) -> tuple[float, float]:
    """Least-squares slope (with intercept) of stress vs strain for strain in ``window``; and R^2.

    The intercept absorbs the constant lag of a dynamically loaded specimen (its stress trails
    the grip strain by the wave transit time); a quasi-static curve has none (intercept ~0).
    """
    slope, _, r2 = linear_fit(curve, window)
    return slope, r2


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
                 min_r2: float) -> tuple[float | None, float | None, float | None, str | None]:
    """(E or None, R^2 or None, intercept or None, why E is None): a window with too few points is
    not determined."""
    _check_min_r2(min_r2)  # a bad setting is an error even where no fit is made
    n = int(np.count_nonzero((curve.strain >= window[0]) & (curve.strain <= window[1])))
    if n < 3:
        return None, None, None, (f"not determined: {n} thermo row{'s' * (n != 1)} with strain in "
                                  f"{window[0]:.4g}..{window[1]:.4g}, a linear fit needs 3")
    slope, icpt, r2 = linear_fit(curve, window)
    why = modulus_rejection(slope, r2, window, min_r2)
    return (None if why else slope), r2, icpt, why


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


def grip_work_density(curve: StressStrainCurve, breaks: np.ndarray | None = None) -> np.ndarray:
    """Cumulative work of the grips per gauge area (W L0) at each row of a quasi-static curve.

    Between two rows without breaks the equilibrium path is elastic and the trapezoid rule gives
    its work. In an increment where springs broke, the grips first moved with every spring of the
    earlier state intact, so the stress rose along that state's secant, sigma_k / eps_k (a lattice
    of linear springs, damaged or not, is stress-free at zero strain), and fell by the breaks at
    the new, fixed, grip position: that increment's work is sigma_k (eps_k+1^2 - eps_k^2) / (2 eps_k),
    not the chord's (the trapezoid would leave out the triangle the breaks cut off). ``breaks``
    (springs broken in the increment ending at each row) None: the trapezoid throughout.
    """
    e, s = curve.strain, curve.stress
    de = np.diff(e)
    w = 0.5 * (s[1:] + s[:-1]) * de
    if breaks is not None:
        b = np.asarray(breaks)[1:] > 0
        secant = b & (e[:-1] > 0)
        ek = np.where(secant, e[:-1], 1.0)
        w = np.where(secant, s[:-1] * (e[1:] ** 2 - e[:-1] ** 2) / (2.0 * ek), w)
    return np.concatenate([[0.0], np.cumsum(w)])


def _breaks_per_row(thermo: pd.DataFrame, steps: np.ndarray) -> np.ndarray:
    """Springs broken between the row before and each of ``steps`` (the change of ``broken``, so
    any thermo cadence)."""
    broken = thermo.set_index("step")["broken"].reindex(steps).to_numpy()
    return np.concatenate([[0], np.diff(broken)])


def _work_of_fracture(curve: StressStrainCurve, thermo: pd.DataFrame, ifail: int,
                      crack_length: float) -> tuple[float | None, float | None, float | None, str | None]:
    """(G, external work, stored energy, note) of a quasi-static run: the work of the grips up to
    failure less the elastic energy still stored there (relative to the start), per crack length."""
    area = curve.width * curve.length0
    work = float(grip_work_density(curve, _breaks_per_row(thermo, curve.step))[ifail]) * area
    pe = thermo.set_index("step")["pe"]
    stored = float(pe.loc[curve.step[ifail]] - pe.loc[curve.step[0]])
    released = work - stored
    if released > 0:
        return released / crack_length, work, stored, None
    return None, work, stored, (f"not determined: the grips' work up to failure, {work:.4g}, does not exceed the "
                                f"energy stored there, {stored:.4g}")


def _released_energy(curve: StressStrainCurve, thermo: pd.DataFrame, ipk: int, ifail: int,
                     crack_length: float) -> tuple[float | None, str | None]:
    """(G, why not) of a dynamic run: the potential energy released between peak and failure per
    crack length."""
    pe = thermo.set_index("step")["pe"]
    released = float(pe.loc[curve.step[ipk]] - pe.loc[curve.step[ifail]])
    if released > 0:
        return released / crack_length, None
    return None, (f"not determined: the potential energy rose by {-released:.3g} from the peak (step "
                  f"{int(curve.step[ipk])}) to failure (step {int(curve.step[ifail])}); the grips' work "
                  "outweighs what the crack released")


def _failure(curve: StressStrainCurve, ipk: int | None, failure_fraction: float,
             quasistatic: bool) -> tuple[int, str | None]:
    """Row of failure (the first after the peak below ``failure_fraction`` of it) and why it is not
    determined. A dynamic run that never gets there fails at its last row, as it always has; a
    quasi-static one reports that it did not fail."""
    last = curve.stress.size - 1
    if ipk is None:
        return last, "not determined: no peak stress after the start-up transient"
    after = np.flatnonzero(curve.stress[ipk:] < failure_fraction * curve.stress[ipk])
    if after.size:
        return ipk + int(after[0]), None
    if not quasistatic:
        return last, None
    return last, (f"not determined: the stress did not fall below {failure_fraction:g} of its peak by the end of the "
                  f"run (grip strain {curve.strain[-1]:.4g}); a larger final_strain reaches failure")


def material_properties(curve: StressStrainCurve, *, fit_window: tuple[float, float],
                        failure_fraction: float = 0.1, thermo: pd.DataFrame | None = None,
                        crack_length: float | None = None,
                        min_fit_r2: float = DEFAULT_MIN_FIT_R2, startup_steps: int = 0,
                        quasistatic: bool = False, spring_energy: float | None = None) -> MaterialProperties:
    """E, strength, strain at peak, toughness and (with ``thermo`` and ``crack_length``) G.

    E is None, with ``modulus_note`` saying why, unless the fit has at least 3 points, a positive
    slope and R^2 >= ``min_fit_r2`` (:func:`modulus_rejection`). The peak (strength, strain at
    peak, failure) is searched after the first ``startup_steps`` steps (:func:`_peak`; 0: the whole
    curve).

    Fracture energy, dynamic loading: (PE at the peak-stress step - PE at failure) / crack_length,
    the elastic energy the crack released per unit crack length (kinetic energy radiated is not
    subtracted: with damping it is dissipated; without, it is part of the release). It is None
    without a crack, and when the PE did not fall (the grips did more work than the crack
    released: no fracture energy can be read from such a run).

    ``quasistatic``: the curve is a sequence of equilibria, one row per load increment. The
    fracture energy is then the work of fracture, (W - U) / crack_length, with W the grips' work
    up to failure (:func:`grip_work_density` times the gauge area) and U the elastic energy
    stored at failure; a run that does not fail has no failure strain and no fracture energy.
    ``spring_energy`` (the sum of 1/2 K (RC - R0)^2 over the broken springs) gives the second
    estimate, ``fracture_energy_springs``, in either mode.
    """
    E, r2, icpt, modulus_note = _fit_modulus(curve, fit_window, min_fit_r2)
    ipk, strength_note = _peak(curve, startup_steps)
    ifail, failure_note = _failure(curve, ipk, failure_fraction, quasistatic)
    e, s = curve.strain[: ifail + 1], curve.stress[: ifail + 1]
    toughness = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(e)))
    G: float | None = None
    G_note: str | None = "not determined: no crack (crack length 0, or no energies given)"
    work = stored = None
    have_crack = thermo is not None and crack_length is not None
    if thermo is not None and crack_length is not None:
        if crack_length <= 0:
            raise ValueError(f"crack_length must be > 0, got {crack_length}")
        if ipk is None:
            G_note = "not determined: no peak stress after the start-up transient"
        elif quasistatic:
            G, work, stored, G_note = ((None, None, None, "not determined: the specimen did not fail within the run")
                                       if failure_note else _work_of_fracture(curve, thermo, ifail, crack_length))
        else:
            G, G_note = _released_energy(curve, thermo, ipk, ifail, crack_length)
    Gs, Gs_note = _spring_estimate(spring_energy, crack_length if have_crack else None)
    if ipk is None:
        peak = (None, None, None)
    else:
        peak = (float(curve.stress[ipk]), float(curve.strain[ipk]),
                None if failure_note else float(curve.strain[ifail]))
    return MaterialProperties(E, fit_window, r2, peak[0], peak[1], toughness, peak[2], G,
                              modulus_note, G_note, strength_note, fit_intercept=icpt,
                              failure_note=failure_note, fracture_energy_springs=Gs,
                              fracture_energy_springs_note=Gs_note, external_work=work, stored_energy=stored,
                              poisson_note="not determined: no dump of the elastic branch to measure it on",
                              loading="quasistatic" if quasistatic else "dynamic")


def _spring_estimate(spring_energy: float | None, crack_length: float | None) -> tuple[float | None, str | None]:
    """(G from the broken springs' energy, why not): :func:`broken_spring_energy` per crack length."""
    if crack_length is None or crack_length <= 0:
        return None, "not determined: no crack (crack length 0)"
    if spring_energy is None:
        return None, "not determined: the broken springs' energy was not given"
    return spring_energy / crack_length, None


def broken_spring_energy(data: LatticeData, springs: Mapping[int, object], broken: np.ndarray) -> float:
    """Sum of 1/2 K (RC - R0)^2 over the ``broken`` springs of ``data``: the energy each held at the
    moment it broke. ``springs`` maps bond type to an :class:`imagemech.scene.Spring`."""
    mask = np.asarray(broken, dtype=bool)
    if mask.shape != (data.nbonds,):
        raise ValueError(f"broken mask has shape {mask.shape}, expected ({data.nbonds},)")
    length0 = data.bond_lengths()
    total = 0.0
    for t in np.unique(data.bond_types[mask]):
        sel = mask & (data.bond_types == t)
        sp = springs[int(t)]
        rc = np.array([sp.cutoff(r) for r in length0[sel]])  # type: ignore[attr-defined]
        r0 = np.array([sp.rest_length(r) for r in length0[sel]])  # type: ignore[attr-defined]
        total += float(np.sum(0.5 * sp.k * (rc - r0) ** 2))  # type: ignore[attr-defined]
    return total


@dataclass(frozen=True)
class PoissonMeasurement:
    poissons_ratio: float     # -E_tt / E_aa of the Green-Lagrange strain
    axial_strain: float       # engineering (small-strain) axial strain of the middle half
    green_axial: float        # E_aa and E_tt, E = (F^T F - I) / 2
    green_transverse: float
    particles: int            # particles the gradient was fitted over


def middle_strain(data: LatticeData, x: np.ndarray, lower: int, upper: int, axis: str = "x",
                  middle: float = 0.5) -> PoissonMeasurement:
    """Strain of the particles in the middle ``middle`` of the gauge, and Poisson's ratio.

    The particles (no clamp particle) whose initial axial coordinate lies within ``middle`` L0 / 2
    of the gauge's centre (L0 between the clamps' inner faces), far from the grips' end effects;
    their deformation gradient F = I + G, G the least-squares affine fit u = G X + c of the
    displacements u = x - X: for an affine deformation exact, for a heterogeneous specimen the
    mean gradient of that region. Poisson's ratio is -E_tt / E_aa of the Green-Lagrange strain
    E = (F^T F - I) / 2 (the strain of docs/validation.md's fields): unchanged by a rotation of
    the region, equal to the small-strain ratio to first order, and for a triangular lattice in
    uniaxial stress exactly 1/3 at any stretch (its diagonal springs stay unstretched), where
    the engineering ratio grows as 1/3 + 2 eps / 9. ``axial_strain`` is the engineering one,
    G_aa, the grip strain's measure. ``x`` holds the deformed positions in the order of ``data``.
    """
    a, b = "xyz".index(axis), 1 - "xyz".index(axis)
    if not 0 < middle <= 1:
        raise ValueError(f"middle must be in (0, 1], got {middle}")
    x0 = data.x[:, :2]
    lo_face, hi_face = x0[data.types == lower, a], x0[data.types == upper, a]
    if lo_face.size == 0 or hi_face.size == 0:
        raise ValueError(f"{data.source}: clamp types {lower} and {upper} need particles")
    if lo_face.mean() > hi_face.mean():  # the types may be given in either order
        lo_face, hi_face = hi_face, lo_face
    inner = (lo_face.max(), hi_face.min())
    centre, half = 0.5 * (inner[0] + inner[1]), 0.5 * middle * abs(inner[1] - inner[0])
    sel = (np.abs(x0[:, a] - centre) <= half) & ~np.isin(data.types, [lower, upper])
    n = int(np.count_nonzero(sel))
    if n < 3 or np.ptp(x0[sel, b]) == 0 or np.ptp(x0[sel, a]) == 0:
        raise ValueError(f"{data.source}: {n} particles in the middle {middle:g} of the gauge span no area")
    design = np.column_stack([x0[sel], np.ones(n)])
    coef, *_ = np.linalg.lstsq(design, x[sel, :2] - x0[sel], rcond=None)
    grad = coef[:2].T  # grad[i, j] = d u_i / d X_j
    f = np.eye(2) + grad
    green = 0.5 * (f.T @ f - np.eye(2))
    if green[a, a] <= 0:
        raise ValueError(f"{data.source}: the middle of the gauge is not stretched (axial strain {grad[a, a]:.3g})")
    return PoissonMeasurement(float(-green[b, b] / green[a, a]), float(grad[a, a]), float(green[a, a]),
                              float(green[b, b]), n)


def modulus_bounds(k_mean: float, k_min: float) -> tuple[float, float]:
    """(upper, lower) reference moduli of a triangular lattice of springs: the affine (Voigt-like)
    2 K_mean / sqrt(3), every spring strained as in a homogeneous lattice, and the softest phase's
    2 K_min / sqrt(3)."""
    return 2.0 * k_mean / np.sqrt(3.0), 2.0 * k_min / np.sqrt(3.0)


def bounds_check(modulus: float | None, upper: float, lower: float, note: str | None = None) -> dict:
    """The check that a composite's modulus lies between :func:`modulus_bounds`; a modulus not
    determined fails it, with the reason."""
    check: dict = {"name": "modulus_bounds", "value": modulus, "tolerance": f"{lower:.4g}..{upper:.4g}",
                   "passed": bool(modulus is not None and lower <= modulus <= upper)}
    if modulus is None:
        check["note"] = f"Young's modulus {note or 'not determined'}"
    elif not check["passed"]:
        side = ("above the affine bound 2 K_mean / sqrt 3" if modulus > upper
                else "below the softest phase's 2 K_min / sqrt 3")
        check["note"] = f"the modulus {modulus:.4g} is {side}"
    return check


def properties_table(props: MaterialProperties, provenance: dict[str, str],
                     physical: Mapping[str, tuple[float, str]] | None = None) -> pd.DataFrame:
    """One row per property: quantity, value, unit, note, definition, then one column per
    provenance key.

    A quantity not determined has an empty value and its reason in ``note`` (empty otherwise).
    ``physical`` (a calibrated scene: quantity -> (physical value per model unit, unit)) puts the
    physical value and unit in ``value`` and ``unit``, and the model ones in ``model_value`` and
    ``model_unit``; quantities it does not name (strains, R^2, Poisson's ratio) are unchanged.
    """
    fields = asdict(props)
    text = definitions(props.loading)
    rows = []
    for name in (k for k in fields if k in MaterialProperties.UNITS):
        note = fields.get(MaterialProperties.NOTES.get(name, ""))
        if fields[name] is not None and note and note.startswith("not determined"):
            note = ""  # the reason of another quantity sharing the note (the intercept of a rejected fit)
        row = {"quantity": name, "value": fields[name], "unit": MaterialProperties.UNITS[name],
               "note": note or "", "definition": text[name]}
        if physical is not None:
            factor, unit = physical.get(name, (1.0, row["unit"]))
            row.update(value=None if fields[name] is None else fields[name] * factor, unit=unit,
                       model_value=fields[name], model_unit=MaterialProperties.UNITS[name])
        rows.append(row)
    df = pd.DataFrame(rows)
    for k, v in provenance.items():
        df[k] = v
    df["fit_window"] = f"{props.fit_window[0]:g}..{props.fit_window[1]:g}"
    return df
