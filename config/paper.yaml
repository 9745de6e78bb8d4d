# The paper's study (Figs. 3-7): seven Poisson composites, area ratio rho_A = 1.0 .. 4.0 of a
# 1000 x 1000 square (side 1000 sqrt(rho_A), about 12k to 47k particles at spacing 10), soft
# inclusions (radius 50, 30% of the area) in a stiff matrix, the three spring types of Table 1,
# masses 1, dt = 1, strain rate 1e-6 for 100k steps (grip strain 0.1), dumps every 1000 steps,
# thermo every 100; each beside its matched LAMMPS twin (Figs. 4-6) and timed on CuLSM CPU/GPU and
# LAMMPS on 1, 2 and 4 ranks (Fig. 7); plus the oscillator of Fig. 3.
# At this rate the grips' start-up wave dominates the clamp reaction and springs break within a
# wave transit time, so the modulus fit is poor and reported as not determined (analysis.min_fit_r2),
# and the peak search skips that first transit (analysis.startup_transits).
#
#   snakemake --cores 8 --configfile config/paper.yaml                       # one machine
#   snakemake --profile profiles/slurm --configfile config/paper.yaml         # a Slurm cluster
#
# The paper does not give the inclusion radius, area fraction, seeds or notch size (its Table 2
# is an image): the values below are ours. Run time, measured on a 2-core VM: the seven LAMMPS
# twins 3-12 min each on one rank (51 min in all), the CuLSM runs 0.5-2 min each, and the 28
# timing runs of Fig. 7 (each alone on the machine) about 2 h, LAMMPS on one rank 150-640 s each:
# some 3-3.5 h in all with --cores 2. An interrupted run resumes where it stopped.
results: results/paper

engine:
  backend: auto
  threads: null        # one thread per 2048 particles (6 to 23 here), at most max_threads
  max_threads: 8

lammps:
  ranks: 1
  method: shiftcut+break
  neighbor: paper4

scenes:
  oscillator:
    kind: oscillator
    description: Two-particle harmonic oscillator against the analytic solution (paper Fig. 3).
    oscillator: {mass: 1.0, k: 1.0e-4, r0: 10.0, x0: 15.0, dt: 1.0, duration: 1000.0, every: 10}
    checks: {oscillator_error: 1.0e-3}

  poisson_rho1.0: &composite
    description: Poisson composite, area ratio 1.0 (1000 x 1000).
    generator:
      name: poisson-composite
      params: {lx: 1000, ly: 1000, radius: 50, area_fraction: 0.3, seed: 1}
    lattice: {kind: triangular, spacing: 10}
    clamps: {width: 2}
    notches:
      - {kind: edge, edge: bottom, depth: 100, width: 20}
    springs:                                              # the paper's Table 1
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}      # stiff-stiff
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}        # soft-soft
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}     # stiff-soft
    model: {masses: [1, 1], clamp_mass: 1}
    loading: {axis: x, strain_rate: 1.0e-6, steps: 100000}
    dt: 1.0
    thermo_every: 100
    outputs:
      dumps: {every: 1000}
      fields: {strains: [0.02]}
      crack_strain: 0.075
      lammps_twin: true
    checks: {energy_rel_diff: 1.0e-6}

  poisson_rho1.5:
    <<: *composite
    description: Poisson composite, area ratio 1.5 (1220 x 1220).
    generator:
      name: poisson-composite
      params: {lx: 1220, ly: 1220, radius: 50, area_fraction: 0.3, seed: 2}
    notches:
      - {kind: edge, edge: bottom, depth: 122, width: 20}

  poisson_rho2.0:
    <<: *composite
    description: Poisson composite, area ratio 2.0 (1410 x 1410).
    generator:
      name: poisson-composite
      params: {lx: 1410, ly: 1410, radius: 50, area_fraction: 0.3, seed: 3}
    notches:
      - {kind: edge, edge: bottom, depth: 141, width: 20}

  poisson_rho2.5:
    <<: *composite
    description: Poisson composite, area ratio 2.5 (1580 x 1580).
    generator:
      name: poisson-composite
      params: {lx: 1580, ly: 1580, radius: 50, area_fraction: 0.3, seed: 4}
    notches:
      - {kind: edge, edge: bottom, depth: 158, width: 20}

  poisson_rho3.0:
    <<: *composite
    description: Poisson composite, area ratio 3.0 (1730 x 1730).
    generator:
      name: poisson-composite
      params: {lx: 1730, ly: 1730, radius: 50, area_fraction: 0.3, seed: 5}
    notches:
      - {kind: edge, edge: bottom, depth: 173, width: 20}

  poisson_rho3.5:
    <<: *composite
    description: Poisson composite, area ratio 3.5 (1870 x 1870).
    generator:
      name: poisson-composite
      params: {lx: 1870, ly: 1870, radius: 50, area_fraction: 0.3, seed: 6}
    notches:
      - {kind: edge, edge: bottom, depth: 187, width: 20}

  poisson_rho4.0:
    <<: *composite
    description: Poisson composite, area ratio 4.0 (2000 x 2000).
    generator:
      name: poisson-composite
      params: {lx: 2000, ly: 2000, radius: 50, area_fraction: 0.3, seed: 7}
    notches:
      - {kind: edge, edge: bottom, depth: 200, width: 20}

  # The same seven composites loaded quasi-statically (README, "Quasi-static or dynamic loading"):
  # same geometry, springs and seeds, grips moved in increments of 5e-4 in grip strain with free
  # transverse grips and each increment relaxed by FIRE, as the default composite
  # (config/config.yaml); failure at 20% of the peak, the run halted at 15%. They give the
  # modulus, strength and fracture energy against the area ratio (RESULTS/sweep/area_ratio.csv and
  # area_ratio.png: the rule area_ratio gathers quasi-static scenes named PREFIX_rhoVALUE). No
  # LAMMPS twin and no fields: the twins and figures of the paper are the dynamic scenes' above.
  # Cost, measured on a 2-core VM (CPU backend, 2 threads): poisson_qs_rho1.0 (about 12k
  # particles) relaxed its first 8 increments (elastic branch, ~300 FIRE iterations each) in
  # 1.5 min; the first breaks at grip strain ~0.004 start avalanches of 15k-45k FIRE iterations
  # per relaxation, and 13 increments took 8.5 min (the cores shared with a reduced run for part
  # of it). The whole run was not timed: expect tens of minutes for rho 1.0 and hours for the
  # seven together (cost grows with particles x gauge length). A reduced run (rho 1.0 and 1.5 at
  # 400 x 400 and 490 x 490, radius 20, 1 thread) took 1.6 and 3.5 min, every property determined.
  poisson_qs_rho1.0: &quasistatic
    <<: *composite
    description: Poisson composite, area ratio 1.0 (1000 x 1000), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1000, ly: 1000, radius: 50, area_fraction: 0.3, seed: 1}
    notches:
      - {kind: edge, edge: bottom, depth: 100, width: 20}
    loading: {mode: quasistatic, axis: x, strain_rate: 1.0e-6, strain_step: 5.0e-4, final_strain: 0.08,
              transverse: free, halt_failure: 0.15}
    analysis: {failure_fraction: 0.2, poisson_strain: 0.0025}
    outputs: {}              # no twin, no fields: dumps every 5 increments for Poisson's ratio
    checks: {}               # the modulus bounds are checked unasked

  poisson_qs_rho1.5:
    <<: *quasistatic
    description: Poisson composite, area ratio 1.5 (1220 x 1220), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1220, ly: 1220, radius: 50, area_fraction: 0.3, seed: 2}
    notches:
      - {kind: edge, edge: bottom, depth: 122, width: 20}

  poisson_qs_rho2.0:
    <<: *quasistatic
    description: Poisson composite, area ratio 2.0 (1410 x 1410), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1410, ly: 1410, radius: 50, area_fraction: 0.3, seed: 3}
    notches:
      - {kind: edge, edge: bottom, depth: 141, width: 20}

  poisson_qs_rho2.5:
    <<: *quasistatic
    description: Poisson composite, area ratio 2.5 (1580 x 1580), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1580, ly: 1580, radius: 50, area_fraction: 0.3, seed: 4}
    notches:
      - {kind: edge, edge: bottom, depth: 158, width: 20}

  poisson_qs_rho3.0:
    <<: *quasistatic
    description: Poisson composite, area ratio 3.0 (1730 x 1730), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1730, ly: 1730, radius: 50, area_fraction: 0.3, seed: 5}
    notches:
      - {kind: edge, edge: bottom, depth: 173, width: 20}

  poisson_qs_rho3.5:
    <<: *quasistatic
    description: Poisson composite, area ratio 3.5 (1870 x 1870), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 1870, ly: 1870, radius: 50, area_fraction: 0.3, seed: 6}
    notches:
      - {kind: edge, edge: bottom, depth: 187, width: 20}

  poisson_qs_rho4.0:
    <<: *quasistatic
    description: Poisson composite, area ratio 4.0 (2000 x 2000), quasi-static, transverse-free grips.
    generator:
      name: poisson-composite
      params: {lx: 2000, ly: 2000, radius: 50, area_fraction: 0.3, seed: 7}
    notches:
      - {kind: edge, edge: bottom, depth: 200, width: 20}

bench:
  scenes: [poisson_rho1.0, poisson_rho1.5, poisson_rho2.0, poisson_rho2.5, poisson_rho3.0, poisson_rho3.5, poisson_rho4.0]
  culsm_backends: [cpu, cuda]
  culsm_threads: 1
  lammps_ranks: [1, 2, 4]
  steps: null          # the full 100k steps, as the paper timed them

report:
  title: ImageMech reproduction of the paper (Figs. 3-7)

resources:
  culsm: {mem_mb: 8000, runtime: 240}
  lammps: {mem_mb: 8000, runtime: 1440}
  bench: {mem_mb: 8000, runtime: 1440}
  fields: {mem_mb: 8000, runtime: 30}
  compare: {mem_mb: 8000, runtime: 30}
  properties: {mem_mb: 8000, runtime: 30}
