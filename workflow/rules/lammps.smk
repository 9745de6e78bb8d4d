# The matched LAMMPS twin of a scene, only where outputs.lammps_twin is true: the dynamic input of
# imagemech.lammps.input, or, for a scene with `quasistatic`, the driver of
# imagemech.lammps.quasistatic (one rank; it also leaves broken.csv beside thermo.csv).


rule lammps:
    input:
        scene_json=L.scene_json(),
    output:
        thermo=L.run("lammps", "thermo.csv"),
        final=L.run("lammps", "final.data"),
        dumps=directory(L.run("lammps", "dumps")),
        run=L.run("lammps", "run.json"),
    log:
        f"{LOGS}/lammps/{{scene}}.log",
    benchmark:
        f"{BENCHMARKS}/lammps/{{scene}}.tsv"
    params:
        ranks=config["lammps"]["ranks"],
        method=config["lammps"]["method"],
        neighbor=config["lammps"]["neighbor"],
        minimizer=config["lammps"].get("minimizer", "fire"),
    wildcard_constraints:
        scene=only(PLAN.twins),
    threads: config["lammps"]["ranks"]
    resources:
        mem_mb=resources("lammps", "mem_mb", 4000),
        runtime=resources("lammps", "runtime", 120),
        tasks=config["lammps"]["ranks"],
    conda:
        ENV
    script:
        "../scripts/lammps.py"
