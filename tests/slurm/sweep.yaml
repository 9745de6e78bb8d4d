# The sweep of the Slurm test (tests/slurm/test_slurm.py): two grid points of a small notched
# Poisson composite (234 particles, 10,000 steps), each with its LAMMPS twin, so one run has every
# kind of cluster job (lattice, scene, culsm, lammps, properties, compare) twice. The local run
# takes about 25 s on two idle cores; on Slurm each job costs two Snakemake start-ups (batch
# script and job step) and the plugin's polling, not the physics.
results: results

engine:
  backend: auto        # CPU here; with the profile's engine.gpu: present, CuLSM jobs request a GPU
  threads: 1
  max_threads: 1

lammps:
  ranks: 1             # one rank: LAMMPS runs in-process and is deterministic, so bit-for-bit comparable

sweep:
  name: slurm
  base:
    description: Slurm test point, a 200 x 100 Poisson composite with its LAMMPS twin.
    generator:
      name: poisson-composite
      params: {lx: 200, ly: 100, radius: 15, area_fraction: 0.2, seed: 0}
    lattice: {kind: triangular, spacing: 10}
    notches:
      - {kind: edge, edge: bottom, depth: 20, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.02}
    thermo_every: 100
    outputs:
      lammps_twin: true
      crack_strain: 0.015
  grid:
    seed: {path: generator.params.seed, values: [0, 1]}

report:
  title: ImageMech Slurm test sweep
