# Config validation, the run plan, paths and input functions shared by all rules.
import json

from imagemech.pipeline.bench import cores_needed
from imagemech.pipeline import config as pipeline_config
from imagemech.pipeline.layout import Layout
from imagemech.pipeline.report import plan_for_report
from imagemech.pipeline.runs import gpu_name

# Keys, types and ranges (snakemake.utils.validate against the JSON schema, defaults filled in),
# then the cross-key rules; either stops here with a message naming the config file and the key.
with pipeline_config.in_files(workflow.configfiles):
    pipeline_config.validate(config, workflow.source_path("../schemas/config.schema.yaml"))
    GPU = config["engine"]["gpu"]
    PLAN = pipeline_config.make_plan(config, gpu_present=(gpu_name() is not None) if GPU == "auto" else GPU == "present")

L = Layout(config["results"])
LOGS = config["logs"]
BENCHMARKS = config["benchmarks"]
ENV = "../envs/imagemech.yaml"
REPO = Path(workflow.basedir)
CAPTIONS = "../../reports/captions"


def _engine_binary():
    if config["engine"]["binary"]:
        return config["engine"]["binary"]
    build = Path(config["engine"]["build_dir"])
    return str((build if build.is_absolute() else REPO / build) / "bin" / "culsm")


ENGINE = _engine_binary()


def only(names):
    """Wildcard constraint matching exactly these scene (or image) names."""
    return PLAN.scene_regex(list(names))


def resources(rule, key, default):
    per_rule = config["resources"].get(rule, {})
    return per_rule.get(key, config["resources"].get("default", {}).get(key, default))


def scene_cfg(wildcards):
    return PLAN.scenes[wildcards.scene]


def is_twin(wildcards):
    return wildcards.scene in PLAN.twins


def segment_input(wildcards):
    img = PLAN.scenes[wildcards.scene]["image"]
    return L.image(img["generated"]) if img["generated"] else img["path"]


def scene_images(wildcards):
    """The images-section entry a scene uses (so editing another image does not rerun it)."""
    s = PLAN.scenes[wildcards.scene]
    name = s.get("image", {}).get("generated")
    return {name: config["images"][name]} if name else {}


def scene_outputs(name):
    """Everything one scene produces for the report."""
    s = PLAN.scenes[name]
    out = [L.run("culsm", "run.json", name)]
    if s["kind"] == "oscillator":
        return out + [L.stage("oscillator", f, name) for f in ("oscillator.json", "fig3_oscillator.png")]
    out += [L.model("model.png", name)]
    out += [L.stage("properties", f, name) for f in ("properties.json", "stress_strain.png", "crack.png")]
    if name in PLAN.segmented:
        out.append(L.segment("segmentation.png", name))
    if name in PLAN.twins:
        out += [L.run("lammps", "run.json", name), L.stage("compare", "compare.json", name)]
        out += [L.stage("compare", f, name) for f in ("fig4b_energies.png", "fig5_fracture.png", "stress_strain.png")]
    for e in PLAN.fields.get(name, ()):
        label = pipeline_config.strain_label(e)
        out += [L.stage("fields", f"{f}_e{label}.{x}", name) for f, x in (("fields", "csv"), ("stress", "png"), ("strain", "png"))]
    return out


# Every timing job reserves the cores of the widest variant (Snakemake caps it at --cores), so on
# a small machine no other job runs beside a timed one and skews it (as rule study_fig7).
BENCH_THREADS = max([cores_needed(v, config["bench"]["culsm_threads"]) for _, v in PLAN.bench] or [1])


def report_inputs():
    out = [p for n in PLAN.scenes for p in scene_outputs(n)]
    if PLAN.bench:
        out += [L.bench("walltime.csv"), L.bench("fig7_walltime.png")]
    if PLAN.has_sweep:
        out += [L.sweep("table.csv"), L.sweep("sweep.png")]
    return out


def final_outputs():
    return [L.report("report.html"), L.report("summary.json")]


wildcard_constraints:
    scene=only(PLAN.scenes),
    image=only(PLAN.images),
