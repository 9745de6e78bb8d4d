# Rule culsm: imagemech.pipeline.runs.culsm_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.runs:culsm_step")  # noqa: F821 (snakemake is injected)
