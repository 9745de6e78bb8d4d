# Rule fields: imagemech.pipeline.compare.fields_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.compare:fields_step")  # noqa: F821 (snakemake is injected)
