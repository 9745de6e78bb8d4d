# Particle models: img2particle lattices (clamps, notches, springs per phase pair) from a
# generator or a segmented image, the two-particle oscillator, and the scene both engines run.


rule lattice:
    input:
        labels=lambda wildcards: (
            L.segment("phases.png", wildcards.scene) if wildcards.scene in PLAN.segmented else []
        ),
        segment_info=lambda wildcards: (
            L.segment("segment.json", wildcards.scene) if wildcards.scene in PLAN.segmented else []
        ),
    output:
        data=L.model("model.data"),
        springs=L.model("model.springs.json"),
        meta=L.model("model.meta.json"),
        phases=L.model("phases.png"),
        figure=report(
            L.model("model.png"),
            caption=f"{CAPTIONS}/model.rst",
            category="Scenes",
            subcategory="{scene}",
        ),
    log:
        f"{LOGS}/lattice/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/lattice/{{scene}}.tsv"
    params:
        scene=scene_cfg,
    wildcard_constraints:
        scene=only(PLAN.lattice),
    threads: 1
    resources:
        mem_mb=resources("lattice", "mem_mb", 2000),
        runtime=resources("lattice", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/lattice.py"


rule oscillator_model:
    output:
        data=L.model("model.data"),
    log:
        f"{LOGS}/oscillator_model/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/oscillator_model/{{scene}}.tsv"
    params:
        scene=scene_cfg,
    wildcard_constraints:
        scene=only(PLAN.oscillators),
    threads: 1
    resources:
        mem_mb=resources("oscillator_model", "mem_mb", 500),
        runtime=resources("oscillator_model", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/oscillator_model.py"


rule scene:
    input:
        data=L.model("model.data"),
        springs=lambda wildcards: (
            L.model("model.springs.json", wildcards.scene) if wildcards.scene in PLAN.lattice else []
        ),
    output:
        out=L.scene_json(),
    log:
        f"{LOGS}/scene/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/scene/{{scene}}.tsv"
    params:
        name=lambda wildcards: wildcards.scene,
        cfg=scene_cfg,
        images=scene_images,
    threads: 1
    resources:
        mem_mb=resources("scene", "mem_mb", 1000),
        runtime=resources("scene", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/scene.py"
