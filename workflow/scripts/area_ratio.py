# Rule area_ratio: imagemech.pipeline.sweep.area_ratio_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.sweep:area_ratio_step")  # noqa: F821 (snakemake is injected)
