"""``RESULTS/report.html``: the studies in one self-contained page (the template of reports/).

Sections: the claims each study checks (with value, tolerance and verdict), run time against
error (convergence and Pareto figures, order fits, recommended settings, the whole table),
stability (measured thresholds against 2/omega_max and the engine's warning; NVE energy error),
hard cases, the measured Fig. 7, Griffith's centre-cracked plates and rate independence.
``studies_summary.json`` holds the same numbers.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
import platform
import string
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from imagemech.pipeline.bench import cpu_model
from imagemech.pipeline.report import REPORT_TEMPLATE, img, table

ORDER_TOLERANCE = 0.1   # the claim: slope within 10% of 2


def _read(path: str | Path) -> pd.DataFrame:
    return pd.read_csv(path)


def claims(inputs: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The checks the studies make of their own claims."""
    out: list[dict[str, Any]] = []
    if "orders" in inputs:
        o = _read(inputs["orders"])
        for _, r in o[o["metric"] == "position"].iterrows():
            out.append({"study": "accuracy", "name": f"{r['scene']}: position error order (log-log slope)",
                        "value": r["slope"], "tolerance": f"2 +- {2 * ORDER_TOLERANCE:g}",
                        "passed": bool(abs(r["slope"] - 2.0) <= 2.0 * ORDER_TOLERANCE)})
    if "stability" in inputs:
        s = _read(inputs["stability"])
        for _, r in s.iterrows():
            out.append({"study": "stability", "name": f"{r['scene']}: measured blow-up dt / (2/omega_max)",
                        "value": r["measured_over_eigsh"], "tolerance": f"1 +- {r['tolerance']:g}",
                        "passed": bool(r["within_tolerance"])})
            out.append({"study": "stability", "name": f"{r['scene']}: the engine's estimate is stable",
                        "value": r["engine_over_measured"], "tolerance": "<= 1", "passed": bool(r["engine_stable"])})
    if "drift" in inputs:
        d = _read(inputs["drift"])
        for _, r in d[d["status"] == "ok"].iterrows():
            ratio = r["late_max"] / r["early_max"]
            out.append({"study": "drift", "name": f"{r['precision']}: energy error of the last tenth / first tenth",
                        "value": ratio, "tolerance": "<= 1.25", "passed": bool(ratio <= 1.25)})
    if "hardcases" in inputs:
        h = _read(inputs["hardcases"])
        for _, r in h.iterrows():
            out.append({"study": "hard cases", "name": f"{r['case']}: {r['verdict']}", "value": r["expect"],
                        "tolerance": "run correctly or stop (exit 3); no non-finite output",
                        "passed": bool(r["passed"])})
    for key in ("griffith_checks", "rate_checks"):   # studies that write their own claims
        if key in inputs:
            for _, r in _read(inputs[key]).iterrows():
                out.append({"study": r["study"], "name": r["name"], "value": r["value"], "tolerance": r["tolerance"],
                            "passed": bool(r["passed"])})
    return out


def build(inputs: Mapping[str, Any], title: str, capabilities: str, template: str | Path = REPORT_TEMPLATE
          ) -> tuple[str, dict[str, Any]]:
    sections: list[tuple[str, str, str]] = []
    summary: dict[str, Any] = {"title": title, "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                               "machine": f"{platform.node()}: {cpu_model()}", "engine": capabilities}
    checks = claims(inputs)
    summary["checks"] = checks
    if "accuracy" in inputs:
        df, rec, orders = _read(inputs["accuracy"]), _read(inputs["recommended"]), _read(inputs["orders"])
        meta = [json.loads(Path(m).read_text(encoding="utf-8")) for m in inputs["accuracy_meta"]]
        summary["accuracy"] = {"meta": meta, "recommended": rec.to_dict("records"), "orders": orders.to_dict("records")}
        mcols = ["scene", "natoms", "dt_engine_estimate", "dt_critical_eigsh", "scene_dt", "thermo_time", "duration",
                 "reference_dt", "t_position", "first_break_reference", "broken_reference", "fit_window"]
        body = ("<h3>Reference scenes</h3>" + table(pd.DataFrame(meta)[mcols])
                + "<h3>Recommended settings</h3>" + table(rec)
                + img(inputs["convergence"], "error against dt (float64, CPU): errors fall as dt^2 until the "
                      "fracture-path metrics (Jaccard, crack distance), which depend on which spring wins a race", wide=True)
                + img(inputs["pareto"], "median wall time against each error for every configuration that ran; "
                      "lines are the Pareto fronts", wide=True)
                + "<h3>Order of accuracy (log-log slope over dt <= the asymptotic limit)</h3>" + table(orders))
        cols = [c for c in ("scene", "variant", "status", "dt", "dt_over_estimate", "dt_over_critical", "wall_s",
                            "loop_s", "cpu_s", "position", "energy", "peak_stress", "modulus", "jaccard", "first_break",
                            "crack_distance", "broken_final", "deterministic") if c in df.columns]
        body += f"<details><summary>all {len(df)} configurations</summary>{table(df, cols)}</details>"
        sections.append(("accuracy", "Run time against error", body))
    if "stability" in inputs:
        s = _read(inputs["stability"])
        summary["stability"] = s.to_dict("records")
        cols = ["scene", "description", "natoms", "dofs", "dt_measured", "dt_eigsh", "dt_engine", "measured_over_eigsh",
                "engine_over_measured", "steps", "growth", "rtol", "nonfinite"]
        body = table(s, [c for c in cols if c in s.columns])
        if "drift" in inputs:
            d = _read(inputs["drift"])
            summary["drift"] = d.to_dict("records")
            body += ("<h3>Long NVE runs</h3>" + img(inputs["drift_plot"], "relative energy error against step")
                     + table(d, [c for c in ("precision", "status", "steps", "dt", "dt_fraction", "natoms", "max_rel_error",
                                              "early_max", "late_max", "drift", "wall_s", "nonfinite") if c in d.columns]))
        sections.append(("stability", "Stability", body))
    if "hardcases" in inputs:
        h = _read(inputs["hardcases"])
        summary["hardcases"] = h.to_dict("records")
        cols = ["case", "description", "expect", "verdict", "natoms", "nbonds", "steps", "dt_over_critical", "warned",
                "nonfinite", "positions_vs_lammps", "positions_twin", "pe_vs_lammps", "strict_until_step"]
        sections.append(("hardcases", "Hard cases", table(h, [c for c in cols if c in h.columns])))
    if "fig7" in inputs:
        f, sp = _read(inputs["fig7"]), _read(inputs["speedups"])
        summary["fig7"] = {"table": f.to_dict("records"), "speedups": sp.to_dict("records")}
        cols = ["scene", "natoms", "variant", "status", "steps", "wall_s", "loop_s", "cpu_s", "per_step_us", "projected_100k_s",
                "device", "machine", "source", "load_average"]
        body = (img(inputs["fig7_plot"], "wall time against particle number, and speed-ups (same machine only)")
                + table(f, [c for c in cols if c in f.columns]) + "<h3>Speed-ups</h3>" + table(sp))
        sections.append(("fig7", "Fig. 7, measured", body))
    if "griffith" in inputs:
        g, fits, sizes = _read(inputs["griffith"]), _read(inputs["griffith_fits"]), _read(inputs["griffith_sizes"])
        summary["griffith"] = {"plates": g.to_dict("records"), "fits": fits.to_dict("records"),
                               "sizes": sizes.to_dict("records")}
        cols = ["ratio", "policy", "status", "particles", "c", "c_over_a", "alpha", "peak_stress", "peak_stress_upper",
                "linear_stress", "engine_over_linear", "k_over_griffith", "k_energy_over_griffith", "breaks_at_failure",
                "modulus_engine", "modulus_lattice", "iterations", "converged", "wall_s"]
        body = (img(inputs["griffith_plot"], "failure stress against the half crack length (log-log), the toughness "
                    "against c / a, and the quasi-static stress-strain curves", wide=True)
                + "<h3>Plates</h3>" + table(g, [c for c in cols if c in g.columns])
                + "<h3>Toughness fits (K_G = sqrt(E G))</h3>" + table(fits)
                + "<h3>Linear first break of growing plates</h3>" + table(sizes))
        sections.append(("griffith", "Griffith: centre-cracked plates", body))
    if "rate" in inputs:
        r = _read(inputs["rate"])
        summary["rate"] = r.to_dict("records")
        cols = ["protocol", "rate", "status", "particles", "dt", "damping", "steps_run", "transits", "modulus", "peak_stress",
                "peak_strain", "broken_at_peak", "modulus_over_qs", "peak_over_qs", "peak_strain_over_qs",
                "first_break_over_qs", "qs_resolution", "fit_window", "wall_s"]
        body = (img(inputs["rate_plot"], "stress-strain curves of the dynamic runs and the quasi-static curve; "
                    "relative differences against the rate", wide=True) + table(r, [c for c in cols if c in r.columns]))
        sections.append(("rate", "Rate independence", body))
    head = '<h2 id="checks">Checks</h2>' + (table(checks, ["study", "name", "value", "tolerance", "passed"])
                                             if checks else '<p class="note">no checks</p>')
    head += f'<p class="note">machine {html.escape(summary["machine"])}; engine {html.escape(capabilities)}</p>'
    body = head + "".join(f'<h2 id="{sid}">{html.escape(t)}</h2>\n{b}\n' for sid, t, b in sections)
    toc = '<a href="#checks">Checks</a>' + "".join(f'<a href="#{sid}">{html.escape(t)}</a>' for sid, t, _ in sections)
    passed = sum(1 for c in checks if c["passed"])
    subtitle = f"{html.escape(summary['machine'])} · {summary['created_utc']} · {passed}/{len(checks)} checks passed"
    page = string.Template(Path(template).read_text(encoding="utf-8")).substitute(
        title=html.escape(title), subtitle=subtitle, toc=toc, body=body)
    return page, summary


def report_step(html_out: str, summary_out: str, title: str, binary: str, template: str,
                accuracy: str | None = None, accuracy_meta: Sequence[str] = (), recommended: str | None = None,
                orders: str | None = None, pareto: str | None = None, convergence: str | None = None,
                stability: str | None = None, drift: str | None = None, drift_plot: str | None = None,
                hardcases: str | None = None, fig7: str | None = None, speedups: str | None = None,
                fig7_plot: str | None = None, griffith: str | None = None, griffith_fits: str | None = None,
                griffith_sizes: str | None = None, griffith_checks: str | None = None, griffith_plot: str | None = None,
                rate: str | None = None, rate_checks: str | None = None, rate_plot: str | None = None) -> None:
    """Rule ``studies_report``."""
    from imagemech.studies.engine import probe

    given = {k: v for k, v in dict(accuracy=accuracy, accuracy_meta=list(accuracy_meta), recommended=recommended,
                                   orders=orders, pareto=pareto, convergence=convergence, stability=stability,
                                   drift=drift, drift_plot=drift_plot, hardcases=hardcases, fig7=fig7,
                                   speedups=speedups, fig7_plot=fig7_plot, griffith=griffith,
                                   griffith_fits=griffith_fits, griffith_sizes=griffith_sizes,
                                   griffith_checks=griffith_checks, griffith_plot=griffith_plot, rate=rate,
                                   rate_checks=rate_checks, rate_plot=rate_plot).items() if v}
    caps = probe(binary)
    engine = (f"{caps.version}; backends {', '.join(caps.backends)}; CUDA devices {caps.cuda_devices}; precisions "
              + ", ".join(f"{p} {'yes' if ok else 'unsupported'}" for p, ok in caps.precisions.items()))
    page, summary = build(given, title, engine, template)
    Path(html_out).write_text(page, encoding="utf-8")
    Path(summary_out).write_text(json.dumps(summary, indent=2, default=str) + "\n", encoding="utf-8")
