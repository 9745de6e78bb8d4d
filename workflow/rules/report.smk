# Provenance (versions, commit, machine, GPU, seeds) and the self-contained HTML report.


rule provenance:
    input:
        binary=ENGINE,
        runs=[L.run("culsm", "run.json", n) for n in PLAN.scenes]
        + [L.run("lammps", "run.json", n) for n in PLAN.twins],
        scene_docs=[L.scene_json(n) for n in PLAN.scenes],
    output:
        out=L.provenance,
    log:
        f"{LOGS}/provenance.log",
    benchmark:
        f"{BENCHMARKS}/provenance.tsv"
    params:
        config=config,
    threads: 1
    resources:
        mem_mb=resources("provenance", "mem_mb", 500),
        runtime=resources("provenance", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/provenance.py"


rule report:
    input:
        inputs=report_inputs(),
        provenance=L.provenance,
        template=str(REPO / "reports" / "template.html"),
    output:
        html_out=L.report("report.html"),
        summary_out=L.report("summary.json"),
    log:
        f"{LOGS}/report.log",
    benchmark:
        f"{BENCHMARKS}/report.tsv"
    params:
        results=lambda wildcards, input: str(Path(input.provenance).parent),
        plan=plan_for_report(PLAN),
        title=config["report"]["title"],
    threads: 1
    resources:
        mem_mb=resources("report", "mem_mb", 1000),
        runtime=resources("report", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/report.py"
