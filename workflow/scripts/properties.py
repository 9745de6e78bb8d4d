# Rule properties: imagemech.pipeline.curves.properties_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.curves:properties_step")  # noqa: F821 (snakemake is injected)
