# Rule study_griffith_plate: imagemech.studies.griffith:plate_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.griffith:plate_step")  # noqa: F821 (snakemake is injected)
