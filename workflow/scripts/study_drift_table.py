# Rule study_drift_table: imagemech.studies.steps:drift_table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:drift_table_step")  # noqa: F821 (snakemake is injected)
