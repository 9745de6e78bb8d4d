# Issue 7's measured studies (config/studies.yaml; docs/studies.md): run time against error,
# stability threshold, long NVE runs, hard cases, Fig. 7 measured; then RESULTS/report.html.
# `snakemake --cores 2 --configfile config/studies.yaml studies` (make studies). The timing rules
# reserve the cores they time (threads) and a `timing` resource: pass --resources timing=1 on a
# machine with more cores than that, so no other job shares the machine while one is timed.
import re

from imagemech.studies import config as studies_config
from imagemech.studies.hardcases import CASES as HARD_CASES

with pipeline_config.in_files(workflow.configfiles):
    STUDIES = studies_config.validate(config.get("studies"), PLAN.scenes)
SR = config["results"]
SRUN = STUDIES["run"]


STUDY_LOGS = f"{LOGS}/studies"
STUDY_BENCHMARKS = f"{BENCHMARKS}/studies"
FIG7_THREADS = studies_config.fig7_threads(STUDIES)
REPORT_INPUTS = studies_config.report_inputs(STUDIES, SR)
FIG7_RECORDS = studies_config.records_path(STUDIES, REPO)
ACCURACY_RECORDS = studies_config.records_path(STUDIES, REPO, "accuracy")


rule study_accuracy:
    input:
        scene_json=L.scene_json(),
        binary=ENGINE,
    output:
        table=f"{SR}/accuracy/{{scene}}/runs.csv",
        meta=f"{SR}/accuracy/{{scene}}/meta.json",
    log:
        f"{LOGS}/studies/accuracy_{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/accuracy_{{scene}}.tsv"
    params:
        # the sweep does not read the GPU records (the table rule does): changing them reruns no sweep
        settings={k: v for k, v in STUDIES["accuracy"].items() if k != "records"},
    threads: max(STUDIES["accuracy"]["threads"])
    resources:
        timing=1,
        mem_mb=resources("study_accuracy", "mem_mb", 4000),
        runtime=resources("study_accuracy", "runtime", 120),
    conda:
        ENV
    script:
        "../scripts/study_accuracy.py"


rule study_accuracy_table:
    input:
        tables=[f"{SR}/accuracy/{s}/runs.csv" for s in STUDIES["accuracy"]["scenes"]],
        metas=[f"{SR}/accuracy/{s}/meta.json" for s in STUDIES["accuracy"]["scenes"]],
        **({"records": ACCURACY_RECORDS} if ACCURACY_RECORDS else {}),
    output:
        table=f"{SR}/accuracy/table.csv",
        recommended=f"{SR}/accuracy/recommended.csv",
        orders=f"{SR}/accuracy/orders.csv",
        pareto=f"{SR}/accuracy/pareto.png",
        convergence=f"{SR}/accuracy/convergence.png",
    log:
        f"{STUDY_LOGS}/accuracy_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/accuracy_table.tsv"
    params:
        settings=STUDIES["accuracy"],
    threads: 1
    resources:
        mem_mb=resources("study_accuracy_table", "mem_mb", 1000),
        runtime=resources("study_accuracy_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_accuracy_table.py"


rule study_stability:
    input:
        binary=ENGINE,
    output:
        table=f"{SR}/stability/thresholds.csv",
        detail=f"{SR}/stability/thresholds.json",
    log:
        f"{STUDY_LOGS}/stability.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/stability.tsv"
    params:
        scenes=STUDIES["stability"]["scenes"],
        steps=STUDIES["stability"]["steps"],
        growth=STUDIES["stability"]["growth"],
        rtol=STUDIES["stability"]["rtol"],
        tolerance=STUDIES["stability"]["tolerance"],
    threads: 1
    resources:
        mem_mb=resources("study_stability", "mem_mb", 2000),
        runtime=resources("study_stability", "runtime", 30),
    conda:
        ENV
    script:
        "../scripts/study_stability.py"


rule study_drift:
    input:
        binary=ENGINE,
    output:
        result=f"{SR}/drift/{{precision}}.json",
        thermo=f"{SR}/drift/{{precision}}_energy.csv",
    log:
        f"{LOGS}/studies/drift_{{precision}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/drift_{{precision}}.tsv"
    params:
        drift=STUDIES["drift"],
        precision=lambda wildcards: wildcards.precision,
    wildcard_constraints:
        precision="float64|mixed",
    threads: 1
    resources:
        mem_mb=resources("study_drift", "mem_mb", 2000),
        runtime=resources("study_drift", "runtime", 60),
    conda:
        ENV
    script:
        "../scripts/study_drift.py"


rule study_drift_table:
    input:
        results=[f"{SR}/drift/{p}.json" for p in STUDIES["drift"]["precisions"]],
        thermos=[f"{SR}/drift/{p}_energy.csv" for p in STUDIES["drift"]["precisions"]],
    output:
        table=f"{SR}/drift/drift.csv",
        plot=f"{SR}/drift/energy_error.png",
    log:
        f"{STUDY_LOGS}/drift_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/drift_table.tsv"
    threads: 1
    resources:
        mem_mb=resources("study_drift_table", "mem_mb", 1000),
        runtime=resources("study_drift_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_drift_table.py"


rule study_hardcase:
    input:
        binary=ENGINE,
    output:
        result=f"{SR}/hardcases/{{case}}.json",
    log:
        f"{LOGS}/studies/hardcase_{{case}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/hardcase_{{case}}.tsv"
    params:
        case=lambda wildcards: wildcards.case,
        lammps_ranks=STUDIES["hardcases"]["lammps_ranks"],
        neighbor=STUDIES["hardcases"]["neighbor"],
    wildcard_constraints:
        case="|".join(re.escape(c) for c in HARD_CASES),
    threads: STUDIES["hardcases"]["lammps_ranks"]
    resources:
        mem_mb=resources("study_hardcase", "mem_mb", 2000),
        runtime=resources("study_hardcase", "runtime", 60),
    conda:
        ENV
    script:
        "../scripts/study_hardcase.py"


rule study_hardcases_table:
    input:
        results=[f"{SR}/hardcases/{c}.json" for c in STUDIES["hardcases"]["cases"]],
    output:
        table=f"{SR}/hardcases/table.csv",
    log:
        f"{STUDY_LOGS}/hardcases_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/hardcases_table.tsv"
    threads: 1
    resources:
        mem_mb=resources("study_hardcases_table", "mem_mb", 500),
        runtime=resources("study_hardcases_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_hardcases_table.py"


rule study_fig7:
    input:
        scene_json=L.scene_json(),
        binary=ENGINE,
    output:
        table=f"{SR}/fig7/{{scene}}.csv",
    log:
        f"{LOGS}/studies/fig7_{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/fig7_{{scene}}.tsv"
    params:
        variants=STUDIES["fig7"]["variants"],
        steps=STUDIES["fig7"]["steps"],
        repeats=STUDIES["fig7"]["repeats"],
    threads: FIG7_THREADS
    resources:
        timing=1,
        gpu=1 if "culsm-cuda" in STUDIES["fig7"]["variants"] and PLAN.gpu_present else 0,
        mem_mb=resources("study_fig7", "mem_mb", 8000),
        runtime=resources("study_fig7", "runtime", 240),
    conda:
        ENV
    script:
        "../scripts/study_fig7.py"


rule study_fig7_table:
    input:
        tables=[f"{SR}/fig7/{s}.csv" for s in STUDIES["fig7"]["scenes"]],
        **({"records": FIG7_RECORDS} if FIG7_RECORDS else {}),
    output:
        table=f"{SR}/fig7/walltime.csv",
        speedups=f"{SR}/fig7/speedups.csv",
        plot=f"{SR}/fig7/fig7_walltime.png",
    log:
        f"{STUDY_LOGS}/fig7_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/fig7_table.tsv"
    threads: 1
    resources:
        mem_mb=resources("study_fig7_table", "mem_mb", 1000),
        runtime=resources("study_fig7_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_fig7_table.py"


rule studies_report:
    input:
        **REPORT_INPUTS,
        binary=ENGINE,
        template=str(REPO / "reports" / "template.html"),
    output:
        html_out=f"{SR}/report.html",
        summary_out=f"{SR}/studies_summary.json",
    log:
        f"{STUDY_LOGS}/report.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/report.tsv"
    params:
        title=config["report"]["title"],
    threads: 1
    resources:
        mem_mb=resources("studies_report", "mem_mb", 1000),
        runtime=resources("studies_report", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/studies_report.py"


rule studies:
    input:
        f"{SR}/report.html",
        f"{SR}/studies_summary.json",


localrules:
    studies,
    studies_report,
    study_accuracy_table,
    study_drift_table,
    study_hardcases_table,
    study_fig7_table,


# Griffith's centre-cracked plates (imagemech.studies.griffith) and rate independence
# (imagemech.studies.rate): quasi-static loading to failure, one job per engine run.
GRIFFITH_PLATES = studies_config.griffith_plates(STUDIES)
RATE_PROTOCOLS = studies_config.rate_protocols(STUDIES)


rule study_griffith_plate:
    input:
        binary=ENGINE,
    output:
        result=f"{SR}/griffith/{{plate}}.json",
        curve=f"{SR}/griffith/{{plate}}_curve.csv",
    log:
        f"{LOGS}/studies/griffith_{{plate}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/griffith_{{plate}}.tsv"
    params:
        settings=STUDIES["griffith"],
        plate=lambda wildcards: wildcards.plate,
    wildcard_constraints:
        plate="|".join(re.escape(p) for p in GRIFFITH_PLATES),
    threads: 1
    resources:
        mem_mb=resources("study_griffith_plate", "mem_mb", 2000),
        runtime=resources("study_griffith_plate", "runtime", 30),
    conda:
        ENV
    script:
        "../scripts/study_griffith_plate.py"


rule study_griffith_sizes:
    output:
        sizes=f"{SR}/griffith/sizes.csv",
    log:
        f"{STUDY_LOGS}/griffith_sizes.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/griffith_sizes.tsv"
    params:
        settings=STUDIES["griffith"],
    threads: 1
    resources:
        mem_mb=resources("study_griffith_sizes", "mem_mb", 4000),
        runtime=resources("study_griffith_sizes", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/study_griffith_sizes.py"


rule study_griffith_table:
    input:
        results=[f"{SR}/griffith/{p}.json" for p in GRIFFITH_PLATES],
        curves=[f"{SR}/griffith/{p}_curve.csv" for p in GRIFFITH_PLATES],
        sizes=f"{SR}/griffith/sizes.csv",
    output:
        table=f"{SR}/griffith/table.csv",
        fits_out=f"{SR}/griffith/fits.csv",
        curves_out=f"{SR}/griffith/curves.csv",
        checks_out=f"{SR}/griffith/checks.csv",
        plot=f"{SR}/griffith/griffith.png",
    log:
        f"{STUDY_LOGS}/griffith_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/griffith_table.tsv"
    params:
        settings=STUDIES["griffith"],
    threads: 1
    resources:
        mem_mb=resources("study_griffith_table", "mem_mb", 1000),
        runtime=resources("study_griffith_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_griffith_table.py"


rule study_rate_run:
    input:
        binary=ENGINE,
    output:
        result=f"{SR}/rate/{{protocol}}.json",
        curve=f"{SR}/rate/{{protocol}}_curve.csv",
    log:
        f"{LOGS}/studies/rate_{{protocol}}.log",
    benchmark:
        f"{BENCHMARKS}/studies/rate_{{protocol}}.tsv"
    params:
        settings=STUDIES["rate"],
        protocol=lambda wildcards: wildcards.protocol,
    wildcard_constraints:
        protocol="|".join(re.escape(p) for p in RATE_PROTOCOLS),
    threads: 1
    resources:
        mem_mb=resources("study_rate_run", "mem_mb", 2000),
        runtime=resources("study_rate_run", "runtime", 30),
    conda:
        ENV
    script:
        "../scripts/study_rate_run.py"


rule study_rate_table:
    input:
        results=[f"{SR}/rate/{p}.json" for p in RATE_PROTOCOLS],
        curves=[f"{SR}/rate/{p}_curve.csv" for p in RATE_PROTOCOLS],
    output:
        table=f"{SR}/rate/table.csv",
        curves_out=f"{SR}/rate/curves.csv",
        checks_out=f"{SR}/rate/checks.csv",
        plot=f"{SR}/rate/rate.png",
    log:
        f"{STUDY_LOGS}/rate_table.log",
    benchmark:
        f"{STUDY_BENCHMARKS}/rate_table.tsv"
    params:
        settings=STUDIES["rate"],
    threads: 1
    resources:
        mem_mb=resources("study_rate_table", "mem_mb", 1000),
        runtime=resources("study_rate_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/study_rate_table.py"


rule study_griffith:
    input:
        f"{SR}/griffith/table.csv",
        f"{SR}/griffith/griffith.png",


rule study_rate:
    input:
        f"{SR}/rate/table.csv",
        f"{SR}/rate/rate.png",


localrules:
    study_griffith,
    study_rate,
    study_griffith_table,
    study_rate_table,
