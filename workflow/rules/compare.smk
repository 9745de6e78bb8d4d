# CuLSM against its matched LAMMPS twin (scenes with outputs.lammps_twin): energies, crack
# patterns, stress-strain curves (paper Figs. 4 and 5).


rule compare:
    input:
        scene_json=L.scene_json(),
        culsm_thermo=L.run("culsm", "thermo.csv"),
        lammps_thermo=L.run("lammps", "thermo.csv"),
        initial=L.model("model.data"),
        culsm_dumps=L.run("culsm", "dumps"),
        lammps_dumps=L.run("lammps", "dumps"),
        culsm_final=L.run("culsm", "final.data"),
        lammps_final=L.run("lammps", "final.data"),
    output:
        metrics=L.stage("compare", "metrics.csv"),
        energies=L.stage("compare", "energies.csv"),
        energies_plot=report(
            L.stage("compare", "fig4b_energies.png"),
            caption=f"{CAPTIONS}/energies.rst",
            category="Validation",
            subcategory="{scene}",
        ),
        fracture_plot=report(
            L.stage("compare", "fig5_fracture.png"),
            caption=f"{CAPTIONS}/fracture.rst",
            category="Fracture",
            subcategory="{scene}",
        ),
        curves_plot=L.stage("compare", "stress_strain.png"),
        result=L.stage("compare", "compare.json"),
    log:
        f"{LOGS}/compare/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/compare/{{scene}}.tsv"
    wildcard_constraints:
        scene=only(PLAN.twins),
    threads: 1
    resources:
        mem_mb=resources("compare", "mem_mb", 2000),
        runtime=resources("compare", "runtime", 10),
    conda:
        ENV
    script:
        "../scripts/compare.py"
