# Rule study_fig7: imagemech.studies.steps:fig7_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:fig7_step")  # noqa: F821 (snakemake is injected)
