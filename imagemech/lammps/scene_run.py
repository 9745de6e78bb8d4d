"""Run a Scene through LAMMPS: derived data file if needed, matched input, run, thermo CSV."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from imagemech.io.datafile import LatticeData, read_data, write_data
from imagemech.io.thermo import read_lammps_log, write_thermo_csv
from imagemech.lammps.input import NeighborSetting, thermo_columns, to_lammps_input
from imagemech.lammps.runner import LammpsError, LammpsRun, run
from imagemech.lammps.styles import BondTypeMap, BreakMethod, bond_type_map
from imagemech.scene import Scene


@dataclass(frozen=True)
class LammpsSceneResult:
    run: LammpsRun
    thermo: pd.DataFrame
    thermo_csv: Path
    type_map: BondTypeMap
    workdir: Path


def write_lammps_data(data: LatticeData, type_map: BondTypeMap, path: Path | str) -> Path:
    """``data`` with its springs renumbered to the LAMMPS bond types of ``type_map``."""
    derived = dataclasses.replace(data, bond_types=type_map.per_bond.copy(),
                                  nbondtypes=len(type_map.types))
    return write_data(path, derived, title=f"{data.title} (LAMMPS bond types split by imagemech)")


def run_lammps_scene(scene: Scene, workdir: Path | str, *, nranks: int = 1,
                     method: BreakMethod = "shiftcut+break", neighbor: NeighborSetting = "paper4",
                     timeout_s: float | None = None) -> LammpsSceneResult:
    """Run ``scene`` with LAMMPS in ``workdir``; thermo CSV in CuLSM's layout at ``scene.thermo_file``."""
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    data = read_data(scene.data_file)
    tmap = bond_type_map(scene, data, method)
    data_file = None
    if not tmap.is_identity:
        data_file = write_lammps_data(data, tmap, workdir / "lammps_bond_types.data")
    text = to_lammps_input(scene, data=data, method=method, neighbor=neighbor,
                           data_file=data_file, type_map=tmap)
    kwargs = {"timeout_s": timeout_s} if timeout_s else {}
    result = run(text, workdir, nranks, **kwargs)
    thermo = read_lammps_log(result.log_path)
    cols = thermo_columns(scene)
    missing = [c for c in cols if c not in thermo.columns]
    if missing:
        raise LammpsError(f"{result.log_path}: thermo lacks columns {missing}")
    thermo = thermo[cols]
    provenance = (f"lammps {result.version} ranks {nranks} method {method} neighbor {neighbor} "
                  f"input {result.input_path.name}")
    csv = write_thermo_csv(thermo, workdir / scene.thermo_file, provenance)
    thermo.attrs["provenance"] = provenance
    return LammpsSceneResult(result, thermo, csv, tmap, workdir)
