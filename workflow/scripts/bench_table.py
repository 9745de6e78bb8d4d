# Rule bench_table: imagemech.pipeline.bench.bench_table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.bench:bench_table_step")  # noqa: F821 (snakemake is injected)
