# Pictures the workflow draws itself (images section), and their segmentation into phases.


rule image:
    output:
        png=L.image(),
        meta=L.image(ext="json"),
    log:
        f"{LOGS}/image/{{image}}.log",
    benchmark:
        f"{BENCHMARKS}/image/{{image}}.tsv"
    params:
        spec=lambda wildcards: config["images"][wildcards.image],
    threads: 1
    resources:
        mem_mb=resources("image", "mem_mb", 1000),
        runtime=resources("image", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/image.py"


rule segment:
    input:
        image=segment_input,
    output:
        labels=L.segment("phases.png"),
        figure=report(
            L.segment("segmentation.png"),
            caption=f"{CAPTIONS}/segmentation.rst",
            category="Scenes",
            subcategory="{scene}",
        ),
        info=L.segment("segment.json"),
    log:
        f"{LOGS}/segment/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/segment/{{scene}}.tsv"
    params:
        scene=scene_cfg,
    wildcard_constraints:
        scene=only(PLAN.segmented),
    threads: 1
    resources:
        mem_mb=resources("segment", "mem_mb", 2000),
        runtime=resources("segment", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/segment.py"
