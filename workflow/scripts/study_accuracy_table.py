# Rule study_accuracy_table: imagemech.studies.steps:accuracy_table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:accuracy_table_step")  # noqa: F821 (snakemake is injected)
