# Rule lammps: imagemech.lammps.twin.lammps_twin_step (log, inputs, outputs and params passed by name):
# the matched dynamic input, or the quasi-static driver when the scene has `quasistatic`.
from imagemech.pipeline.smk import call

call(snakemake, "imagemech.lammps.twin:lammps_twin_step")  # noqa: F821 (snakemake is injected)
