# Virial stress and Lagrangian strain maps (paper Fig. 6), one job per requested strain only;
# beside the LAMMPS twin's when the scene has one.


rule fields:
    input:
        scene_json=L.scene_json(),
        culsm_dumps=L.run("culsm", "dumps"),
        lammps_dumps=lambda wildcards: [L.run("lammps", "dumps", wildcards.scene)] if is_twin(wildcards) else [],
    output:
        table=L.stage("fields", "fields_e{strain}.csv"),
        stress_plot=report(
            L.stage("fields", "stress_e{strain}.png"),
            caption=f"{CAPTIONS}/fields.rst",
            category="Fields",
            subcategory="{scene}",
        ),
        strain_plot=report(
            L.stage("fields", "strain_e{strain}.png"),
            caption=f"{CAPTIONS}/fields.rst",
            category="Fields",
            subcategory="{scene}",
        ),
    log:
        f"{LOGS}/fields/{{scene}}_e{{strain}}.log",
    benchmark:
        f"{BENCHMARKS}/fields/{{scene}}_e{{strain}}.tsv"
    params:
        strain=lambda wildcards: wildcards.strain,
    wildcard_constraints:
        scene=only(PLAN.fields),
        strain=r"[0-9.eE+-]+",
    threads: 1
    resources:
        mem_mb=resources("fields", "mem_mb", 2000),
        runtime=resources("fields", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/fields.py"
