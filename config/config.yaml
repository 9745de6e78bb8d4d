# The embedded default: four small scenes that run end to end in a few minutes on 2 CPU cores
# (`snakemake --cores 2`, or `make run`). Every key is described in workflow/schemas/config.schema.yaml
# and docs/workflow.md; keys left out take the schema's default.
results: results/default

engine:
  backend: auto        # CUDA where this machine has a GPU, else the CPU backend
  threads: null        # the engine picks: one thread per 2048 particles, at most max_threads
  max_threads: 1        # the default scenes are small: one core per CuLSM job

lammps:
  ranks: 1
  method: shiftcut+break
  neighbor: paper4

# Pictures the workflow draws itself, so nothing is downloaded.
images:
  bone_ct:             # a CT-like slice of a hollow bird bone (cf. the paper's Fig. 1)
    kind: ct-bone
    width: 600
    height: 400
    seed: 3
    levels: [40, 215, 135]   # void, dense bone, foam
    blur: 1.5
    noise: 14.0
    params: {shell_thickness: 36, foam_depth: 60, foam_cells: 50, foam_porosity: 0.55, n_struts: 4, strut_width: 16}
  uniform:             # a homogeneous specimen: one label everywhere
    kind: uniform
    width: 800
    height: 200
    levels: [1]
    blur: 0
    noise: 0

scenes:
  # Paper Fig. 3: m = 1, k = 1e-4, r0 = 10, one particle held at 0, the other released at rest
  # at 15, dt = 1 for 1000 s, output every 10 s; compared with x(t) = r0 + 5 cos(t / 100).
  oscillator:
    kind: oscillator
    description: Two-particle harmonic oscillator against the analytic solution (paper Fig. 3).
    oscillator: {mass: 1.0, k: 1.0e-4, r0: 10.0, x0: 15.0, dt: 1.0, duration: 1000.0, every: 10}
    checks: {oscillator_error: 1.0e-3}

  # A small Poisson composite (paper Figs. 4-6) with the paper's three spring types, notched
  # at the bottom, pulled along x; its LAMMPS twin runs the same scene. The strain rate keeps the
  # grips' start-up wave (grip speed / sound speed) well below the stiff springs' 1% breaking
  # strain; at this size the reaction stress is still dynamic: its modulus fit is poor (R^2 ~0.5)
  # and is reported as not determined (analysis.min_fit_r2, default 0.9).
  composite:
    description: Soft inclusions in a stiff matrix, mode-I notch, CuLSM beside LAMMPS.
    generator:
      name: poisson-composite
      params: {lx: 600, ly: 300, radius: 30, area_fraction: 0.3, seed: 1}
    lattice: {kind: triangular, spacing: 10}
    notches:
      - {kind: edge, edge: bottom, depth: 60, width: 20}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 10.1}     # stiff-stiff
      - {phases: [2, 2], K: 1.0e-5, R0: 10, RC: 11}       # soft-soft
      - {phases: [1, 2], K: 6.25e-5, R0: 10, RC: 10.4}    # stiff-soft
    model: {masses: [1, 1], clamp_mass: 1}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.08}
    dt: 1.0
    thermo_every: 100
    outputs:
      fields: {strains: [0.02]}
      crack_strain: 0.075
      lammps_twin: true
    checks: {energy_rel_diff: 1.0e-6}

  # Image-derived: the drawn bone slice, denoised and segmented (multi-Otsu, brightest level =
  # dense bone = phase 1, darkest = void), pulled until the load falls below 20% of its peak.
  bone:
    description: CT-like bone slice drawn by the workflow, segmented, pulled to failure.
    image: {generated: bone_ct, pixel_size: 1.0}
    preprocess: {denoise: median, denoise_size: 5}
    segment: {method: multiotsu, n_phases: 3, order: bright-first, void_phases: [3], min_island_area: 30}
    lattice: {kind: triangular, spacing: 10}
    model: {drop_floating: true}
    loading: {axis: x, strain_rate: 2.0e-6, final_strain: 0.08, halt_failure: 0.2}
    thermo_every: 100
    outputs:
      crack_strain: 0.075

  # A homogeneous triangular lattice pulled slowly (with light damping) with free transverse
  # grips: uniaxial stress, so E must equal 2 K / sqrt(3).
  elastic:
    description: Homogeneous lattice; Young's modulus against 2K/sqrt(3).
    image: {generated: uniform}
    segment: {method: labels, n_phases: 1}
    lattice: {kind: triangular, spacing: 10}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 11}
    loading: {axis: x, strain_rate: 2.0e-7, final_strain: 0.003, transverse: free}
    damping: 2.0e-3
    thermo_every: 150
    analysis: {fit_window: [0.001, 0.003]}
    checks: {modulus_ratio_tolerance: 0.02}

bench:
  scenes: [bone, composite, elastic]
  culsm_backends: [cpu, cuda]
  culsm_threads: 1
  lammps_ranks: [1, 2]
  steps: 2000

report:
  title: ImageMech default scenes
