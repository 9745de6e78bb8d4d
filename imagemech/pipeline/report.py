"""The self-contained HTML report (``RESULTS/report/report.html``) and its numbers (``summary.json``).

Per scene: input image and segmentation, particle model, stress-strain curve and properties,
crack pattern, and where asked the fields and energies beside LAMMPS (paper Figs. 4-6) or the
oscillator against the analytic solution (Fig. 3); then wall time against particle number
(Fig. 7), the sweep table, and provenance. Every acceptance check of the config is listed at the
top with its value, tolerance and verdict; ``summary.json`` holds the same numbers for machines
(the tests read it).
"""

from __future__ import annotations

import base64
import html
import json
import string
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from imagemech.analysis.properties import MaterialProperties, definitions
from imagemech.pipeline.config import strain_label
from imagemech.pipeline.layout import Layout
from imagemech.pipeline.sweep import area_ratio_points

REPORT_TEMPLATE = Path(__file__).resolve().parents[2] / "reports" / "template.html"


def _json(path: str | Path) -> dict[str, Any]:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def img(path: str | Path, caption: str, wide: bool = False) -> str:
    p = Path(path)
    if not p.is_file():
        return f'<p class="note">missing figure {html.escape(str(p))}</p>'
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    cls = ' class="wide"' if wide else ""
    return (f'<figure{cls}><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}"
    return html.escape(str(v))


def table(rows: list[Mapping[str, Any]] | pd.DataFrame, columns: list[str] | None = None) -> str:
    df = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(rows)
    if df.empty:
        return '<p class="note">(empty)</p>'
    cols = columns or list(df.columns)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    body = []
    for _, r in df.iterrows():
        cls = ""
        if "passed" in df.columns:
            cls = {True: ' class="pass"', False: ' class="fail"'}.get(r["passed"], ' class="none"')
        body.append(f"<tr{cls}>" + "".join(f"<td>{fmt(r[c])}</td>" for c in cols) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


# --- per-scene sections --------------------------------------------------------------------------

NOT_DETERMINED = "not determined"


def _note(p: Mapping[str, Any], key: str) -> str:
    """The reason a quantity is missing (a properties.json from before the notes existed has none)."""
    return p.get(key) or "not determined (no reason recorded)"


PROPERTY_ROWS = ("youngs_modulus", "fit_r2", "fit_intercept", "poissons_ratio", "youngs_modulus_middle",
                 "tensile_strength", "strain_at_peak", "toughness", "failure_strain", "fracture_energy",
                 "fracture_energy_springs")


def properties_html(props: Mapping[str, Any], run: Mapping[str, Any]) -> str:
    """The scene's properties, each with its definition; a quantity not determined reads "not
    determined" with its reason."""
    p = props["properties"]
    text = definitions(props.get("loading") or p.get("loading") or "dynamic")
    scales = (props.get("units") or {}).get("quantities", {})
    shown: set[str] = set()

    def row(quantity: str, value: Any, note_key: str | None = None, definition: str = "") -> dict[str, Any]:
        # None, or NaN in a properties.json of an older run: not determined
        missing = note_key is not None and (value is None or not np.isfinite(value))
        if missing:
            return {"quantity": quantity, "value": NOT_DETERMINED,
                    "note": _note(p, note_key).removeprefix(NOT_DETERMINED + ": "), "definition": definition}
        # a value with a caveat (the peak search left out the start-up reaction): said once; the
        # reason another quantity sharing the note was not determined is not this one's
        note = (p.get(note_key) or "") if note_key else ""
        if note in shown or note.startswith(NOT_DETERMINED):
            note = ""
        shown.add(note)
        return {"quantity": quantity, "value": value, "note": note, "definition": definition}

    rows = [{**row(k.replace("_", " "), _physical(p[k], k, scales), MaterialProperties.NOTES.get(k), text.get(k, "")),
             "unit": _unit(k, scales)}
            for k in PROPERTY_ROWS if k in p]  # a properties.json from before a quantity existed lacks it
    ratio = row("modulus / (2 K11 / sqrt 3)", props["modulus_ratio"])
    if props["modulus_ratio"] is None and props["modulus_reference"] is not None:
        ratio.update(value=NOT_DETERMINED, note="the modulus is not determined")
    rows.append(ratio)
    bounds = props.get("modulus_bounds")
    if bounds:
        rows += [{**r, "unit": MaterialProperties.UNITS["youngs_modulus"]} for r in (
                 row("affine upper bound 2 K_mean / sqrt 3", bounds["upper"],
                     definition="modulus if every spring were strained as in a homogeneous lattice (K_mean: mean "
                                "spring constant of the gauge)"),
                 row("softest phase 2 K_min / sqrt 3", bounds["lower"],
                     definition="modulus of a lattice of the softest springs only (a floor for a specimen without "
                                "large voids)"))]
    rows += [row("springs broken at the end", props["broken_final"]),
             row("increments run" if props.get("loading") == "quasistatic" else "steps run", props["steps_run"])]
    relax = props.get("relaxation")
    if relax:
        rows += [row("FIRE iterations", str(relax["fire_iterations"])),  # a string: not shown as 7.4e+05
                 row("increments not relaxed to FTOL", relax["unconverged_increments"],
                     definition="relaxations stopped by MAXITER instead (0: every row is an equilibrium)")]
    rows.append(row(f"CuLSM wall time ({run['backend']}), s", run["wall_s"]))
    for r in rows:
        r.setdefault("unit", "")
    cols = ["quantity", "value", "unit"] + (["note"] if any(r["note"] for r in rows) else []) + ["definition"]
    return table(rows, cols)


def _physical(value: Any, quantity: str, scales: Mapping[str, Mapping[str, Any]]) -> Any:
    """A model-unit value in the calibrated scene's physical unit (unchanged without one)."""
    if quantity not in scales or value is None or not np.isfinite(value):
        return value
    return value * float(scales[quantity]["per_model_unit"])


def _unit(quantity: str, scales: Mapping[str, Mapping[str, Any]]) -> str:
    if quantity in scales:
        return str(scales[quantity]["unit"])
    return MaterialProperties.UNITS.get(quantity, "")


def units_note(props: Mapping[str, Any]) -> str | None:
    """The calibration a scene's properties are reported in (None: model units)."""
    units = props.get("units")
    if not units:
        return None
    cal = units["calibration"]
    return (f"Physical units (scene key units): one model length is {cal['length_um']:g} um, one model stress "
            f"{cal['stress_MPa']:.4g} MPa, one model energy per length {cal['fracture_energy_J_m2']:.4g} J/m^2; "
            "moduli and strengths in MPa, toughness in MJ/m^3, fracture energies in J/m^2. The modulus checks "
            "and bounds stay in model units.")


def lattice_section(name: str, info: Mapping[str, Any], lay: Layout, summary: dict[str, Any]) -> str:
    out: list[str] = []
    run = _json(lay.run("culsm", "run.json", name))
    props = _json(lay.stage("properties", "properties.json", name))
    analysis = _json(lay.scene_json(name))["analysis"]
    s: dict[str, Any] = {"kind": "lattice", "natoms": props["natoms"], "nbonds": props["nbonds"],
                         "backend": run["backend"], "wall_s": run["wall_s"], "steps_run": props["steps_run"],
                         "halted": props["halted"], "properties": props["properties"],
                         "modulus_ratio": props["modulus_ratio"], "modulus_reference": props["modulus_reference"],
                         "crack": props["crack"], "seeds": analysis.get("seeds", {}), "checks": []}
    s["checks"] += props.get("checks", [props["check"]] if props["check"] else [])
    s["loading"] = props.get("loading", "dynamic")
    if props.get("relaxation"):
        s["relaxation"] = props["relaxation"]
    if info["segmented"]:
        out.append("<h3>Input image and segmentation</h3>")
        out.append(img(lay.segment("segmentation.png", name), "input image and its phase labels", wide=True))
    out.append("<h3>Particle model</h3>")
    out.append(img(lay.model("model.png", name), f"{props['natoms']} particles, {props['nbonds']} springs; "
                   "clamps in red"))
    out.append("<h3>Stress-strain curve and properties</h3>")
    loading = ("quasi-static: one equilibrium per load increment" if props.get("loading") == "quasistatic"
               else "dynamic loading")
    out.append(img(lay.stage("properties", "stress_strain.png", name),
                   f"clamp-reaction stress against grip strain ({loading}); modulus fit over "
                   f"{fmt(props['fit_window'][0])}..{fmt(props['fit_window'][1])}"))
    out.append(img(lay.stage("properties", "crack.png", name),
                   f"crack pattern at grip strain {fmt(props['crack']['strain'])} (cf. paper Fig. 5)"))
    out.append(properties_html(props, run))
    if units_note(props):
        out.append(f'<p class="note">{html.escape(units_note(props) or "")}</p>')
        s["units"] = props["units"]
    if props["properties"]["youngs_modulus"] is None and props.get("loading") != "quasistatic":
        out.append('<p class="note">Young\'s modulus ' + html.escape(_note(props["properties"], "modulus_note"))
                   + ". A poor or negative fit usually means the clamp reaction is dominated by stress waves (a "
                   "specimen pulled fast: the grips' start-up reaction is about rho c v, and springs break within "
                   "a wave transit time); quasi-static loading (loading.mode: quasistatic) gives an equilibrium "
                   "curve.</p>")
    elif props["properties"]["youngs_modulus"] is None:
        out.append('<p class="note">Young\'s modulus ' + html.escape(_note(props["properties"], "modulus_note"))
                   + ". A smaller loading.strain_step puts more increments on the elastic branch.</p>")
    relax = props.get("relaxation")
    if relax and relax["unconverged_increments"]:
        out.append(f'<p class="note">{relax["unconverged_increments"]} of {relax["increments"]} increments stopped '
                   "at loading.maxiter before FTOL: those rows are not equilibria (largest residual force "
                   f"{relax['largest_residual_force']:.3g}); a larger maxiter or ftol.</p>")
    if info["twin"]:
        cmp_doc = _json(lay.stage("compare", "compare.json", name))
        lrun = _json(lay.run("lammps", "run.json", name))
        s["compare"] = cmp_doc["metrics"] | {"energy_rel_diff_before_break": cmp_doc["energy_rel_diff_before_break"]}
        s["lammps_wall_s"] = lrun["wall_s"]
        if cmp_doc["check"]:
            s["checks"].append(cmp_doc["check"])
        out.append("<h3>CuLSM beside its LAMMPS twin</h3>")
        out.append(img(lay.stage("compare", "fig4b_energies.png", name), "potential and kinetic energy, CuLSM "
                       "solid, LAMMPS dashed; relative difference below (cf. paper Fig. 4B)"))
        out.append(img(lay.stage("compare", "fig5_fracture.png", name),
                       f"broken springs, CuLSM and LAMMPS, at {cmp_doc['fracture_at']} (cf. paper Fig. 5)"))
        out.append(img(lay.stage("compare", "stress_strain.png", name), "stress-strain curves of both engines"))
        m = cmp_doc["metrics"]
        out.append(table([{"metric": k.replace("_", " "), "value": v} for k, v in m.items()]
                         + [{"metric": f"LAMMPS wall time ({lrun['ranks']} rank(s)), s", "value": lrun["wall_s"]}]))
    if info["fields"]:
        out.append("<h3>Stress and strain fields</h3>")
        ftab = pd.concat([pd.read_csv(lay.stage("fields", f"fields_e{label}.csv", name)) for label in info["fields"]],
                         ignore_index=True)
        s["fields"] = ftab.to_dict("records")
        for label in info["fields"]:
            for kind in ("stress", "strain"):
                out.append(img(lay.stage("fields", f"{kind}_e{label}.png", name),
                               f"{'virial stress' if kind == 'stress' else 'Lagrangian strain'} at grip strain "
                               f"{label}" + (", CuLSM / LAMMPS / difference" if info["twin"] else "")
                               + " (cf. paper Fig. 6)", wide=True))
        cols = [c for c in ("strain", "step", "field", "component", "rel_l2", "max_rel", "mean", "min", "max")
                if c in ftab.columns]
        out.append(table(ftab, cols))
    summary["scenes"][name] = s
    return "\n".join(out)


def oscillator_section(name: str, lay: Layout, summary: dict[str, Any]) -> str:
    res = _json(lay.stage("oscillator", "oscillator.json", name))
    run = _json(lay.run("culsm", "run.json", name))
    summary["scenes"][name] = {"kind": "oscillator", "backend": run["backend"], "wall_s": run["wall_s"],
                               "oscillator": {k: v for k, v in res.items() if k != "check"},
                               "checks": [res["check"]] if res["check"]["tolerance"] is not None else []}
    rows = [{"quantity": k.replace("_", " "), "value": v} for k, v in res.items() if k != "check"]
    return "\n".join([img(lay.stage("oscillator", "fig3_oscillator.png", name),
                          "trajectory of the free particle against the analytic solution (cf. paper Fig. 3)"),
                      table(rows)])


def bench_section(lay: Layout, summary: dict[str, Any]) -> str:
    df = pd.read_csv(lay.bench("walltime.csv"))
    summary["bench"] = df.astype(object).where(df.notna(), None).to_dict("records")  # untimed rows: null, not NaN
    cols = [c for c in ("scene", "variant", "natoms", "steps", "wall_s", "loop_s", "particle_steps_per_s", "device",
                        "status") if c in df.columns]
    return img(lay.bench("fig7_walltime.png"), "wall time against particle number (cf. paper Fig. 7)") + table(df, cols)


def sweep_section(lay: Layout, summary: dict[str, Any]) -> str:
    df = pd.read_csv(lay.sweep("table.csv"))
    summary["sweep"] = df.to_dict("records")  # empty cells (not determined) become null in report_step
    return img(lay.sweep("sweep.png"), "properties over the grid", wide=True) + table(df)


def area_ratio_section(lay: Layout, summary: dict[str, Any]) -> str:
    df = pd.read_csv(lay.sweep("area_ratio.csv"))
    summary["area_ratio"] = df.to_dict("records")  # empty cells (not determined) become null in report_step
    cols = [c for c in ("scene", "rho_A", "natoms", "youngs_modulus", "modulus_note", "tensile_strength",
                        "fracture_energy", "toughness", "failure_strain", "poissons_ratio", "modulus_ratio",
                        "broken_final", "halted") if c in df.columns]
    return ('<div style="display:flex;gap:1em;align-items:flex-start;flex-wrap:wrap">'
            f'<div>{img(lay.sweep("area_ratio.png"), "modulus, tensile strength and fracture energy against the area ratio")}</div>'
            f'<div>{table(df, cols)}</div></div>')


def provenance_section(prov: Mapping[str, Any]) -> str:
    rows = [{"item": "commit", "value": f"{prov['git']['commit']} ({prov['git']['modified_files']} modified files)"},
            {"item": "culsm", "value": (prov["culsm"]["version"] or "").replace("\n", "; ")},
            {"item": "machine", "value": f"{prov['machine']['hostname']}: {prov['machine']['cpu']}, "
                                         f"{prov['machine']['cpus']} CPUs, {prov['machine']['memory_gb']} GB"},
            {"item": "GPU", "value": ", ".join(g["name"] for g in prov["machine"]["gpus"]) or "none"},
            {"item": "created (UTC)", "value": prov["created_utc"]}]
    rows += [{"item": k, "value": v} for k, v in prov["packages"].items()]
    seeds = [{"scene": k, "seeds": json.dumps(v)} for k, v in prov["seeds"].items()]
    cfg = html.escape(json.dumps(prov["config"], indent=2, default=str))
    return (table(rows) + "<h3>Seeds</h3>" + table(seeds)
            + f"<details><summary>configuration (sha256 {prov['config_sha256'][:16]})</summary><pre>{cfg}</pre></details>")


def build(results: str, plan: Mapping[str, Any], provenance: str, title: str,
          template: str | Path = REPORT_TEMPLATE) -> tuple[str, dict[str, Any]]:
    """(HTML text, summary) of a finished run under ``results``."""
    lay = Layout(results)
    prov = _json(provenance)
    engine = (prov["culsm"]["version"] or "culsm (version unknown)").splitlines()[0]
    summary: dict[str, Any] = {"title": title, "created_utc": prov["created_utc"], "commit": prov["git"]["commit"],
                               "culsm": engine, "machine": prov["machine"], "scenes": {},
                               "notes": list(plan.get("notes", []))}
    sections: list[tuple[str, str, str]] = []
    for name, info in plan["scenes"].items():
        desc = f'<p class="note">{html.escape(info["description"])}</p>' if info.get("description") else ""
        body = (oscillator_section(name, lay, summary) if info["kind"] == "oscillator"
                else lattice_section(name, info, lay, summary))
        sections.append((f"scene-{name}", f"Scene {name}", desc + body))
    if plan.get("bench"):
        sections.append(("bench", "Wall time", bench_section(lay, summary)))
    if plan.get("sweep"):
        sections.append(("sweep", "Sweep", sweep_section(lay, summary)))
    if plan.get("area_ratio"):
        sections.append(("area-ratio", "Properties against the area ratio", area_ratio_section(lay, summary)))
    sections.append(("provenance", "Provenance", provenance_section(prov)))
    checks = [{"scene": n, **c} for n, s in summary["scenes"].items() for c in s["checks"]]
    summary["checks"] = checks
    summary["all_checks_passed"] = all(c["passed"] for c in checks)
    cols = ["scene", "name", "value", "tolerance", "passed"] + (["note"] if any(c.get("note") for c in checks) else [])
    head = "<h2 id=\"checks\">Checks</h2>" + (table(checks, cols) if checks
                                               else '<p class="note">no checks configured</p>')
    if summary["notes"]:
        head += "".join(f'<p class="note">{html.escape(n)}</p>' for n in summary["notes"])
    body = head + "".join(f'<h2 id="{sid}">{html.escape(t)}</h2>\n{b}\n' for sid, t, b in sections)
    toc = '<a href="#checks">Checks</a>' + "".join(f'<a href="#{sid}">{html.escape(t)}</a>' for sid, t, _ in sections)
    subtitle = (f"commit {fmt(prov['git']['commit'])} · {fmt(engine)} · "
                f"{fmt(prov['machine']['hostname'])} · {prov['created_utc']} · "
                f"{sum(1 for c in checks if c['passed'])}/{len(checks)} checks passed")
    page = string.Template(Path(template).read_text(encoding="utf-8")).substitute(
        title=html.escape(title), subtitle=subtitle, toc=toc, body=body)
    return page, summary


def _nulls(v: Any) -> Any:
    """``v`` with every non-finite float as None: the summary mirrors results, and a value that
    was not measured (an empty table cell read back as NaN, an older file's NaN) is JSON null."""
    if isinstance(v, dict):
        return {k: _nulls(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nulls(x) for x in v]
    if isinstance(v, (float, np.floating)) and not np.isfinite(v):
        return None
    return v


def report_step(inputs: Any, provenance: str, template: str, html_out: str, summary_out: str, results: str,
                plan: Mapping[str, Any], title: str) -> None:
    """Rule ``report``: RESULTS/report/report.html and summary.json."""
    page, summary = build(results, plan, provenance, title, template)
    Path(html_out).write_text(page, encoding="utf-8")
    Path(summary_out).write_text(json.dumps(_nulls(summary), indent=2, default=float, allow_nan=False) + "\n",
                                 encoding="utf-8")


def plan_for_report(plan) -> dict[str, Any]:
    """The JSON-able part of a :class:`~imagemech.pipeline.config.Plan` the report needs."""
    return {
        "scenes": {n: {"kind": s["kind"], "description": s["description"], "segmented": n in plan.segmented,
                       "twin": n in plan.twins, "fields": [strain_label(e) for e in plan.fields.get(n, ())]}
                   for n, s in plan.scenes.items()},
        "bench": bool(plan.bench), "sweep": plan.has_sweep, "notes": list(plan.notes),
        "area_ratio": bool(area_ratio_points(plan.scenes)),
    }
