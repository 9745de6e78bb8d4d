# Rule study_drift: imagemech.studies.steps:drift_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:drift_step")  # noqa: F821 (snakemake is injected)
