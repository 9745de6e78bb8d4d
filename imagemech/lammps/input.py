"""The LAMMPS input matched to a :class:`~imagemech.scene.Scene` (same forces, same outputs).

Layout of the input: units lj, dimension 2, atom_style bond, boundary s s p; the bond styles of
:mod:`imagemech.lammps.styles`; ``fix move linear`` per clamp type (NULL components integrated
like ``fix nve``), ``fix nve`` for the rest, ``fix viscous`` for damping; ``compute stress/atom
NULL``; dumps of the scene's columns at the same steps (17 significant digits, sorted by id); a
thermo line renamed to CuLSM's CSV columns (``thermo_modify norm no``):
``step time pe ke etotal intact broken`` and per clamp type ``dx_T dy_T`` (displacement since
the start, prescribed components only) and ``fx_T fy_T`` (sum of the spring forces on the type:
the reaction).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np

from imagemech.io.datafile import LatticeData, read_data
from imagemech.lammps.styles import BondTypeMap, BreakMethod, bond_type_map
from imagemech.scene import STRESS_COLUMNS, Scene, SceneError

NeighborSetting = Literal["paper4", "paper100"]
NEIGHBOR_SETTINGS: dict[str, tuple[float, str]] = {
    # communication cutoff (in units of the spring length r0) and neigh_modify arguments:
    # the paper's Fig. 7 settings.  "paper100": r_comm = 100 r0, rebuild every 10 steps;
    # "paper4": r_comm = 4 r0, never rebuilt (Tn = infinity) except when a fix forces it
    # (fix bond/break does, in each step where it deletes a spring).
    "paper100": (100.0, "every 10 delay 0 check no"),
    "paper4": (4.0, "once yes"),
}
_STRESS_INDEX = {c: i + 1 for i, c in enumerate(STRESS_COLUMNS)}


def _num(x: float) -> str:
    return repr(float(x))


def lammps_dump_pattern(pattern: str) -> str:
    """CuLSM writes ``%d`` for the step; LAMMPS uses ``*``."""
    return pattern.replace("%d", "*")


def reference_length(data: LatticeData) -> float:
    """The r0 that the neighbour settings scale with: median initial spring length."""
    if data.nbonds == 0:
        raise SceneError(f"{data.source}: no springs, so no reference length for the neighbour settings")
    return float(np.median(data.bond_lengths()))


def thermo_columns(scene: Scene) -> list[str]:
    """The CuLSM thermo CSV header for ``scene`` (same names as the LAMMPS log after colname)."""
    cols = ["step", "time", "pe", "ke", "etotal", "intact", "broken"]
    axes = "xyz"[: scene.dimension]
    for c in sorted(scene.clamps, key=lambda c: c.type):
        cols += [f"d{a}_{c.type}" for k, a in enumerate(axes) if c.velocity[k] is not None]
        cols += [f"f{a}_{c.type}" for a in axes]
    return cols


# Beyond this many distinct cutoffs the exact per-type count (one histogram per cutoff) gives way
# to the energy-zero count (see _spring_count_lines); only lecs types split by length get there.
MAX_EXACT_CUTOFFS = 8


def _spring_count_lines(scene: Scene, data: LatticeData, tmap: BondTypeMap, method: BreakMethod,
                        every: int) -> list[str]:
    """Variables ``pe``, ``intact`` and ``broken`` with CuLSM's meaning.

    CuLSM counts a spring as broken while it carries no force: deleted (leb, lecs) or beyond RC
    but not deleted (a cut spring, or with ``shiftcut+break`` a spring whose deletion bond/break
    postponed: it deletes one spring per particle per step).  LAMMPS' ``bonds`` counts existing
    bonds, so the existing ones beyond their cutoff are added.  They are counted per LAMMPS bond
    type with the comparison harmonic/shift/cut itself makes (``r > rc``): for each distinct
    cutoff θ, ``compute bond/local`` evaluates ``d > θ`` per bond and ``fix ave/histo/weight``
    sums it per bond type; type t takes the sum of its own θ = RC_t.  The same per-type counts
    make PE exact: harmonic/shift/cut gives each engaged breakable spring -Umin, added back only
    for engaged springs.  Histograms run every gcd(thermo interval, steps) steps, so at every
    thermo step including the last.

    With more than MAX_EXACT_CUTOFFS cutoffs (lecs split by length) the count falls back to the
    bonds with zero harmonic/shift/cut energy, which also counts an engaged spring at exactly
    r = RC or r = 2 R0 - RC, and PE then carries +Umin per postponed deletion.  ``harmonic+break``
    counts disengaged cut springs only (its harmonic springs pull until deleted); ``bpm`` has no
    cut springs and no postponed deletion, so ``broken`` is the number of deleted springs.
    """
    g = math.gcd(every, scene.steps) or every
    nt = len(tmap.types)
    # LAMMPS types that can exist while carrying no force, with their cutoff
    watched = {t: bt.rc for t, bt in enumerate(tmap.types, start=1)
               if bt.style != "unused" and bt.lammps_style(method) == "harmonic/shift/cut"}
    cutoffs = sorted(set(watched.values()))
    lines = ["compute nbonds all count/type bond"]
    off: dict[int, str] = {}       # LAMMPS type -> expression of its existing-but-disengaged count
    total_off = ""
    if watched and len(cutoffs) <= MAX_EXACT_CUTOFFS:
        lines += ["variable bond_dist internal 0.0", "compute bond_type all property/local btype"]
        for j, rc in enumerate(cutoffs, start=1):
            lines += [f"variable beyond_{j} equal v_bond_dist>{_num(rc)}",
                      f"compute beyond_{j} all bond/local v_beyond_{j} set dist bond_dist"]
        # LAMMPS bug workaround: the fix ave/histo/weight constructor compares the two computes'
        # size_local_rows, which Compute's constructor leaves uninitialised and only init()
        # sets, so without a run before it the check fails at random ("value and weight vector
        # lengths do not match").  A set-up-only run initialises them; it moves nothing.
        lines += ["thermo_style custom step", "run 0 post no"]
        lines += [f"fix beyond_{j} all ave/histo/weight {g} 1 {g} 0.5 {nt + 0.5} {nt} "
                  f"c_bond_type c_beyond_{j} mode vector kind local" for j in range(1, len(cutoffs) + 1)]
        for t, rc in watched.items():
            off[t] = f"f_beyond_{cutoffs.index(rc) + 1}[{t}][2]"
        total_off = "".join("+" + e for e in off.values())
    elif watched and method == "shiftcut+break":
        lines += ["compute bond_energy all bond/local engpot",
                  f"fix disengaged all ave/histo {g} 1 {g} -1e-300 1e-300 1 c_bond_energy "
                  "mode vector kind local beyond ignore"]
        total_off = "+f_disengaged[1][2]"
    lines.append(f"variable broken equal {data.nbonds}-bonds{total_off}")
    lines.append(f"variable intact equal {data.nbonds}-v_broken")
    # harmonic/shift/cut gives -Umin per engaged spring; CuLSM's leb/lecs energy has no offset
    corr = []
    for t, bt in enumerate(tmap.types, start=1):
        if bt.uses_bond_break(method) and bt.lammps_style(method) == "harmonic/shift/cut":
            engaged = f"(c_nbonds[{t}]-{off[t]})" if t in off else f"c_nbonds[{t}]"
            corr.append(f"{_num(bt.umin)}*{engaged}")
    lines.append("variable pe equal pe" + "".join("+" + c for c in corr))
    lines.append("variable etotal equal v_pe+ke")
    return lines


def to_lammps_input(scene: Scene, *, data: LatticeData | None = None,
                    method: BreakMethod = "shiftcut+break", neighbor: NeighborSetting = "paper4",
                    data_file: Path | str | None = None, type_map: BondTypeMap | None = None,
                    header: str = "") -> str:
    """LAMMPS input text matched to ``scene``.

    ``data`` defaults to reading ``scene.data_file``.  If ``type_map`` splits a lecs type (see
    :func:`imagemech.lammps.styles.bond_type_map`), ``data_file`` must name a data file written
    with those LAMMPS bond types (:func:`imagemech.lammps.scene_run.write_lammps_data` does it).
    """
    if neighbor not in NEIGHBOR_SETTINGS:
        raise SceneError(f"unknown neighbour setting {neighbor!r}; choose from {sorted(NEIGHBOR_SETTINGS)}")
    data = read_data(scene.data_file) if data is None else data
    tmap = bond_type_map(scene, data, method) if type_map is None else type_map
    if not tmap.is_identity and data_file is None:
        raise SceneError("lecs springs of differing initial lengths need split LAMMPS bond types: "
                         "pass data_file= written by write_lammps_data()")
    path = Path(data_file) if data_file is not None else scene.data_file
    present_types = set(np.unique(data.types).tolist())
    for c in scene.clamps:
        if c.type not in present_types:
            raise SceneError(f"{data.source}: clamp type {c.type} has no particles")
    if scene.dimension != 2:
        raise SceneError("the matched LAMMPS input is written for dimension 2 only")
    r0 = reference_length(data)
    cutoff, neigh = NEIGHBOR_SETTINGS[neighbor]
    styles = sorted({bt.lammps_style(method) for bt in tmap.types})
    bpm = "bpm/spring" in styles

    L: list[str] = [f"# LAMMPS input matched to a CuLSM scene by imagemech{(': ' + header) if header else ''}",
                    f"# break method {method}, neighbour setting {neighbor} (r0 = {r0!r})",
                    "units lj", "dimension 2", "boundary s s p", "atom_style bond",
                    # no spatial sorting: keeps the force summation order fixed during a run
                    "atom_modify map array sort 0 0.0"]
    if bpm:
        L.append("newton on off")  # bpm/spring with break yes requires newton_bond off
    L.append(f"read_data {path.resolve()}")
    # bond/break keeps 1-2 special lists; bpm needs lj 0 1 1 and coul 1 1 1.  No pair style is
    # defined, so special weights change no force.
    L.append("special_bonds lj 0 1 1 coul 1 1 1" if bpm else "special_bonds lj/coul 0 1 1")
    for t, m in sorted(scene.masses.items()):
        L.append(f"mass {t} {_num(m)}")
    if len(styles) == 1:
        L.append(f"bond_style {styles[0]}" + (" smooth no normalize no break yes" if bpm else ""))
        for t, bt in enumerate(tmap.types, start=1):
            L.append(f"bond_coeff {t} {bt.coeff_args(method)}")
    else:
        parts = [s + (" smooth no normalize no break yes" if s == "bpm/spring" else "") for s in styles]
        L.append("bond_style hybrid " + " ".join(parts))
        for t, bt in enumerate(tmap.types, start=1):
            L.append(f"bond_coeff {t} {bt.lammps_style(method)} {bt.coeff_args(method)}")
    L += [f"neighbor {_num(0.3 * r0)} bin", f"neigh_modify {neigh}",
          f"comm_modify cutoff {_num(cutoff * r0)}" + (" vel yes" if bpm else "")]

    # --- groups and integration ---
    L.append(f"timestep {_num(scene.dt)}")  # before fix move, which forbids a later change
    clamp_groups = [f"clamp_{c.type}" for c in sorted(scene.clamps, key=lambda c: c.type)]
    for c in sorted(scene.clamps, key=lambda c: c.type):
        L.append(f"group clamp_{c.type} type {c.type}")
    if clamp_groups:
        L.append("group mobile subtract all " + " ".join(clamp_groups))
    else:
        L.append("group mobile union all")
    if scene.damping > 0:
        # spring forces only, stored before fix viscous adds -gamma v: the reaction force
        L.append("fix springforce all store/force")
        L.append(f"fix damp all viscous {_num(scene.damping)}")
    for c in sorted(scene.clamps, key=lambda c: c.type):
        v = " ".join("NULL" if x is None else _num(x) for x in c.velocity)
        L.append(f"fix move_{c.type} clamp_{c.type} move linear {v}")
    L.append("fix integrate mobile nve")
    for t, bt in enumerate(tmap.types, start=1):
        if bt.uses_bond_break(method):
            L.append(f"fix break_{t} all bond/break 1 {t} {_num(bt.rc)}")

    # --- computes and thermo ---
    L.append("compute stress all stress/atom NULL")
    every = scene.thermo_every if scene.thermo_every else max(scene.steps, 1)
    L += _spring_count_lines(scene, data, tmap, method, every)
    force_src = "f_springforce[{a}]" if scene.damping > 0 else "f{x}"
    thermo = ["step", "time", "v_pe", "ke", "v_etotal", "v_intact", "v_broken"]
    rename = {"v_pe": "pe", "v_etotal": "etotal", "v_intact": "intact", "v_broken": "broken"}
    for c in sorted(scene.clamps, key=lambda c: c.type):
        t = c.type
        # CuLSM reports the displacement of prescribed components only (a free one differs per particle)
        fixed = [(a, x) for a, x in enumerate("xy", start=1) if c.velocity[a - 1] is not None]
        if fixed:
            L.append(f"compute disp_{t} clamp_{t} displace/atom")
            L.append(f"compute dmean_{t} clamp_{t} reduce ave " + " ".join(f"c_disp_{t}[{a}]" for a, _ in fixed))
        srcs = " ".join(force_src.format(a=a + 1, x=x) for a, x in enumerate("xy"))
        L.append(f"compute fsum_{t} clamp_{t} reduce sum {srcs}")
        for k, (_, x) in enumerate(fixed, start=1):
            # compute reduce of one input is a scalar, of several a vector
            ref = f"c_dmean_{t}[{k}]" if len(fixed) > 1 else f"c_dmean_{t}"
            L.append(f"variable d{x}_{t} equal {ref}")
            thermo.append(f"v_d{x}_{t}")
            rename[f"v_d{x}_{t}"] = f"d{x}_{t}"
        for a, x in enumerate("xy", start=1):
            L.append(f"variable f{x}_{t} equal c_fsum_{t}[{a}]")
            thermo.append(f"v_f{x}_{t}")
            rename[f"v_f{x}_{t}"] = f"f{x}_{t}"
    # raw LAMMPS values last, in the log only (not in the CSV): pe (thermo must tally pe for
    # v_pe to use it) and the number of existing bonds (bond/break's deletion lag shows there)
    thermo += ["pe", "bonds"]
    rename.update({"pe": "pe_lammps", "bonds": "bonds_lammps"})
    L.append("thermo_style custom " + " ".join(thermo))
    L.append("thermo_modify norm no format float %.17g lost error "
             + " ".join(f"colname {k} {v}" for k, v in rename.items()))
    L.append(f"thermo {every}")

    # --- dumps ---
    for n, d in enumerate(scene.dumps, start=1):
        cols = [f"c_stress[{_STRESS_INDEX[c]}]" if c in _STRESS_INDEX else c for c in d.columns]
        L.append(f"dump d{n} all custom {d.every} {lammps_dump_pattern(d.pattern)} " + " ".join(cols))
        names = " ".join(f"colname {lc} {c}" for lc, c in zip(cols, d.columns) if lc != c)
        L.append(f"dump_modify d{n} sort id format float %.17g" + (f" {names}" if names else ""))

    # --- halt at failure ---
    if scene.halt_failure is not None:
        mags = "+".join(f"sqrt(v_fx_{c.type}^2+v_fy_{c.type}^2)" for c in scene.clamps)
        L.append(f"variable freact equal {mags}")
        L.append(f"fix freact_history all vector {scene.thermo_every} v_freact")
        L.append("variable fpeak equal max(f_freact_history)")
        L.append(f"variable failed equal v_freact<{_num(scene.halt_failure)}*v_fpeak")
        L.append(f"fix halt_failure all halt {scene.thermo_every} v_failed > 0.5 error continue")

    L.append(f"run {scene.steps}")
    if scene.write_data:
        L.append(f"write_data {scene.write_data} nocoeff")
    return "\n".join(L) + "\n"
