# The parameter grid of the sweep section: its scenes run through the ordinary rules; this
# rule gathers their properties into one table and plots.


rule sweep_table:
    input:
        results=[L.stage("properties", "properties.json", p.scene) for p in PLAN.sweep],
    output:
        table=report(L.sweep("table.csv"), caption=f"{CAPTIONS}/sweep.rst", category="Sweep"),
        plot=report(L.sweep("sweep.png"), caption=f"{CAPTIONS}/sweep.rst", category="Sweep"),
    log:
        f"{LOGS}/sweep_table.log",
    benchmark:
        f"{BENCHMARKS}/sweep_table.tsv"
    params:
        points={p.scene: p.values for p in PLAN.sweep},
        axes=list(config["sweep"]["grid"]) if config["sweep"] else [],
    threads: 1
    resources:
        mem_mb=resources("sweep_table", "mem_mb", 1000),
        runtime=resources("sweep_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/sweep_table.py"


# The area-ratio series: quasi-static lattice scenes named PREFIX_rhoVALUE (two or more, e.g.
# config/paper.yaml's poisson_qs_rho1.0 .. poisson_qs_rho4.0) gathered into one table and a
# figure of modulus, tensile strength and fracture energy against rho_A, shown in the report.
from imagemech.pipeline.sweep import area_ratio_points

AREA_RATIO = area_ratio_points(PLAN.scenes)

if AREA_RATIO:

    localrules:
        area_ratio,

    rule area_ratio:
        input:
            results=[L.stage("properties", "properties.json", s) for s in AREA_RATIO],
        output:
            table=report(L.sweep("area_ratio.csv"), caption=f"{CAPTIONS}/area_ratio.rst", category="Area ratio"),
            plot=report(L.sweep("area_ratio.png"), caption=f"{CAPTIONS}/area_ratio.rst", category="Area ratio"),
        log:
            f"{LOGS}/area_ratio.log",
        benchmark:
            f"{BENCHMARKS}/area_ratio.tsv"
        params:
            points=AREA_RATIO,
        threads: 1
        resources:
            mem_mb=resources("sweep_table", "mem_mb", 1000),
            runtime=resources("sweep_table", "runtime", 5),
        conda:
            ENV
        script:
            "../scripts/area_ratio.py"

    # the report (report.smk, included after this file) also reads the table and the figure
    report_inputs = (lambda before: lambda: before() + [L.sweep("area_ratio.csv"), L.sweep("area_ratio.png")])(
        report_inputs
    )
