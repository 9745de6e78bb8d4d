# Rule study_hardcase: imagemech.studies.steps:hardcase_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:hardcase_step")  # noqa: F821 (snakemake is injected)
