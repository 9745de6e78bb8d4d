# Rule study_griffith_sizes: imagemech.studies.griffith:sizes_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.griffith:sizes_step")  # noqa: F821 (snakemake is injected)
