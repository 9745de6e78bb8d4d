"""Griffith: centre-cracked plates of a homogeneous triangular lattice, loaded quasi-statically to failure.

Plate. ``nx`` particles per row, ``ny`` rows (rows along x, ``a`` apart, odd rows shifted by a/2, rows
sqrt(3)/2 a apart), one spring type between nearest neighbours: ``leb`` with K, R0 = a,
RC = a (1 + eps_c). The bottom row is grip ``P + 1``, the top row grip ``P + 2`` (P phases; 1 here):
both held along y, the top one pulled along y, both free along x (frictionless grips). Width
W = (nx - 1/2) a: a line between two rows is crossed by 2 nx - 1 springs, two per length a, so
W is the length those springs carry. Height H = (ny - 1) sqrt(3)/2 a between the grip rows.

Crack. The springs crossing the line midway between the two middle rows are removed where their
midpoint is within c of the plate's centre. Those midpoints are a/2 apart, so a crack of n cut
springs (n odd, centred on one of them) has length 2c = n a / 2: its tips lie half-way between the
last cut spring and the first intact one. The load is normal to the crack (mode I).

Fracture energy. A straight crack along the rows cuts the two springs of each particle of the row
below that reach the row above: 2 springs per length a. A spring breaks at RC and then carries
no energy, so separating it costs the energy it stores at RC, K (RC - R0)^2 / 2 (springs parallel
to the crack are not cut). Per unit crack length, both new faces together,

    G = (2 / a) K (a eps_c)^2 / 2 = K a eps_c^2,

and with the triangular lattice's 2D modulus E = 2 K / sqrt(3) (nu = 1/3, stress = force per
length, the plane-stress form of the 2D solid) Griffith's toughness is
K_G = sqrt(E G) = K eps_c sqrt(2 a / sqrt(3)).

Failure stress. sigma_f = max over increments of the mean grip reaction / W. For a centre crack in
a plate of finite width, K_I = sigma sqrt(pi c) F(2c/W) (:func:`finite_width`), so the measured
toughness is K_IC = sigma_f sqrt(pi c) F, fitted over the crack lengths by least squares
(:func:`fit_toughness`).

Linear prediction. Before the first break the plate is linear elastic (strains below eps_c; the
geometric nonlinearity is of that order), so the grip displacement at which the most stretched
spring reaches RC follows from one sparse linear solve (:func:`linear_plate`). Where that first
break is unstable (it is for these cracks: the whole ligament breaks in the same increment) it is
the failure load, to the linearisation's O(eps_c) error; the engine's quasi-static peak must agree
with it to within one load increment plus that. The linear solve also gives plates far larger
than the engine runs here in minutes (:func:`size_series`): the toughness at large c / a.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from imagemech.io.datafile import LatticeData, write_data
from imagemech.scene import Clamp, QuasiStatic, Scene, Spring
from imagemech.studies import lattices
from imagemech.studies.engine import OK, Capabilities, run_scene

ROW = math.sqrt(3.0) / 2.0          # row spacing / a
CORRECTIONS = ("tada", "feddersen", "none")
CURVE_COLUMNS = ("ratio", "policy", "step", "strain", "stress", "displacement", "pe", "broken")
PhaseFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


# --- the plate ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class PlateSpec:
    """A gripped triangular-lattice plate with an optional crack of ``crack_springs`` cut springs on
    the middle row line: centred (``edge`` False, 2c = n a / 2, n odd) or from the left edge
    (depth n a / 2)."""

    nx: int
    ny: int
    a: float = 1.0
    crack_springs: int = 0
    edge: bool = False
    n_phases: int = 1
    phase_of: PhaseFunction | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.nx < 4 or self.ny < 4 or self.ny % 2:
            raise ValueError(f"plate needs nx >= 4 and an even ny >= 4 (the crack line is the middle one), "
                             f"got {self.nx} x {self.ny}")
        if self.a <= 0:
            raise ValueError(f"spacing a must be > 0, got {self.a}")
        if not 0 <= self.crack_springs < 2 * self.nx - 1:
            raise ValueError(f"crack_springs must be in [0, {2 * self.nx - 2}], got {self.crack_springs}")
        if self.crack_springs and not self.edge and self.crack_springs % 2 == 0:
            raise ValueError(f"a centre crack cuts an odd number of springs, got {self.crack_springs}")

    @property
    def width(self) -> float:
        return (self.nx - 0.5) * self.a

    @property
    def height(self) -> float:
        return (self.ny - 1) * ROW * self.a

    @property
    def crack_y(self) -> float:
        return (self.ny // 2 - 0.5) * ROW * self.a

    @property
    def centre_x(self) -> float:
        return 0.5 * (self.nx - 0.5) * self.a

    @property
    def crack_length(self) -> float:
        """2c for a centre crack, the depth for an edge crack."""
        return 0.5 * self.crack_springs * self.a

    @property
    def c(self) -> float:
        """Half-length of a centre crack (the depth of an edge crack)."""
        return self.crack_length if self.edge else 0.5 * self.crack_length

    @property
    def bottom_type(self) -> int:
        return self.n_phases + 1

    @property
    def top_type(self) -> int:
        return self.n_phases + 2


def ny_for(nx: int, aspect: float, a: float = 1.0) -> int:
    """The even row count whose height (ny - 1) sqrt(3)/2 a is nearest ``aspect`` x the width."""
    w = (nx - 0.5) * a
    ny = int(round(aspect * w / (ROW * a))) + 1
    return max(4, ny + (ny % 2))


def centre_crack_springs(ratio: float, nx: int) -> int:
    """The odd number of cut springs whose crack length n a / 2 is nearest ``ratio`` x W (2c / W)."""
    if ratio <= 0:
        return 0
    target = 2.0 * ratio * (nx - 0.5)       # 4c / a
    n = 2 * int(math.floor(0.5 * (target - 1.0) + 0.5)) + 1
    return max(1, min(n, 2 * nx - 3))


def crossing(pa: np.ndarray, pb: np.ndarray, y: float) -> np.ndarray:
    """Springs (end positions ``pa``, ``pb``: (M, 2)) that cross the horizontal line at ``y``."""
    return (np.minimum(pa[:, 1], pb[:, 1]) < y) & (np.maximum(pa[:, 1], pb[:, 1]) > y)


def crack_mask(spec: PlateSpec, pa: np.ndarray, pb: np.ndarray) -> np.ndarray:
    """The springs the crack removes."""
    if spec.crack_springs == 0:
        return np.zeros(len(pa), dtype=bool)
    mid = 0.5 * (pa[:, 0] + pb[:, 0])
    if spec.edge:
        inside = mid < spec.crack_length
    else:
        inside = np.abs(mid - spec.centre_x) < 0.25 * spec.crack_springs * spec.a
    return crossing(pa, pb, spec.crack_y) & inside


@dataclass
class Plate:
    spec: PlateSpec
    data: LatticeData
    removed: np.ndarray          # (n, 2) 0-based particle indices of the springs the crack removed
    row: np.ndarray              # (N,) row index of every particle

    @property
    def xy(self) -> np.ndarray:
        return self.data.x[:, :2]


def build_plate(spec: PlateSpec, *, title: str = "imagemech.studies plate") -> Plate:
    """Particles, grips, springs (typed by phase pair, a grip counting as phase 1) and the crack."""
    xy = lattices.triangular_sites(spec.nx, spec.ny, spec.a)
    row = np.rint(xy[:, 1] / (ROW * spec.a)).astype(np.int64)
    phase = np.ones(len(xy), dtype=np.int64)
    if spec.phase_of is not None:
        phase = np.asarray(spec.phase_of(xy[:, 0], xy[:, 1]), dtype=np.int64)
        if phase.shape != (len(xy),) or phase.min() < 1 or phase.max() > spec.n_phases:
            raise ValueError(f"phase_of must give one phase in 1..{spec.n_phases} per particle")
    types = phase.copy()
    types[row == 0] = spec.bottom_type
    types[row == spec.ny - 1] = spec.top_type
    phase[(row == 0) | (row == spec.ny - 1)] = 1
    pairs = np.array(sorted(cKDTree(xy).query_pairs(1.01 * spec.a)), dtype=np.int64).reshape(-1, 2)
    cut = crack_mask(spec, xy[pairs[:, 0]], xy[pairs[:, 1]])
    removed, pairs = pairs[cut], pairs[~cut]
    pa, pb = phase[pairs[:, 0]], phase[pairs[:, 1]]
    table = np.zeros((spec.n_phases + 1, spec.n_phases + 1), dtype=np.int64)
    for p in range(1, spec.n_phases + 1):
        for q in range(p, spec.n_phases + 1):
            table[p, q] = table[q, p] = lattices.pair_type(p, q, spec.n_phases)
    pos = np.column_stack([xy, np.zeros(len(xy))])
    box = np.array([[-spec.a, pos[:, 0].max() + spec.a], [-spec.a, pos[:, 1].max() + spec.a], [-0.5, 0.5]])
    data = LatticeData(
        ids=np.arange(1, len(pos) + 1, dtype=np.int64), types=types, x=pos, box=box,
        masses={t: 1.0 for t in range(1, spec.n_phases + 3)},
        bond_ids=np.arange(1, len(pairs) + 1, dtype=np.int64), bond_types=table[pa, pb], bonds=pairs + 1,
        natomtypes=spec.n_phases + 2, nbondtypes=lattices.n_pair_types(spec.n_phases),
        mol=np.ones(len(pos), dtype=np.int64), atom_style="bond", title=title)
    return Plate(spec, data, removed, row)


# --- fracture mechanics -------------------------------------------------------------------------

def lattice_modulus(k: float) -> float:
    """2D Young's modulus of the nearest-neighbour triangular lattice, 2 K / sqrt(3) (nu = 1/3)."""
    return 2.0 * k / math.sqrt(3.0)


def fracture_energy(k: float, a: float, eps_c: float) -> float:
    """G = K a eps_c^2: two cut springs per length a, K (a eps_c)^2 / 2 each (module docstring)."""
    return k * a * eps_c**2


def griffith_toughness(k: float, a: float, eps_c: float) -> float:
    """K_G = sqrt(E G)."""
    return math.sqrt(lattice_modulus(k) * fracture_energy(k, a, eps_c))


def counted_fracture_energy(plate: Plate, k: float, r0: float, rc: float) -> dict[str, float]:
    """G by a direct count on a built plate: the springs crossing the crack line (intact ones and
    those the crack removed), each with K (RC - R0)^2 / 2, per unit length of the line (W)."""
    ids = plate.data.bond_indices()
    xy = plate.xy
    pairs = np.vstack([ids, plate.removed]) if len(plate.removed) else ids
    n = int(crossing(xy[pairs[:, 0]], xy[pairs[:, 1]], plate.spec.crack_y).sum())
    return {"crossing_springs": n, "per_length": n / plate.spec.width,
            "G": n * 0.5 * k * (rc - r0) ** 2 / plate.spec.width}


def finite_width(alpha: np.ndarray | float, kind: str = "tada") -> np.ndarray:
    """F(alpha), alpha = 2c / W, of K_I = sigma sqrt(pi c) F for a centre crack in a plate of width W
    under remote tension. ``tada``: (1 - 0.025 alpha^2 + 0.06 alpha^4) sqrt(sec(pi alpha / 2)),
    within 0.1% for any alpha (Tada, Paris, Irwin, The Stress Analysis of Cracks Handbook, 3rd ed.,
    2000); ``feddersen``: sqrt(sec(pi alpha / 2)) (Feddersen, ASTM STP 410, 1967), within 0.3% of
    Tada's for alpha <= 0.7; ``none``: 1 (infinite plate)."""
    al = np.asarray(alpha, dtype=float)
    if kind == "none":
        return np.ones_like(al)
    sec = np.sqrt(1.0 / np.cos(0.5 * np.pi * al))
    if kind == "feddersen":
        return sec
    if kind == "tada":
        return (1.0 - 0.025 * al**2 + 0.06 * al**4) * sec
    raise ValueError(f"finite-width correction must be one of {CORRECTIONS}, got {kind!r}")


def apparent_toughness(sigma: np.ndarray | float, c: np.ndarray | float, width: float, kind: str = "tada") -> np.ndarray:
    """K = sigma sqrt(pi c) F(2c / W) of each specimen."""
    c = np.asarray(c, dtype=float)
    return np.asarray(sigma, dtype=float) * np.sqrt(np.pi * c) * finite_width(2.0 * c / width, kind)


@dataclass(frozen=True)
class ToughnessFit:
    k_ic: float                 # least squares of sigma_f against 1 / (sqrt(pi c) F)
    rms_rel: float              # rms relative residual of that fit
    slope: float                # d ln(sigma_f F) / d ln c (Griffith: -1/2)
    slope_stderr: float
    points: int
    correction: str


def fit_toughness(c: Sequence[float], sigma: Sequence[float], width: float, kind: str = "tada") -> ToughnessFit:
    """K_IC from sigma_f = K_IC / (sqrt(pi c) F(2c / W)) by least squares (one parameter), and the
    log-log slope of sigma_f F against c."""
    c, s = np.asarray(c, dtype=float), np.asarray(sigma, dtype=float)
    if len(c) < 2 or np.any(c <= 0) or np.any(s <= 0):
        raise ValueError("the fit needs at least two cracks with c > 0 and sigma_f > 0")
    f = finite_width(2.0 * c / width, kind)
    x = 1.0 / (np.sqrt(np.pi * c) * f)
    k = float(np.sum(x * s) / np.sum(x * x))
    rms = float(np.sqrt(np.mean((k * x / s - 1.0) ** 2)))
    lx, ly = np.log(c), np.log(s * f)
    if len(c) > 2:
        (slope, _), cov = np.polyfit(lx, ly, 1, cov=True)
        err = float(math.sqrt(cov[0, 0]))
    else:
        slope, err = float(np.polyfit(lx, ly, 1)[0]), float("nan")
    return ToughnessFit(k, rms, float(slope), err, len(c), kind)


# --- linear elasticity before the first break ---------------------------------------------------

@dataclass(frozen=True)
class LinearPlate:
    reaction: float            # grip reaction per unit grip displacement (force / length)
    stretch: np.ndarray        # (M,) spring stretch r - R0 per unit grip displacement (data's spring order)
    u_first_break: float       # grip displacement at which the first spring reaches RC
    first_spring: int          # its index (data's spring order)
    stress_first_break: float  # reaction at that displacement / W


def linear_plate(plate: Plate, springs: Mapping[int, Spring]) -> LinearPlate:
    """One sparse solve of the plate linearised about its unstressed state (springs at rest: the
    stiffness is K n n^T per spring): bottom grip y = 0, top grip y = 1, x free (one particle's x
    pinned against the rigid translation)."""
    data, spec = plate.data, plate.spec
    n = data.natoms
    b = data.bond_indices()
    xy = plate.xy
    d = xy[b[:, 1]] - xy[b[:, 0]]
    length = np.linalg.norm(d, axis=1)
    e = d / length[:, None]
    kk = np.array([springs[int(t)].k for t in data.bond_types])
    limit = np.array([springs[int(t)].cutoff(lv) - springs[int(t)].rest_length(lv)
                      for t, lv in zip(data.bond_types, length)])
    rows, cols, vals = [], [], []
    for p in range(2):
        for q in range(2):
            v = kk * e[:, p] * e[:, q]
            for i, j, s in ((b[:, 0], b[:, 0], 1.0), (b[:, 1], b[:, 1], 1.0), (b[:, 0], b[:, 1], -1.0),
                            (b[:, 1], b[:, 0], -1.0)):
                rows.append(2 * i + p)
                cols.append(2 * j + q)
                vals.append(s * v)
    stiff = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * n, 2 * n))
    bottom = np.flatnonzero(data.types == spec.bottom_type)
    top = np.flatnonzero(data.types == spec.top_type)
    fixed = np.zeros(2 * n, dtype=bool)
    fixed[2 * bottom + 1] = fixed[2 * top + 1] = True
    fixed[2 * bottom[0]] = True
    u = np.zeros(2 * n)
    u[2 * top + 1] = 1.0
    free = ~fixed
    rhs = -(stiff[free][:, fixed] @ u[fixed])
    u[free] = spla.spsolve(stiff[free][:, free].tocsc(), rhs)
    force = stiff @ u
    reaction = float(force[2 * top + 1].sum())
    du = u.reshape(-1, 2)
    stretch = np.einsum("ij,ij->i", du[b[:, 1]] - du[b[:, 0]], e)
    with np.errstate(divide="ignore"):
        u_break = np.where(stretch > 0, limit / stretch, np.inf)
    first = int(np.argmin(u_break))
    uc = float(u_break[first])
    return LinearPlate(reaction, stretch, uc, first, reaction * uc / spec.width)


def onset_release_rate(spec: PlateSpec, springs: Mapping[int, Spring], u: float) -> float:
    """The energy release rate at grip displacement ``u`` of a centre crack of ``spec`` growing by one
    spring at each tip: G = -dPi/d(2c) at fixed grips = u^2 / 2 (-d k / d(2c)), k the plate's linear
    stiffness (reaction per grip displacement), by a central difference over n - 2 and n + 2 cut
    springs (2c changes by a between them and n). Independent of any finite-width formula: at the
    first break sqrt(E G) is the stress intensity there."""
    n = spec.crack_springs
    if spec.edge or n < 3:
        raise ValueError("the release rate needs a centre crack of at least 3 cut springs")
    k = [linear_plate(build_plate(replace(spec, crack_springs=m)), springs).reaction for m in (n - 2, n + 2)]
    return 0.5 * u * u * (k[0] - k[1]) / (2.0 * spec.a)


def size_series(widths: Sequence[int], ratio: float, *, aspect: float, k: float, a: float, eps_c: float,
                correction: str = "tada") -> pd.DataFrame:
    """The linear first-break stress of self-similar plates (the same 2c/W and H/W) of growing width:
    the toughness as c / a grows."""
    kg = griffith_toughness(k, a, eps_c)
    spring = {1: Spring("leb", k, a, a * (1.0 + eps_c))}
    rows = []
    for nx in widths:
        spec = PlateSpec(nx=int(nx), ny=ny_for(int(nx), aspect, a), a=a,
                         crack_springs=centre_crack_springs(ratio, int(nx)))
        plate = build_plate(spec)
        lin = linear_plate(plate, spring)
        kapp = float(apparent_toughness(lin.stress_first_break, spec.c, spec.width, correction))
        g_onset = onset_release_rate(spec, spring, lin.u_first_break)
        rows.append({"nx": spec.nx, "ny": spec.ny, "particles": plate.data.natoms, "width": spec.width,
                     "height": spec.height, "c": spec.c, "c_over_a": spec.c / a, "alpha": 2 * spec.c / spec.width,
                     "stress_first_break": lin.stress_first_break, "k_apparent": kapp, "k_over_griffith": kapp / kg,
                     "g_onset_over_g": g_onset / fracture_energy(k, a, eps_c),
                     "k_energy_over_griffith": math.sqrt(lattice_modulus(k) * g_onset) / kg, "correction": correction})
    return pd.DataFrame(rows)


# --- the engine runs ----------------------------------------------------------------------------

@dataclass(frozen=True)
class GriffithSettings:
    nx: int = 80
    aspect: float = 1.5             # H / W
    a: float = 1.0
    k: float = 1.0
    eps_c: float = 0.01
    ftol_fraction: float = 1e-5     # FTOL = this x K (RC - R0), the breaking force
    maxiter: int = 200000
    increments_to_failure: int = 200  # load increments up to the linear first-break prediction
    overshoot: float = 1.5          # increments run to this x the prediction (the halt ends them sooner)
    halt: float = 0.5
    modulus_fraction: float = 0.2   # the uncracked plate is loaded to this x its first-break load
    modulus_increments: int = 5
    correction: str = "tada"

    @property
    def spring(self) -> Spring:
        return Spring("leb", self.k, self.a, self.a * (1.0 + self.eps_c))

    @property
    def breaking_force(self) -> float:
        return self.k * self.a * self.eps_c

    @property
    def ftol(self) -> float:
        return self.ftol_fraction * self.breaking_force

    @property
    def ny(self) -> int:
        return ny_for(self.nx, self.aspect, self.a)

    def spec(self, ratio: float) -> PlateSpec:
        return PlateSpec(nx=self.nx, ny=self.ny, a=self.a, crack_springs=centre_crack_springs(ratio, self.nx))


def plate_scene(plate: Plate, spring: Spring, path: Path, *, dload: float, increments: int, ftol: float,
                maxiter: int, policy: str, halt: float | None) -> Scene:
    """Both grips held along y and free along x; the top one moves by ``dload`` per increment."""
    spec = plate.spec
    clamps = (Clamp(spec.bottom_type, (None, 0.0, 0.0)), Clamp(spec.top_type, (None, 1.0, 0.0)))
    qs = QuasiStatic(dload=float(dload), increments=int(increments), ftol=float(ftol), maxiter=int(maxiter),
                     policy=policy)  # type: ignore[arg-type]
    return Scene(data_file=path, springs={1: spring}, dt=1.0, steps=0, clamps=clamps, thermo_every=1,
                 thermo_file="thermo.csv", halt_failure=halt, quasistatic=qs)


def curve(thermo: pd.DataFrame, spec: PlateSpec) -> pd.DataFrame:
    """Strain (top grip displacement / H) and stress (mean grip reaction / W) of every thermo row."""
    bot, top = spec.bottom_type, spec.top_type
    stress = 0.5 * (thermo[f"fy_{bot}"].abs() + thermo[f"fy_{top}"].abs()) / spec.width
    out = pd.DataFrame({"step": thermo["step"], "strain": thermo[f"dy_{top}"] / spec.height, "stress": stress,
                        "displacement": thermo[f"dy_{top}"], "pe": thermo["pe"], "broken": thermo["broken"]})
    for col in ("iterations", "breaks", "fmax", "converged"):
        if col in thermo:
            out[col] = thermo[col]
    return out


def analyse_failure(cv: pd.DataFrame, spring: Spring, a: float) -> dict[str, Any]:
    """Peak stress, its bracket, and the energy balance of the increment that broke the plate."""
    k = int(cv["stress"].to_numpy().argmax())
    peak = float(cv["stress"].iloc[k])
    out: dict[str, Any] = {"peak_stress": peak, "peak_strain": float(cv["strain"].iloc[k]),
                           "peak_increment": int(cv["step"].iloc[k]), "broken_at_peak": int(cv["broken"].iloc[k])}
    broke = cv.index[cv["broken"] > 0]
    out["first_break_increment"] = int(cv["step"].loc[broke[0]]) if len(broke) else None
    out["failed"] = bool(k + 1 < len(cv) and cv["stress"].iloc[k + 1] < peak)
    if out["failed"]:
        u0, u1 = float(cv["displacement"].iloc[k]), float(cv["displacement"].iloc[k + 1])
        # linear up to the break: the critical load lies between this increment and the next
        out["peak_stress_upper"] = peak * u1 / u0
        pe_before = float(cv["pe"].iloc[k]) * (u1 / u0) ** 2
        n = int(cv["broken"].iloc[k + 1] - cv["broken"].iloc[k])
        surface = n * 0.5 * spring.k * (spring.rc - spring.r0) ** 2  # type: ignore[operator]
        out.update(breaks_at_failure=n, energy_released=pe_before - float(cv["pe"].iloc[k + 1]),
                   surface_energy=surface,
                   released_over_surface=(pe_before - float(cv["pe"].iloc[k + 1])) / surface if surface else None,
                   stress_after=float(cv["stress"].iloc[k + 1]))
    else:
        out["peak_stress_upper"] = None
    if "converged" in cv:
        out["converged"] = bool((cv["converged"] == 1).all())
        out["iterations"] = int(cv["iterations"].sum())
    return out


def run_plate(settings: GriffithSettings, ratio: float, policy: str, workdir: Path | str, *, caps: Capabilities,
              threads: int = 1) -> tuple[dict[str, Any], pd.DataFrame]:
    """One plate (``ratio`` = 2c / W; 0: the uncracked plate, loaded elastically for the modulus)
    quasi-statically to failure; its row and its stress-strain curve."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    st = settings
    spec = st.spec(ratio)
    plate = build_plate(spec, title=f"griffith plate 2c/W {ratio:g}")
    path = write_data(workdir / "plate.data", plate.data)
    lin = linear_plate(plate, {1: st.spring})
    if spec.crack_springs == 0:
        dload = st.modulus_fraction * lin.u_first_break / st.modulus_increments
        increments, halt = st.modulus_increments, None
    else:
        dload = lin.u_first_break / st.increments_to_failure
        increments, halt = int(math.ceil(st.overshoot * st.increments_to_failure)), st.halt
    scene = plate_scene(plate, st.spring, path, dload=dload, increments=increments, ftol=st.ftol,
                        maxiter=st.maxiter, policy=policy, halt=halt)
    out = run_scene(scene, workdir / "run", binary=caps.binary, caps=caps, threads=threads,
                    header=f"griffith 2c/W {ratio:g} break {policy}")
    e_lat = lattice_modulus(st.k)
    row: dict[str, Any] = {
        "ratio": ratio, "policy": policy, "nx": spec.nx, "ny": spec.ny, "particles": plate.data.natoms,
        "springs": plate.data.nbonds, "cut_springs": len(plate.removed), "width": spec.width, "height": spec.height,
        "c": spec.c, "c_over_a": spec.c / spec.a, "alpha": 2 * spec.c / spec.width, "dload": dload,
        "increments": increments, "ftol": st.ftol, "status": out.status, "wall_s": out.wall_s,
        "modulus_linear": lin.reaction * spec.height / spec.width, "modulus_lattice": e_lat,
        "linear_stress": lin.stress_first_break if spec.crack_springs else None,
        "message": out.message}
    if not out.ok or out.thermo is None:
        return row, pd.DataFrame()
    cv = curve(out.thermo, spec)
    cv.insert(0, "ratio", ratio)
    cv.insert(1, "policy", policy)
    if spec.crack_springs == 0:
        last = cv.iloc[-1]
        row["modulus_engine"] = float(last["stress"] / last["strain"])
        row["broken_at_peak"] = int(last["broken"])
        row["converged"] = bool((cv["converged"] == 1).all())
        row["iterations"] = int(cv["iterations"].sum())
        return row, cv
    row.update(analyse_failure(cv, st.spring, st.a))
    kg = griffith_toughness(st.k, st.a, st.eps_c)
    row["engine_over_linear"] = row["peak_stress"] / lin.stress_first_break
    row["k_apparent"] = float(apparent_toughness(row["peak_stress"], spec.c, spec.width, st.correction))
    row["k_over_griffith"] = row["k_apparent"] / kg
    if spec.crack_springs >= 3:
        g_onset = onset_release_rate(spec, {1: st.spring}, lin.u_first_break)
        row["g_onset_over_g"] = g_onset / fracture_energy(st.k, st.a, st.eps_c)
        row["k_energy_over_griffith"] = math.sqrt(e_lat * g_onset) / kg
    return row, cv


def plate_name(ratio: float, policy: str) -> str:
    return f"{ratio:g}-{policy}"


def plates(section: Mapping[str, Any]) -> list[tuple[float, str]]:
    """(2c/W, break policy) of every engine run of a validated griffith section: the uncracked plate
    (first policy), then every crack with every policy (the first policy is the one fitted)."""
    pols = [str(p) for p in section["policies"]]
    return [(0.0, pols[0])] + [(float(r), p) for p in pols for r in section["cracks"]]


def settings_of(section: Mapping[str, Any]) -> GriffithSettings:
    keys = GriffithSettings.__dataclass_fields__
    return GriffithSettings(**{k: v for k, v in section.items() if k in keys})


# --- tables and the figure ----------------------------------------------------------------------

def fits(rows: pd.DataFrame, st: GriffithSettings, policy: str) -> pd.DataFrame:
    """K_IC and the log-log slope for each finite-width correction, against sqrt(E G)."""
    kg = griffith_toughness(st.k, st.a, st.eps_c)
    cracked = rows[(rows["ratio"] > 0) & (rows["policy"] == policy) & (rows["status"] == OK)]
    out = []
    for source, col in (("engine", "peak_stress"), ("linear", "linear_stress")):
        for kind in CORRECTIONS:
            if len(cracked) < 2:
                continue
            f = fit_toughness(cracked["c"], cracked[col], float(cracked["width"].iloc[0]), kind)
            out.append({"source": source, "correction": kind, "points": f.points, "k_ic": f.k_ic,
                        "k_griffith": kg, "k_ic_over_griffith": f.k_ic / kg, "rms_rel": f.rms_rel,
                        "slope": f.slope, "slope_stderr": f.slope_stderr,
                        "c_over_a_min": float(cracked["c_over_a"].min()), "c_over_a_max": float(cracked["c_over_a"].max())})
    return pd.DataFrame(out)


def figure(rows: pd.DataFrame, curves: pd.DataFrame, sizes: pd.DataFrame, st: GriffithSettings, policy: str,
           path: str | Path) -> None:
    """Failure stress against c (log-log, with the fit and Griffith's line), the toughness against
    c / a (engine and the linear size series), and the stress-strain curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    kg = griffith_toughness(st.k, st.a, st.eps_c)
    cracked = rows[(rows["ratio"] > 0) & (rows["policy"] == policy) & (rows["status"] == OK)].sort_values("c")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    ax = axes[0]
    if len(cracked):
        w = float(cracked["width"].iloc[0])
        f = finite_width(2 * cracked["c"] / w, st.correction)
        ax.loglog(cracked["c"], cracked["peak_stress"] * f, "o", label="engine: sigma_f F")
        ax.loglog(cracked["c"], cracked["linear_stress"] * f, "x", label="linear first break: sigma F")
        cc = np.geomspace(float(cracked["c"].min()) * 0.8, float(cracked["c"].max()) * 1.25, 50)
        if len(cracked) >= 2:
            fit = fit_toughness(cracked["c"], cracked["peak_stress"], w, st.correction)
            ax.loglog(cc, fit.k_ic / np.sqrt(np.pi * cc), "-",
                      label=f"K_IC / sqrt(pi c), K_IC = {fit.k_ic / kg:.2f} K_G (slope {fit.slope:.2f})")
        ax.loglog(cc, kg / np.sqrt(np.pi * cc), "--", label="Griffith sqrt(E G) / sqrt(pi c)")
    ax.set_xlabel("half crack length c")
    ax.set_ylabel(f"failure stress x F(2c/W) ({st.correction})")
    ax.legend(fontsize=7)
    ax = axes[1]
    if len(sizes):
        ax.semilogx(sizes["c_over_a"], sizes["k_over_griffith"], "s-",
                    label=f"linear first break, 2c/W ~ {sizes['alpha'].iloc[-1]:.2f}, growing plates: sigma sqrt(pi c) F")
        ax.semilogx(sizes["c_over_a"], sizes["k_energy_over_griffith"], "^--", label="the same: sqrt(E G_onset) (compliance)")
    if len(cracked):
        ax.semilogx(cracked["c_over_a"], cracked["k_over_griffith"], "o", label=f"engine, W = {cracked['width'].iloc[0]:g} a")
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("c / a")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("K at failure / sqrt(E G)")
    ax.legend(fontsize=7, loc="lower right")
    for a_ in axes[:2]:
        a_.xaxis.set_major_formatter(ScalarFormatter())
        a_.xaxis.set_minor_formatter(NullFormatter())
    ax = axes[2]
    for ratio, g in curves[curves["policy"] == policy].groupby("ratio"):
        ax.plot(g["strain"], g["stress"], lw=1, label=f"2c/W = {ratio:g}" if ratio else "uncracked")
    ax.set_xlabel("strain (grip displacement / H)")
    ax.set_ylabel("stress (reaction / W)")
    ax.legend(fontsize=7)
    fig.suptitle(f"centre-cracked triangular lattice plates, quasi-static, break {policy}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- claims and the workflow's rule functions ---------------------------------------------------

def linear_tolerance(st: GriffithSettings) -> float:
    """How far the engine's peak may lie from the linear first-break stress: one load increment
    (the peak is the last increment before the break) plus eps_c (the geometric nonlinearity the
    linearisation drops is of the order of the strain, below eps_c)."""
    return 1.0 / st.increments_to_failure + st.eps_c


def checks(rows: pd.DataFrame, fit: pd.DataFrame, st: GriffithSettings, policy: str, *, tolerance: float,
           slope_tolerance: float) -> pd.DataFrame:
    """The study's claims: each engine peak against its linear first-break stress, the log-log
    slope against -1/2, and K_IC against sqrt(E G)."""
    out = []
    tol = linear_tolerance(st)
    for _, r in rows[(rows["ratio"] > 0) & (rows["policy"] == policy)].iterrows():
        v = r.get("engine_over_linear")
        ok = r["status"] == OK and v is not None and not pd.isna(v) and abs(v - 1.0) <= tol
        out.append({"study": "griffith", "name": f"2c/W = {r['alpha']:.3f} (break {policy}): engine peak / linear first break",
                    "value": v, "tolerance": f"1 +- {tol:.3g}", "passed": bool(ok)})
    main = fit[(fit["source"] == "engine") & (fit["correction"] == st.correction)]
    if len(main):
        m = main.iloc[0]
        out.append({"study": "griffith", "name": f"log-log slope of sigma_f F against c ({st.correction})",
                    "value": m["slope"], "tolerance": f"-0.5 +- {0.5 * slope_tolerance:.3g}",
                    "passed": bool(abs(m["slope"] + 0.5) <= 0.5 * slope_tolerance)})
        out.append({"study": "griffith", "name": f"fitted K_IC / sqrt(E G) ({st.correction})",
                    "value": m["k_ic_over_griffith"], "tolerance": f"1 +- {tolerance:g}",
                    "passed": bool(abs(m["k_ic_over_griffith"] - 1.0) <= tolerance)})
    return pd.DataFrame(out, columns=["study", "name", "value", "tolerance", "passed"])


def parse_plate(name: str) -> tuple[float, str]:
    ratio, _, policy = name.partition("-")
    return float(ratio), policy


def plate_step(binary: str, settings: Mapping[str, Any], plate: str, result: str, curve: str, threads: int = 1) -> None:
    """Rule ``study_griffith_plate``: one plate to failure (or, 2c/W = 0, elastically)."""
    import shutil

    from imagemech.analysis.tables import write_table
    from imagemech.studies.engine import probe
    from imagemech.studies.steps import _json_out, _scratch

    ratio, policy = parse_plate(plate)
    work = _scratch(result, f"griffith-{plate}")
    row, cv = run_plate(settings_of(settings), ratio, policy, work, caps=probe(binary), threads=int(threads))
    write_table(cv if len(cv) else pd.DataFrame(columns=list(CURVE_COLUMNS)), curve)
    _json_out(result, row)
    shutil.rmtree(work, ignore_errors=True)


def sizes_step(settings: Mapping[str, Any], sizes: str) -> None:
    """Rule ``study_griffith_sizes``: the linear first-break toughness of growing plates."""
    from imagemech.analysis.tables import write_table

    st = settings_of(settings)
    df = size_series(settings["size_series"], float(settings["size_crack"]), aspect=st.aspect, k=st.k, a=st.a,
                     eps_c=st.eps_c, correction=st.correction)
    write_table(df, sizes)


def table_step(results: Sequence[str], curves: Sequence[str], sizes: str, settings: Mapping[str, Any], table: str,
               fits_out: str, curves_out: str, checks_out: str, plot: str) -> None:
    """Rule ``study_griffith_table``: the plates, the toughness fits, the claims, the figure."""
    import json

    from imagemech.analysis.tables import write_table

    st = settings_of(settings)
    policy = str(settings["policies"][0])
    rows = pd.DataFrame([json.loads(Path(r).read_text(encoding="utf-8")) for r in results])
    cvs = pd.concat([pd.read_csv(c) for c in curves], ignore_index=True)
    sz = pd.read_csv(sizes)
    write_table(rows, table)
    write_table(cvs, curves_out)
    fit = fits(rows, st, policy)
    write_table(fit, fits_out)
    write_table(checks(rows, fit, st, policy, tolerance=float(settings["tolerance"]),
                       slope_tolerance=float(settings["slope_tolerance"])), checks_out)
    figure(rows, cvs, sz, st, policy, plot)
