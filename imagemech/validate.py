"""One call from a scene to the paper's validation outputs: both engines, tables and figures.

:func:`run_validation` runs a :class:`~imagemech.scene.Scene` through CuLSM and through the
matched LAMMPS input, then writes into ``outdir``:

==============================  ===========================================================
``energies.csv``                PE, KE per step and engine (long format, units, provenance)
``metrics.csv``                 every comparison number (energies, fields, fracture, curves)
``properties.csv``              material properties of each engine's stress-strain curve
``fig4b_energies.png``          PE/KE vs strain, both engines, relative differences
``fig5_fracture_patterns.png``  broken springs of both engines at the end of the run
``fig6_stress_strain_fields_stress.png`` / ``..._strain.png``  field maps at ``field_step``
``stress_strain_curves.png``    clamp-reaction stress vs grip strain, both engines
==============================  ===========================================================

CSV tables carry a ``unit`` column and provenance columns (engine versions, imagemech and
library versions, machine, data file SHA-256; the runs are deterministic, so no seed).
Command line: ``python -m imagemech.validate SCENE.yaml OUTDIR`` (the YAML holds the scene keys
of :func:`imagemech.scene.scene_from_mapping` and a ``validation`` mapping of the
:class:`ValidationSpec` fields).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.analysis.compare import (compare_energies, compare_fields, compare_fracture,
                                        compare_stress_strain, save_figure)
from imagemech.analysis.fields import stress_field, strain_field
from imagemech.analysis.fracture import broken_from_data
from imagemech.analysis.properties import (DEFAULT_MIN_FIT_R2, Side, clamp_separation, crack_length,
                                           lattice_cross_section, material_properties, properties_table,
                                           stress_strain_from_thermo)
from imagemech.analysis.tables import provenance, write_table
from imagemech.culsm import culsm_version, run_culsm_scene
from imagemech.io.datafile import read_data
from imagemech.io.dump import DumpFrame, read_dump_series
from imagemech.lammps.input import NeighborSetting
from imagemech.lammps.scene_run import run_lammps_scene
from imagemech.lammps.styles import BreakMethod
from imagemech.scene import Scene, SceneError, scene_from_mapping


@dataclass(frozen=True)
class ValidationSpec:
    """How to read the run: grips, modulus fit window, field maps."""

    left: Side                         # clamp type(s) of the left grip (first: gauge type)
    right: Side
    fit_window: tuple[float, float]    # strain window of the Young's modulus fit
    axis: str = "x"
    bins: tuple[int, int] = (12, 6)    # field-map grid (x, y)
    strain_cutoff: float = 1.2         # first-neighbour cutoff for the strain, units of r0
    atom_area: float | None = None     # per-particle area for stress (None: bin area)
    field_step: int | None = None      # dump step of the Fig. 6 maps (None: last before a break)
    failure_fraction: float = 0.1
    min_fit_r2: float = DEFAULT_MIN_FIT_R2  # the modulus needs a positive slope and this R^2
    startup_steps: int = 0             # steps of the grips' start-up transient the peak search skips
    nranks: int = 1
    method: BreakMethod = "shiftcut+break"
    neighbor: NeighborSetting = "paper4"
    threads: int | None = None         # CuLSM threads


@dataclass
class ValidationReport:
    outdir: Path
    metrics: pd.DataFrame
    properties: pd.DataFrame
    files: dict[str, Path] = field(default_factory=dict)

    def metric(self, name: str) -> float:
        row = self.metrics.loc[self.metrics["metric"] == name, "value"]
        if row.empty:
            raise KeyError(f"no metric {name!r}; have {sorted(self.metrics['metric'])}")
        return float(row.iloc[0])


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _frames_by_step(pattern: Path) -> dict[int, DumpFrame]:
    return {f.step: f for f in read_dump_series(pattern)}


def _stress_dump(scene: Scene):
    for d in scene.dumps:
        if all(c in d.columns for c in ("id", "x", "y", "sxx", "syy", "sxy")):
            return d
    raise SceneError("validation needs a dump with columns id x y sxx syy sxy (for the Fig. 6 maps)")


def _with_tables(scene: Scene) -> Scene:
    """The scene with thermo output and a final data file (the broken-spring sets)."""
    changes: dict[str, Any] = {}
    if not scene.thermo_every:
        changes["thermo_every"] = max(scene.steps // 100, 1)
    if not scene.write_data:
        changes["write_data"] = "final.data"
    return dataclasses.replace(scene, **changes) if changes else scene


def _long_energies(thermo: pd.DataFrame, strain: np.ndarray, engine: str) -> pd.DataFrame:
    parts = []
    for q in ("pe", "ke", "etotal"):
        parts.append(pd.DataFrame({"step": thermo["step"].to_numpy(), "strain": strain, "engine": engine,
                                   "quantity": q, "value": thermo[q].to_numpy(), "unit": "energy (lj)"}))
    return pd.concat(parts, ignore_index=True)


def run_validation(scene: Scene, spec: ValidationSpec, outdir: Path | str) -> ValidationReport:
    """Run both engines on ``scene`` and write the tables and figures listed in the module doc."""
    outdir = Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    scene = _with_tables(scene)
    dump = _stress_dump(scene)
    data = read_data(scene.data_file)

    cres = run_culsm_scene(scene, outdir / "culsm", threads=spec.threads)
    lres = run_lammps_scene(scene, outdir / "lammps", nranks=spec.nranks, method=spec.method,
                            neighbor=spec.neighbor)
    prov = provenance(culsm=cres.thermo.attrs.get("provenance", culsm_version()),
                      lammps=f"{lres.run.version} ranks {spec.nranks} method {spec.method} "
                             f"neighbor {spec.neighbor}",
                      data_file=str(scene.data_file), data_sha256=_sha256(scene.data_file), seed="none (deterministic)")

    # --- stress-strain curves and properties ---
    length0 = clamp_separation(data, spec.left, spec.right, spec.axis)
    width = lattice_cross_section(data, spec.axis)
    curves = {name: stress_strain_from_thermo(th, spec.left, spec.right, length0=length0, width=width,
                                              axis=spec.axis)
              for name, th in (("CuLSM", cres.thermo), ("LAMMPS", lres.thermo))}
    ss, fig = compare_stress_strain(curves["CuLSM"], curves["LAMMPS"], fit_window=spec.fit_window,
                                    failure_fraction=spec.failure_fraction, min_fit_r2=spec.min_fit_r2,
                                    startup_steps=spec.startup_steps)
    files = {"stress_strain": save_figure(fig, outdir, "stress_strain")}

    # --- energies (Fig. 4B) ---
    strain_of = (curves["CuLSM"].step, curves["CuLSM"].strain)
    en, fig = compare_energies(cres.thermo, lres.thermo, strain=strain_of)
    files["energies_figure"] = save_figure(fig, outdir, "energies")
    energies = pd.concat([_long_energies(cres.thermo, curves["CuLSM"].strain, "CuLSM"),
                          _long_energies(lres.thermo, curves["LAMMPS"].strain, "LAMMPS")], ignore_index=True)
    for k, v in prov.items():
        energies[k] = v
    files["energies"] = write_table(energies, outdir / "energies.csv")

    # --- fracture patterns (Fig. 5) ---
    broken = {name: broken_from_data(data, read_data(outdir / sub / scene.write_data))
              for name, sub in (("CuLSM", "culsm"), ("LAMMPS", "lammps"))}
    fr, fig = compare_fracture(data, broken["CuLSM"], broken["LAMMPS"])
    files["fracture_figure"] = save_figure(fig, outdir, "fracture")

    # --- fields (Fig. 6) ---
    cf = _frames_by_step(outdir / "culsm" / dump.pattern)
    lf = _frames_by_step(outdir / "lammps" / dump.pattern.replace("%d", "*"))
    steps = sorted(set(cf) & set(lf))
    if not steps:
        raise SceneError(f"the two engines' dumps {dump.pattern} share no step")
    step = spec.field_step if spec.field_step is not None else _last_step_before_break(steps, en.first_break_step)
    if step not in cf or step not in lf:
        raise SceneError(f"field_step {step} is not a dump step of both engines (have {steps})")
    ref = cf[min(steps)]
    extent = _extent(ref.positions)
    r0 = float(np.median(data.bond_lengths()))
    fields = {}
    for kind in ("stress", "strain"):
        fa, fb = (_field(kind, frames[step], ref, spec, r0, extent) for frames in (cf, lf))
        comp, fig = compare_fields(fa, fb)
        files[f"fields_{kind}"] = save_figure(fig, outdir, "fields", suffix=kind)
        fields[kind] = comp

    # --- tables ---
    rows = [("energy_max_rel_pe", en.max_rel_pe, "1"), ("energy_max_rel_ke", en.max_rel_ke, "1"),
            ("energy_max_rel_pe_before_break", en.max_rel_pe_before_break, "1"),
            ("energy_max_rel_ke_before_break", en.max_rel_ke_before_break, "1"),
            ("first_break_step", np.nan if en.first_break_step is None else en.first_break_step, "step"),
            ("fracture_jaccard", fr.jaccard, "1"), ("fracture_hausdorff", fr.hausdorff, "length (lj)"),
            ("broken_fraction_culsm", fr.broken_fraction_a, "1"), ("broken_fraction_lammps", fr.broken_fraction_b, "1"),
            ("broken_fraction_ratio", fr.broken_fraction_ratio, "1"),
            ("stress_strain_rel_l2", ss.rel_l2_stress, "1"), ("field_step", step, "step")]
    for kind, comp in fields.items():
        for name, l2, mrel in zip(comp.names, comp.rel_l2, comp.max_rel):
            rows += [(f"field_{name}_rel_l2", l2, "1"), (f"field_{name}_max_rel", mrel, "1")]
    metrics = pd.DataFrame(rows, columns=["metric", "value", "unit"])
    for k, v in prov.items():
        metrics[k] = v
    files["metrics"] = write_table(metrics, outdir / "metrics.csv")

    crack = {name: crack_length(data, b, spec.axis) for name, b in broken.items()}
    props = []
    for name, p, th in (("CuLSM", ss.properties_a, cres.thermo), ("LAMMPS", ss.properties_b, lres.thermo)):
        if crack[name] > 0:  # fracture energy needs a crack
            p = material_properties(curves[name], fit_window=spec.fit_window,
                                    failure_fraction=spec.failure_fraction, thermo=th,
                                    crack_length=crack[name], min_fit_r2=spec.min_fit_r2,
                                    startup_steps=spec.startup_steps)
        t = properties_table(p, {"engine": name, **prov})
        t["crack_length"] = crack[name]
        props.append(t)
    properties = pd.concat(props, ignore_index=True)
    files["properties"] = write_table(properties, outdir / "properties.csv")
    return ValidationReport(outdir, metrics, properties, files)


def _last_step_before_break(steps: Sequence[int], first_break: int | None) -> int:
    if first_break is None:
        return steps[-1]
    before = [s for s in steps if s < first_break]
    return before[-1] if before else steps[0]


def _extent(pos: np.ndarray) -> tuple[float, float, float, float]:
    lo, hi = pos[:, :2].min(axis=0), pos[:, :2].max(axis=0)
    pad = 1e-6 * np.maximum(hi - lo, 1.0)
    return (float(lo[0] - pad[0]), float(hi[0] + pad[0]), float(lo[1] - pad[1]), float(hi[1] + pad[1]))


def _field(kind: str, frame: DumpFrame, ref: DumpFrame, spec: ValidationSpec, r0: float,
           extent: tuple[float, float, float, float]):
    """Both fields binned at the reference positions, so both engines' particles share bins."""
    if not np.array_equal(frame.ids, ref.ids):
        raise SceneError(f"{frame.source}: particle ids differ from {ref.source}")
    if kind == "stress":
        return stress_field(frame, spec.bins, atom_area=spec.atom_area, extent=extent, positions=ref.positions)
    return strain_field(ref.positions, frame.positions, spec.strain_cutoff * r0, spec.bins, extent=extent)


def spec_from_mapping(cfg: Mapping[str, Any]) -> ValidationSpec:
    """A ValidationSpec from a YAML mapping (unknown keys are an error)."""
    known = {f.name for f in dataclasses.fields(ValidationSpec)}
    unknown = set(cfg) - known
    if unknown:
        raise SceneError(f"unknown validation keys: {sorted(unknown)}")
    for key in ("left", "right", "fit_window"):
        if key not in cfg:
            raise SceneError(f"validation lacks required key '{key}'")
    kw = dict(cfg)
    kw["fit_window"] = tuple(float(x) for x in kw["fit_window"])
    if "bins" in kw:
        kw["bins"] = tuple(int(x) for x in kw["bins"])
    return ValidationSpec(**kw)


def main(argv: Sequence[str] | None = None) -> int:
    import yaml

    ap = argparse.ArgumentParser(prog="python -m imagemech.validate", description=__doc__.splitlines()[0])
    ap.add_argument("config", type=Path, help="YAML: scene keys plus a 'validation' mapping")
    ap.add_argument("outdir", type=Path)
    args = ap.parse_args(argv)
    try:
        cfg = yaml.safe_load(args.config.read_text(encoding="utf-8")) or {}
        if not isinstance(cfg, dict):
            raise SceneError("the file must hold a mapping")
        vcfg = cfg.pop("validation", None)
        if vcfg is None:
            raise SceneError("no 'validation' mapping")
        scene = scene_from_mapping(cfg, base=args.config.parent)
        spec = spec_from_mapping(vcfg)
        report = run_validation(scene, spec, args.outdir)
    except (OSError, SceneError, yaml.YAMLError) as exc:
        print(f"{args.config}: {exc}", file=sys.stderr)
        return 2
    print(report.metrics[["metric", "value", "unit"]].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["ValidationSpec", "ValidationReport", "run_validation", "spec_from_mapping", "main"]
