# Issue 7's measured studies (docs/studies.md): run time against error, stability, hard cases and
# Fig. 7 measured. `make studies`, or
#
#   .venv/bin/snakemake studies --cores 2 --configfile config/studies.yaml
#
# writes RESULTS/report.html (results/studies/report.html). The scenes below are ordinary
# workflow scenes; the studies only use their scene.json (the target `studies` does not run the
# per-scene pipeline or its report). About 20-25 minutes on 2 idle cores (docs/studies.md has the
# measured times); timings share the machine with whatever else runs, so run it on idle cores.
results: results/studies

engine:
  backend: cpu
  max_threads: 2

images:
  bone_ct:             # the default config's CT-like bird-bone slice (cf. the paper's Fig. 1)
    kind: ct-bone
    width: 600
    height: 400
    seed: 3
    levels: [40, 215, 135]
    blur: 1.5
    noise: 14.0
    params: {shell_thickness: 36, foam_depth: 60, foam_cells: 50, foam_porosity: 0.55, n_struts: 4, strut_width: 16}
  uniform:
    kind: uniform
    width: 400
    height: 200
    levels: [1]
    blur: 0
    noise: 0

scenes:
  # The three reference scenes of the accuracy study: stiff springs of the paper (K = 1e-3,
  # R0 = 10, breaking at 1% stretch), masses 1, grips pulled at strain rate 2e-6 until well past
  # the first break. dt = 1 is the paper's; the study sweeps its own.
  homogeneous:
    description: Homogeneous lattice with an edge notch (accuracy study).
    image: {generated: uniform}
    segment: {method: labels, n_phases: 1}
    lattice: {kind: triangular, spacing: 10}
    notches:
      - {kind: edge, edge: bottom, depth: 40, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.02}
    thermo_every: 100

  composite:
    description: Poisson composite of the default config, the paper's three spring types (accuracy study).
    generator:
      name: poisson-composite
      params: {lx: 600, ly: 300, radius: 30, area_fraction: 0.3, seed: 1}
    lattice: {kind: triangular, spacing: 10}
    notches:
      - {kind: edge, edge: bottom, depth: 60, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}
    model: {masses: [1, 1], clamp_mass: 1}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.04}
    thermo_every: 100

  bone:
    description: CT-like bone slice, segmented (image-derived scene of the accuracy study).
    image: {generated: bone_ct, pixel_size: 1.0}
    preprocess: {denoise: median, denoise_size: 5}
    segment: {method: multiotsu, n_phases: 3, order: bright-first, void_phases: [3], min_island_area: 30}
    lattice: {kind: triangular, spacing: 10}
    model: {drop_floating: true}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.04}
    thermo_every: 100

  # The paper's seven composites, exactly as in config/paper.yaml (a test keeps them equal).
  poisson_rho1.0: &composite
    description: Poisson composite, area ratio 1.0 (1000 x 1000).
    generator:
      name: poisson-composite
      params: {lx: 1000, ly: 1000, radius: 50, area_fraction: 0.3, seed: 1}
    lattice: {kind: triangular, spacing: 10}
    clamps: {width: 2}
    notches:
      - {kind: edge, edge: bottom, depth: 100, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}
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

studies:
  run: [accuracy, stability, drift, hardcases, fig7, griffith, rate]

  accuracy:
    scenes: [homogeneous, composite, bone]
    thermo_time: 100.0          # every dt is 100 / n: thermo rows at the same times in every run
    # fractions of the engine's estimate (18.26 here; 2/omega_max is ~1.4x larger): from 1/23 of
    # it (the paper's dt = 1 is 0.055) to 1.8x, past the true limit
    dt_fractions: [1.8, 1.4, 1.1, 0.9, 0.7, 0.35, 0.17, 0.085, 0.043]
    refinement: 8
    position_fraction: 0.5
    precisions: [float64, mixed]
    backends: [cpu, cuda]
    threads: [1, 2]
    cadences: {none: null, paper: 1000}   # the paper's dumps: every 1000 time units (x y vx vy)
    repeats: 3
    asymptotic_limit: 0.5
    targets: {position: 1.0e-3, energy: 1.0e-3, peak_stress: 1.0e-2, first_break: 1.0e-2}

  stability:
    scenes:
      homogeneous: {nx: 24, ny: 14, description: "homogeneous lattice, K = 1, m = 1"}
      contrast: {nx: 24, ny: 14, inclusion_radius: 4, stiffness: {"1-1": 1.0, "1-2": 0.01, "2-2": 1.0e-4},
                 description: "stiffness contrast 1e4 (soft disc)"}
      stiff_inclusion: {nx: 24, ny: 14, inclusion_radius: 4, stiffness: {"1-1": 1.0e-4, "1-2": 0.01, "2-2": 1.0},
                        description: "stiffness contrast 1e4 (stiff disc)"}
      light: {nx: 24, ny: 14, inclusion_radius: 3, stiffness: {"1-1": 1.0, "1-2": 1.0, "2-2": 1.0},
              masses: {"2": 1.0e-2}, description: "particles 100x lighter in a disc"}
    steps: 4000
    growth: 1.0e+4
    rtol: 1.0e-4
    tolerance: 0.1

  drift:
    nx: 24
    ny: 14
    velocity: 1.0e-3
    dt_fraction: 0.04           # the paper's dt = 1 is 0.039 of 2/omega_max for its stiff springs
    steps: 1000000
    every: 1000
    precisions: [float64, mixed]

  hardcases:
    cases: [contrast_1e4, contrast_1e4_soft_dt, light_1e4, light_1e4_heavy_dt, mass_breaking, through_crack,
            through_crack_dt_1.2, flying_fragment]
    lammps_ranks: 1
    neighbor: paper4

  fig7:
    scenes: [poisson_rho1.0, poisson_rho1.5, poisson_rho2.0, poisson_rho2.5, poisson_rho3.0, poisson_rho3.5,
             poisson_rho4.0]
    variants: [culsm-cpu-t1, culsm-cpu-t2, culsm-cuda, lammps-r1-paper4, lammps-r2-paper4, lammps-r1-paper100,
               lammps-r2-paper100]
    steps: 1000                 # the paper ran 100k; the table also projects to 100k
    repeats: 3
    records: bench/results/fig7_gpu.csv

  # Centre-cracked plates of one spring type (K = 1, a = 1, breaking at 1% stretch), 80 particles per
  # row, H = 1.5 W, quasi-static to failure with both breaking policies (docs/studies.md, Griffith).
  griffith:
    nx: 80
    aspect: 1.5
    k: 1.0
    a: 1.0
    eps_c: 0.01
    cracks: [0.1, 0.2, 0.3, 0.4]
    policies: [one, all]
    ftol_fraction: 1.0e-5       # FTOL = 1e-5 x the breaking force K (RC - R0)
    increments_to_failure: 200
    correction: tada
    size_series: [20, 40, 80, 160, 320]
    size_crack: 0.2
    tolerance: 0.1
    slope_tolerance: 0.1

  # A notched composite (soft discs in a stiff matrix), dynamic at strain rates 1e-4 to 1e-7 (each
  # 10x slower) with light damping, against its quasi-static curve (docs/studies.md, Rate).
  rate:
    nx: 40
    aspect: 1.0
    notch: 0.25
    inclusion_radius: 3.0
    inclusion_fraction: 0.2
    seed: 1
    springs:
      "1-1": {k: 1.0, eps_c: 0.01}
      "1-2": {k: 0.3, eps_c: 0.02}
      "2-2": {k: 0.1, eps_c: 0.05}
    damping: 0.01
    dt_fraction: 0.1
    rates: [1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7]
    final_strain: 0.012
    increments: 2400
    tolerance: 0.01

report:
  title: ImageMech studies (issue 7)

resources:
  study_fig7: {mem_mb: 8000, runtime: 240}
