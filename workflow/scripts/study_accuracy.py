# Rule study_accuracy: imagemech.studies.steps:accuracy_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:accuracy_step")  # noqa: F821 (snakemake is injected)
