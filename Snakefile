# ImageMech workflow: image -> lattice -> CuLSM (+ matched LAMMPS twin) -> fields, comparisons,
# material properties, benchmarks -> report.  `snakemake --cores 2` runs the default scenes of
# config/config.yaml; `--configfile config/paper.yaml` (or sweep.yaml) runs another study.
# docs/workflow.md is the reference; the rule logic lives in imagemech/pipeline/.
from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")

# The embedded default, unless configs are given on the command line (they replace it rather
# than merge into it, so paper.yaml does not inherit the default scenes).
if not workflow.overwrite_configfiles:

    configfile: Path(workflow.basedir) / "config" / "config.yaml"


report: "reports/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/build.smk"
include: "workflow/rules/images.smk"
include: "workflow/rules/lattice.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/lammps.smk"
include: "workflow/rules/properties.smk"
include: "workflow/rules/fields.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/bench.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/report.smk"


# Light bookkeeping jobs stay on the submitting machine under a cluster executor.
localrules:
    all,
    bench_table,
    sweep_table,
    provenance,
    report,


rule all:
    default_target: True
    input:
        final_outputs(),
