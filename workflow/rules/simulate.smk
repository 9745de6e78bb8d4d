# CuLSM runs. The backend comes from the config (auto: CUDA where a GPU is present); a run that
# may use the GPU requests one (resource gpu=1, which the Slurm executor turns into --gpus=1).


rule culsm:
    input:
        scene_json=L.scene_json(),
        binary=ENGINE,
    output:
        thermo=L.run("culsm", "thermo.csv"),
        final=L.run("culsm", "final.data"),
        dumps=directory(L.run("culsm", "dumps")),
        run=L.run("culsm", "run.json"),
    log:
        f"{LOGS}/culsm/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/culsm/{{scene}}.tsv"
    params:
        backend=lambda wildcards: PLAN.backend[wildcards.scene],
        precision=lambda wildcards: PLAN.scenes[wildcards.scene]["precision"],
        threads_requested=config["engine"]["threads"],
    threads: config["engine"]["threads"] or config["engine"]["max_threads"]
    resources:
        gpu=lambda wildcards: PLAN.gpu[wildcards.scene],
        mem_mb=resources("culsm", "mem_mb", 4000),
        runtime=resources("culsm", "runtime", 60),
    conda:
        ENV
    script:
        "../scripts/culsm.py"
