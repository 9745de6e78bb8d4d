# Snakemake profile for a Slurm cluster, with snakemake-executor-plugin-slurm:
#
#   pip install snakemake-executor-plugin-slurm        # into the environment that runs snakemake
#   snakemake --profile profiles/slurm --configfile config/sweep.yaml
#
# Edit the account and partitions below (or pass --default-resources on the command line, which
# replaces the whole default-resources list). Each job becomes one sbatch job with the rule's
# threads (--cpus-per-task), mem_mb (--mem) and runtime (--time); the CuLSM jobs that may use
# CUDA carry the resource gpu=1, which the plugin turns into --gpus=1 (--gpus=MODEL:1 with
# gpu_model). docs/workflow.md, "Clusters", explains the rest.
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
rerun-incomplete: true
keep-going: true
printshellcmds: true

# The login node that plans the run usually has no GPU, the compute nodes do: plan the CuLSM runs
# on CUDA (engine.backend auto then requests a GPU for each of them, and the culsm-cuda timings
# of the bench section are kept). Use "engine={gpu: absent}" on a CPU-only cluster.
config:
  - "engine={gpu: present}"

default-resources:
  slurm_account: "your_account"       # sacctmgr show associations user=$USER
  slurm_partition: "cpu"               # the CPU partition
  mem_mb: 2000
  runtime: 30                          # minutes

set-resources:
  culsm:
    slurm_partition: "gpu"             # the GPU partition
    # gpu_model: "a100"                # ask for a model: --gpus=a100:1
  bench:
    slurm_partition: "gpu"             # the culsm-cuda timings need a GPU; the others run there too, on one node each
  lammps:
    mem_mb: 8000
