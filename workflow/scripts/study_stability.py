# Rule study_stability: imagemech.studies.steps:stability_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:stability_step")  # noqa: F821 (snakemake is injected)
