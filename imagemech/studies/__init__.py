"""Measured studies of issue 7: run time against error, numerical stability, hard cases, Fig. 7.

Modules (each small, typed and tested in ``tests/studies``):

``engine``      what this culsm build can do (precisions, CUDA devices), its stability estimate,
                one run's outcome (ok / unstable / unsupported / no GPU here), finiteness of outputs
``lattices``    small triangular lattices with phases, clamps, masses and initial velocities
``modes``       the assembled stiffness matrix, omega_max from ``scipy.sparse.linalg.eigsh``, and
                the engine's Gershgorin bound re-derived in numpy
``timing``      medians of interleaved repeats
``accuracy``    dt x precision x backend x threads x output-cadence sweeps against a converged
                reference run; Pareto fronts and recommended settings
``stability``   the measured blow-up dt against 2/omega_max and the engine's check (Gershgorin
                warning, Lanczos refusal); long NVE runs
``hardcases``   stiffness contrast, light particles, mass breaking, a through crack, flying
                fragments: CuLSM against LAMMPS, or a clean instability stop; never non-finite output
``fig7``        wall time against particle number for the paper's seven composites (paper Fig. 7)
``report``      the self-contained ``RESULTS/report.html`` of the studies
``steps``       the Snakemake rule functions (``workflow/rules/studies.smk``)

docs/studies.md describes the designs, the tolerances and the measured numbers.
"""
