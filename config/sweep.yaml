# A parameter grid over a small Poisson composite: inclusion area fraction x soft spring constant
# x generator seed, and time step x precision. Snakemake expands the grid into one scene per
# point (grid_af0.1_ks1e-05_seed0_dt1_precfloat64, ...), runs each through the ordinary rules and
# gathers the properties into RESULTS/sweep/table.csv and sweep.png.
#
#   snakemake --cores 2 --configfile config/sweep.yaml                        # locally (36 scenes)
#   snakemake --profile profiles/slurm --configfile config/sweep.yaml         # on a Slurm cluster
results: results/sweep

engine:
  backend: auto
  threads: 1
  max_threads: 1

sweep:
  name: grid
  base:
    description: Sweep point of a 400 x 200 Poisson composite.
    generator:
      name: poisson-composite
      params: {lx: 400, ly: 200, radius: 20, area_fraction: 0.2, seed: 0}
    lattice: {kind: triangular, spacing: 10}
    notches:
      - {kind: edge, edge: bottom, depth: 40, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}     # springs.0: stiff-stiff
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}       # springs.1: soft-soft
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}    # springs.2: stiff-soft
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.05}
    thermo_every: 100
  grid:
    af: {path: generator.params.area_fraction, values: [0.1, 0.2, 0.3]}
    ks: {path: springs.1.K, values: [1.0e-5, 1.0e-4]}
    seed: {path: generator.params.seed, values: [0, 1, 2]}
    dt: {path: dt, values: [1.0, 0.5]}
    prec: {path: precision, values: [float64, mixed]}   # culsm --precision (culsm_src/README.md)

report:
  title: ImageMech sweep over area fraction, soft stiffness, seed and time step
