# Snakemake profile for a Slurm cluster, with snakemake-executor-plugin-slurm (pinned):
#
#   make setup          # installs snakemake-executor-plugin-slurm (pinned) into .venv
#
#   .venv/bin/snakemake --profile profiles/slurm --configfile config/sweep.yaml
#
# Run it on the login node: the bookkeeping rules (report, provenance, tables) run there, every
# other job becomes one sbatch job with the rule's threads (--cpus-per-task), mem_mb (--mem) and
# runtime (-t, minutes). docs/slurm.md is the how-to (GPU partition, accounts, job states, what
# was tested); tests/slurm/run.sh runs this profile on a real one-node Slurm.
#
# Edit the account and partitions below. A --default-resources or --set-resources given on the
# command line replaces the whole list here, so repeat what you keep.
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
rerun-incomplete: true
keep-going: true
printshellcmds: true

# The login node that plans the run usually has no GPU, the compute nodes do: plan the CuLSM runs
# on CUDA (engine.backend auto then requests a GPU for each of them, and the culsm-cuda timings
# of the bench section are kept). On a CPU-only cluster pass --config "engine={gpu: absent}"
# (it replaces this line).
config:
  - "engine={gpu: present}"

default-resources:
  slurm_account: "your_account"       # sacctmgr show associations user=$USER format=account
  slurm_partition: "cpu"               # the CPU partition
  mem_mb: 2000
  runtime: 30                          # minutes

set-resources:
  culsm:
    slurm_partition: "gpu"             # the GPU partition; gpu=1 becomes --gpus=1
    # gpu_model: "a100"                # ask for a model: --gpus=a100:1
  bench:
    slurm_partition: "gpu"             # the culsm-cuda timings need a GPU; the others run there too, on one node each
  lammps:
    mem_mb: 8000
    # One task with lammps.ranks CPUs (--ntasks=1 --cpus-per-task=RANKS): the mpich wheel's
    # mpiexec starts the ranks inside the job step. The rule's tasks=RANKS would make the plugin
    # ask for RANKS tasks of RANKS CPUs each, RANKS^2 CPUs. For RANKS > 1 also export
    # HYDRA_LAUNCHER=fork (docs/slurm.md, "Multi-rank LAMMPS twins").
    tasks: 1
