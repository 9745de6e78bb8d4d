# Rule oscillator_model: imagemech.pipeline.model.oscillator_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.model:oscillator_step")  # noqa: F821 (snakemake is injected)
