# Rule study_griffith_table: imagemech.studies.griffith:table_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.griffith:table_step")  # noqa: F821 (snakemake is injected)
