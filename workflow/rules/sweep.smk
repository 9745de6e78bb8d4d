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
