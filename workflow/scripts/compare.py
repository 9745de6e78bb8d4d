# Rule compare: imagemech.pipeline.compare.compare_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.compare:compare_step")  # noqa: F821 (snakemake is injected)
