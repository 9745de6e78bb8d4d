# The failing run of the Slurm test: one image scene whose "scan" is not an image (the test writes
# not-an-image.png into the run's working directory), so its first job, segment, fails on Slurm
# and the workflow must name that job's logs.
results: results

engine:
  threads: 1
  max_threads: 1

scenes:
  broken:
    description: A scan that is not an image; img2particle rejects it.
    image: {path: not-an-image.png}
    segment: {method: otsu, n_phases: 2}
    lattice: {kind: triangular, spacing: 10}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.02}
