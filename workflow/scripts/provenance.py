# Rule provenance: imagemech.pipeline.provenance.provenance_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.pipeline.provenance:provenance_step")  # noqa: F821 (snakemake is injected)
