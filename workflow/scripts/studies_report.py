# Rule studies_report: imagemech.studies.report:report_step (log, inputs, outputs and params passed by name).
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.studies.report:report_step")  # noqa: F821 (snakemake is injected)
