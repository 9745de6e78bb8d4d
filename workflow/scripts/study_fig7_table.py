# Rule study_fig7_table: imagemech.studies.steps:fig7_table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.steps:fig7_table_step")  # noqa: F821 (snakemake is injected)
