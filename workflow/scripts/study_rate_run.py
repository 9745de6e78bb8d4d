# Rule study_rate_run: imagemech.studies.rate:run_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.rate:run_step")  # noqa: F821 (snakemake is injected)
