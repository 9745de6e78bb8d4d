"""The rule functions of ``workflow/rules/studies.smk`` (called through imagemech.pipeline.smk.call).

Each writes its outputs atomically (tables through ``write_table``) and works in a scratch
folder beside its outputs that it removes when done, so a failed job leaves no half output.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imagemech.analysis.tables import write_table
from imagemech.pipeline.scenes import load_analysis, load_scene
from imagemech.pipeline.bench import cpu_model
from imagemech.studies import accuracy, accuracy_records, fig7, hardcases, stability
from imagemech.studies.config import accuracy_settings, stability_scene
from imagemech.studies.engine import probe

log = logging.getLogger(__name__)


def _json_out(path: str | Path, doc: Any) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2, default=_plain) + "\n", encoding="utf-8")
    tmp.replace(p)


def _plain(v: Any) -> Any:
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, pd.DataFrame):
        return v.to_dict("list")
    return str(v)


def _scratch(output: str | Path, name: str) -> Path:
    folder = Path(output).parent / f".work-{name}"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    return folder


# --- accuracy -----------------------------------------------------------------------------------

def accuracy_step(scene_json: str, binary: str, table: str, meta: str, settings: Mapping[str, Any]) -> None:
    """Rule ``study_accuracy``: the sweep of one scene."""
    caps = probe(binary)
    scene, analysis = load_scene(scene_json), load_analysis(scene_json)
    work = _scratch(table, analysis["name"])
    df, doc = accuracy.accuracy_scene(scene, analysis, accuracy_settings(settings), work, caps=caps)
    write_table(df, table)
    _json_out(meta, doc)
    shutil.rmtree(work, ignore_errors=True)
    log.info("accuracy %s: %d rows, %d ran", analysis["name"], len(df), int((df["status"] == "ok").sum()))


def accuracy_table_step(tables: Sequence[str], metas: Sequence[str], settings: Mapping[str, Any], table: str,
                        recommended: str, orders: str, pareto: str, convergence: str, records: str | None = None) -> None:
    """Rule ``study_accuracy_table``: one table (with the CUDA rows recorded on a GPU machine where
    this one has none), the order fits, the recommendations, two figures."""
    st = accuracy_settings(settings)
    df = pd.concat([pd.read_csv(t) for t in tables], ignore_index=True)
    recorded = accuracy_records.read_records(records) if records else pd.DataFrame()
    df = accuracy_records.with_records(df, recorded, f"{cpu_model()} ({os.cpu_count()} cores)", records or "")
    meta = [json.loads(Path(m).read_text(encoding="utf-8")) for m in metas]
    write_table(df, table)
    rows = []
    for scene, g in accuracy.base_rows(df, st).groupby("scene"):
        for metric in accuracy.METRICS:
            fit = accuracy.order_of_accuracy(g, metric, st.asymptotic_limit)
            rows.append({"scene": scene, "metric": metric, "slope": fit.slope, "r2": fit.r2, "points": fit.points})
    write_table(pd.DataFrame(rows), orders)
    targets = {k: float(v) for k, v in settings["targets"].items() if v is not None}
    write_table(accuracy.recommendations(df, meta, st, targets), recommended)
    accuracy.pareto_figure(df, pareto)
    accuracy.convergence_figure(df, meta, st, convergence)


# --- stability ----------------------------------------------------------------------------------

def stability_step(binary: str, scenes: Mapping[str, Mapping[str, Any]], steps: int, growth: float, rtol: float,
                   tolerance: float, table: str, detail: str) -> None:
    """Rule ``study_stability``: the threshold of every small scene."""
    caps = probe(binary)
    work = _scratch(table, "stability")
    docs = []
    for name, s in scenes.items():
        doc = stability.threshold_study(stability_scene(name, s), work / name, caps=caps, steps=int(steps),
                                        growth=float(growth), rtol=float(rtol))
        doc["within_tolerance"] = bool(abs(doc["measured_over_eigsh"] - 1.0) <= tolerance)
        doc["tolerance"] = tolerance
        docs.append(doc)
        log.info("stability %s: measured %.6g, 2/omega_max %.6g, engine %.6g", name, doc["dt_measured"],
                 doc["dt_eigsh"], doc["dt_engine"])
    cols = [k for k in docs[0] if k not in ("trials", "bracket")]
    write_table(pd.DataFrame([{k: d[k] for k in cols} for d in docs]), table)
    _json_out(detail, docs)
    shutil.rmtree(work, ignore_errors=True)


def drift_step(binary: str, drift: Mapping[str, Any], precision: str, result: str, thermo: str) -> None:
    """Rule ``study_drift``: one long NVE run (or the record that this precision does not run)."""
    caps = probe(binary)
    work = _scratch(result, f"drift-{precision}")
    s = stability.StabilityScene("drift", nx=int(drift["nx"]), ny=int(drift["ny"]), velocity=float(drift["velocity"]))
    doc = stability.nve_run(s, float(drift["dt_fraction"]), work, caps=caps, precision=precision,
                            steps=int(drift["steps"]), every=int(drift["every"]))
    th = doc.pop("thermo", None)
    write_table(th if th is not None else pd.DataFrame(columns=["step", "etotal"]), thermo)
    _json_out(result, doc)
    shutil.rmtree(work, ignore_errors=True)


def drift_table_step(results: Sequence[str], thermos: Sequence[str], table: str, plot: str) -> None:
    """Rule ``study_drift_table``: the drift numbers and the energy error against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    docs = [json.loads(Path(r).read_text(encoding="utf-8")) for r in results]
    write_table(pd.DataFrame(docs), table)
    fig, ax = plt.subplots(figsize=(7, 4))
    for doc, path in zip(docs, thermos):
        th = pd.read_csv(path)
        if doc["status"] != "ok" or th.empty:
            ax.plot([], [], " ", label=f"{doc['precision']}: {doc['status']}")
            continue
        e = th["etotal"].to_numpy()
        rel = np.abs(e - e[0]) / abs(e[0])
        ax.loglog(th["step"][1:], rel[1:], lw=0.6, alpha=0.6, label=f"{doc['precision']} |E - E0| / E0")
        ax.loglog(th["step"][1:], np.maximum.accumulate(rel[1:]), lw=1.5, label=f"{doc['precision']} running max")
    ax.set_xlabel("step")
    ax.set_ylabel("relative energy error")
    ax.legend(fontsize=7)
    ax.set_title("NVE energy error growth (clamped lattice, random velocities)", fontsize=9)
    fig.tight_layout()
    fig.savefig(plot, dpi=110)
    plt.close(fig)


# --- hard cases ---------------------------------------------------------------------------------

def hardcase_step(binary: str, case: str, lammps_ranks: int, neighbor: str, result: str) -> None:
    """Rule ``study_hardcase``: one case, its verdict and numbers."""
    caps = probe(binary)
    work = _scratch(result, case)
    doc = hardcases.run_case(hardcases.build_case(case, work), work, caps=caps, lammps_ranks=int(lammps_ranks),
                             neighbor=neighbor)
    _json_out(result, doc)
    shutil.rmtree(work, ignore_errors=True)
    log.info("hard case %s: %s", case, doc["verdict"])


def hardcases_table_step(results: Sequence[str], table: str) -> None:
    docs = [json.loads(Path(r).read_text(encoding="utf-8")) for r in results]
    rows = []
    for d in docs:
        a = d.get("agreement", {})
        rows.append({"case": d["case"], "description": d["description"], "expect": d["expect"],
                     "verdict": d["verdict"], "passed": d["passed"], "natoms": d["natoms"], "nbonds": d["nbonds"],
                     "dt": d["dt"], "steps": d["steps"], "dt_over_critical": d.get("dt_over_critical"),
                     "warned": d["warned"], "nonfinite": d["nonfinite_count"], "message": d["message"],
                     "positions_vs_lammps": a.get("positions"), "positions_twin": a.get("positions_twin"),
                     "pe_vs_lammps": a.get("pe"), "ke_vs_lammps": a.get("ke"),
                     "strict_until_step": a.get("strict_until_step"), "broken_sets_equal": a.get("broken_sets_equal"),
                     "check": json.dumps(d.get("check", {}))})
    write_table(pd.DataFrame(rows), table)


# --- Fig. 7 -------------------------------------------------------------------------------------

def fig7_step(scene_json: str, binary: str, variants: Sequence[str], steps: int, repeats: int, table: str) -> None:
    """Rule ``study_fig7``: every variant on one scene."""
    caps = probe(binary)
    work = _scratch(table, Path(scene_json).parent.name)
    df = fig7.time_scene(scene_json, list(variants), steps=int(steps), repeats=int(repeats), caps=caps, scratch=work)
    write_table(df, table)
    shutil.rmtree(work, ignore_errors=True)


def fig7_table_step(tables: Sequence[str], table: str, speedups: str, plot: str, records: str | None = None) -> None:
    """Rule ``study_fig7_table``: measured and recorded rows, speed-ups, the figure."""
    recorded = fig7.read_records(records) if records else pd.DataFrame(columns=list(fig7.RECORD_COLUMNS))
    df = fig7.combine([pd.read_csv(t) for t in tables], recorded)
    write_table(df, table)
    write_table(fig7.speedups(df), speedups)
    fig7.figure(df, plot)
