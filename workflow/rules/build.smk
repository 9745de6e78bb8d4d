# The CuLSM engine, built with CMake exactly as `make engine` does (CUDA backend when nvcc is
# found, CULSM_CUDA=AUTO). Left out when engine.binary names a prebuilt executable.
ENGINE_SOURCES = sorted(
    str(p)
    for p in (REPO / "culsm_src").rglob("*")
    if p.is_file() and p.suffix in {".cpp", ".hpp", ".h", ".cu", ".cuh", ".in", ".txt", ".cmake"}
)


if not config["engine"]["binary"]:

    rule build_engine:
        input:
            cmake=str(REPO / "CMakeLists.txt"),
            sources=ENGINE_SOURCES,
        output:
            ENGINE,
        log:
            f"{LOGS}/build_engine.log",
        benchmark:
            f"{BENCHMARKS}/build_engine.tsv"
        params:
            source=lambda wildcards, input: str(Path(input.cmake).parent),
            build=lambda wildcards, output: str(Path(output[0]).parent.parent),
            cuda=config["engine"]["cuda"],
        threads: config["engine"]["build_threads"]
        resources:
            mem_mb=resources("build_engine", "mem_mb", 4000),
            runtime=resources("build_engine", "runtime", 30),
        conda:
            ENV
        shell:
            "(cmake -S {params.source:q} -B {params.build:q} -DCULSM_CUDA={params.cuda} "
            "&& cmake --build {params.build:q} --target culsm -j{threads}) > {log:q} 2>&1"
