# Rule study_rate_table: imagemech.studies.rate:table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.rate:table_step")  # noqa: F821 (snakemake is injected)
