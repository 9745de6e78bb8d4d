# Reading each CuLSM run: stress-strain curve, properties and crack pattern (every lattice scene),
# and the oscillator against its analytic solution (oscillator scenes).


rule properties:
    input:
        scene_json=L.scene_json(),
        thermo=L.run("culsm", "thermo.csv"),
        initial=L.model("model.data"),
        final=L.run("culsm", "final.data"),
        dumps=L.run("culsm", "dumps"),
        run=L.run("culsm", "run.json"),
    output:
        table=report(
            L.stage("properties", "properties.csv"),
            caption=f"{CAPTIONS}/properties.rst",
            category="Properties",
            subcategory="{scene}",
        ),
        curve_table=L.stage("properties", "stress_strain.csv"),
        plot=report(
            L.stage("properties", "stress_strain.png"),
            caption=f"{CAPTIONS}/stress_strain.rst",
            category="Properties",
            subcategory="{scene}",
        ),
        crack=report(
            L.stage("properties", "crack.png"),
            caption=f"{CAPTIONS}/crack.rst",
            category="Fracture",
            subcategory="{scene}",
        ),
        result=L.stage("properties", "properties.json"),
    log:
        f"{LOGS}/properties/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/properties/{{scene}}.tsv"
    wildcard_constraints:
        scene=only(PLAN.lattice),
    threads: 1
    resources:
        mem_mb=resources("properties", "mem_mb", 2000),
        runtime=resources("properties", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/properties.py"


rule oscillator:
    input:
        scene_json=L.scene_json(),
        dumps=L.run("culsm", "dumps"),
    output:
        table=L.stage("oscillator", "trajectory.csv"),
        plot=report(
            L.stage("oscillator", "fig3_oscillator.png"),
            caption=f"{CAPTIONS}/oscillator.rst",
            category="Validation",
            subcategory="{scene}",
        ),
        result=L.stage("oscillator", "oscillator.json"),
    log:
        f"{LOGS}/oscillator/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/oscillator/{{scene}}.tsv"
    wildcard_constraints:
        scene=only(PLAN.oscillators),
    threads: 1
    resources:
        mem_mb=resources("oscillator", "mem_mb", 1000),
        runtime=resources("oscillator", "runtime", 5),
    conda:
        ENV
    script:
        "../scripts/oscillator.py"
