# Rule lattice: imagemech.pipeline.model.lattice_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.model:lattice_step")  # noqa: F821 (snakemake is injected)
