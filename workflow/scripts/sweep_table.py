# Rule sweep_table: imagemech.pipeline.sweep.sweep_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.sweep:sweep_step")  # noqa: F821 (snakemake is injected)
