# Wall time against particle number (paper Fig. 7): each bench scene on each variant
# (culsm-cpu, culsm-cuda where a GPU is present, lammps-N), then one table and figure.



rule bench:
    input:
        scene_json=L.scene_json(),
        # Only CuLSM timings depend on the engine: rebuilding it does not rerun the LAMMPS ones.
        binary=lambda wildcards: ENGINE if wildcards.variant.startswith("culsm") else [],
    output:
        result=L.bench("{scene}/{variant}.json"),
    log:
        f"{LOGS}/bench/{{scene}}_{{variant}}.log",
    benchmark:
        f"{BENCHMARKS}/bench/{{scene}}_{{variant}}.tsv"
    params:
        variant=lambda wildcards: wildcards.variant,
        steps=config["bench"]["steps"],
        culsm_threads=config["bench"]["culsm_threads"],
        method=config["lammps"]["method"],
        neighbor=config["lammps"]["neighbor"],
    wildcard_constraints:
        variant=r"culsm-cpu|culsm-cuda|lammps-[0-9]+",
    threads: BENCH_THREADS
    resources:
        gpu=lambda wildcards: 1 if wildcards.variant == "culsm-cuda" else 0,
        timing=1,
        mem_mb=resources("bench", "mem_mb", 4000),
        runtime=resources("bench", "runtime", 120),
    conda:
        ENV
    script:
        "../scripts/bench.py"


rule bench_table:
    input:
        results=[L.bench(f"{scene}/{variant}.json") for scene, variant in PLAN.bench],
    output:
        table=report(
            L.bench("walltime.csv"), caption=f"{CAPTIONS}/bench.rst", category="Wall time"
        ),
        plot=report(
            L.bench("fig7_walltime.png"), caption=f"{CAPTIONS}/bench.rst", category="Wall time"
        ),
    log:
        f"{LOGS}/bench_table.log",
    benchmark:
        f"{BENCHMARKS}/bench_table.tsv"
    threads: 1
    resources:
        mem_mb=resources("bench_table", "mem_mb", 1000),
        runtime=resources("bench_table", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/bench_table.py"
