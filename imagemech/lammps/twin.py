"""The workflow's LAMMPS twin of a scene: the matched dynamic input, or the quasi-static driver.

Rule ``lammps`` (workflow/rules/lammps.smk) calls :func:`lammps_twin_step`.  A scene whose
scene.json has ``quasistatic`` runs :func:`imagemech.lammps.quasistatic.run_quasistatic`; it
leaves the files the compare stage reads where the dynamic twin leaves them: the thermo CSV in
CuLSM's layout, the final data file (broken springs left out), the dumps, ``run.json``, and
beside them ``broken.csv`` (the springs in the order they broke).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import platform
from pathlib import Path
from typing import Any

from imagemech.lammps.quasistatic import MINIMIZERS, run_quasistatic
from imagemech.scene import Scene, SceneError

log = logging.getLogger(__name__)
BROKEN_CSV = "broken.csv"


def lammps_twin_step(scene_json: str, thermo: str, final: str, dumps: str, run: str, ranks: int,
                     method: str, neighbor: str, minimizer: str = "fire") -> None:
    """Rule ``lammps``: the scene's LAMMPS twin, dynamic or quasi-static."""
    from imagemech.pipeline.scenes import load_scene

    scene = load_scene(scene_json)
    if scene.quasistatic is None:
        from imagemech.pipeline.runs import lammps_step

        lammps_step(scene_json=scene_json, thermo=thermo, final=final, dumps=dumps, run=run, ranks=ranks,
                    method=method, neighbor=neighbor)
        return
    quasistatic_twin(scene, thermo=thermo, final=final, dumps=dumps, run=run, ranks=ranks, minimizer=minimizer)


def quasistatic_twin(scene: Scene, *, thermo: str, final: str, dumps: str, run: str, ranks: int = 1,
                     minimizer: str = "fire") -> dict[str, Any]:
    """The quasi-static twin in the folder of ``thermo``; returns what it writes to ``run``."""
    if minimizer not in MINIMIZERS:
        raise SceneError(f"lammps quasistatic minimizer must be one of {MINIMIZERS}, got {minimizer!r}")
    if ranks != 1:
        log.info("the quasi-static twin runs on one rank (asked for %d)", ranks)
    workdir = Path(thermo).resolve().parent
    Path(dumps).mkdir(parents=True, exist_ok=True)
    scene = dataclasses.replace(scene, write_data=str(Path(final).resolve()))
    res = run_quasistatic(scene, workdir, minimizer=minimizer, thermo_csv=Path(thermo).resolve(),  # type: ignore[arg-type]
                          broken_csv=BROKEN_CSV)
    qs = scene.quasistatic
    assert qs is not None
    last = int(res.thermo["step"].iloc[-1])
    doc = {"engine": "lammps", "version": res.version, "provenance": res.thermo.attrs.get("provenance", ""),
           "ranks": 1, "method": f"quasistatic {minimizer}", "policy": qs.policy, "wall_s": res.wall_s,
           "steps": qs.increments, "steps_run": last, "halted": res.halted,
           "iterations": int(res.thermo["iterations"].sum()), "breaks": int(len(res.broken)),
           "converged": bool(res.thermo["converged"].all()), "broken": str(res.broken_csv),
           "input": str(res.input_path), "log": str(res.log_path), "machine": platform.node()}
    Path(run).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
    log.info("lammps quasistatic (%s): %d of %d increments, %d FIRE/CG iterations, %d springs broken in %.2f s",
             minimizer, last, qs.increments, doc["iterations"], doc["breaks"], res.wall_s)
    return doc
