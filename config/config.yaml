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
    width: 600
    height: 150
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
  # at the bottom, pulled along x; its LAMMPS twin runs the same scene. Quasi-static: every
  # load increment is an equilibrium, so the curve is the material's response and no grip wave
  # hides the modulus (pulled dynamically, this small specimen is wave-dominated: docs/workflow.md).
  # strain_step 5e-4 puts 8 rows on the elastic branch (0 to 0.0035; the first springs break at
  # grip strain 0.004) and reaches failure in 43 increments, at the default ftol (0.01 pi K_mean
  # a^2 strain_step / L0 = 1.8e-9; about 300k FIRE iterations, 40 s on one core). Failure at 20%
  # of the peak: behind the crack, soft inclusions bridge it and carry 10-20% of the peak to grip
  # strain ~0.07, a tail that would triple the run and is not the crack's. The twin runs the same
  # protocol (the same predictor, FIRE settings and policy): energies agree to 2e-14 before the
  # first break and the same 100 springs break.
  composite:
    description: Soft inclusions in a stiff matrix, mode-I notch, quasi-static, CuLSM beside LAMMPS.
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
    loading: {mode: quasistatic, axis: x, strain_rate: 2.0e-6, strain_step: 5.0e-4, final_strain: 0.08,
              transverse: free, halt_failure: 0.15}
    dt: 1.0              # the benchmark's time loop (Fig. 7); quasi-static increments do not use it
    analysis: {failure_fraction: 0.2, poisson_strain: 0.0025}
    outputs:
      fields: {strains: [0.005]}   # dumps every 5 increments: 0.0025 (Poisson) and 0.005 share the grid
      lammps_twin: true
    checks: {energy_rel_diff: 1.0e-8}

  # Image-derived: the drawn bone slice, denoised and segmented (multi-Otsu, brightest level =
  # dense bone = phase 1, darkest = void), pulled quasi-statically. The hollow section breaks
  # wall by wall: the first at grip strain 0.0075 drops the load to ~50%, the second at 0.0135 to
  # ~28%, after which the far walls carry ~30% to grip strain ~0.05 while the relaxations of the
  # loose fragments cost most of the run. So failure is read at 30% of the peak and the run ends
  # at 0.016 (or at 25%), at the default ftol (32 increments, about 50k FIRE iterations, 5 s).
  # Its Poisson's ratio is the section's (~3.6: the
  # hollow ellipse flattens as it is pulled from its tips), not the bone's.
  bone:
    description: CT-like bone slice drawn by the workflow, segmented, pulled quasi-statically past its second wall's fracture.
    image: {generated: bone_ct, pixel_size: 1.0}
    preprocess: {denoise: median, denoise_size: 5}
    segment: {method: multiotsu, n_phases: 3, order: bright-first, void_phases: [3], min_island_area: 30}
    lattice: {kind: triangular, spacing: 10}
    model: {drop_floating: true}
    loading: {mode: quasistatic, axis: x, strain_rate: 2.0e-6, strain_step: 5.0e-4, final_strain: 0.016,
              transverse: free, halt_failure: 0.25}
    analysis: {failure_fraction: 0.3, poisson_strain: 0.0025}

  # A homogeneous triangular lattice (600 x 150, 1,080 particles) pulled quasi-statically with free
  # transverse grips to failure: uniaxial stress, so E must equal 2 K / sqrt(3) (the static solution
  # of this specimen is 0.9968 of it: the rigid grips' end effect, ~1.8 length units on a gauge of
  # 565; measured 0.9977) and Poisson's ratio 1/3 (the middle half's static value is 0.3339, the
  # same end effect). Its springs break at 10% strain, so strain_step 1e-3 (86 increments before
  # the first break; the engine extrapolates the last increment, so each costs ~30 FIRE iterations
  # until then) with the default ftol (5.6e-9). The fracture, one avalanche from a grip's corner
  # through the section, costs most of its ~90k FIRE iterations (4 s); Poisson's ratio at 0.01
  # keeps to 9 dumps.
  elastic:
    description: Homogeneous lattice, quasi-static to failure; Young's modulus against 2K/sqrt(3), Poisson's ratio 1/3.
    image: {generated: uniform}
    segment: {method: labels, n_phases: 1}
    lattice: {kind: triangular, spacing: 10}
    springs:
      - {phases: [1, 1], K: 1.0e-3, R0: 10, RC: 11}
    loading: {mode: quasistatic, axis: x, strain_rate: 2.0e-7, strain_step: 1.0e-3, final_strain: 0.12,
              transverse: free, halt_failure: 0.05}
    analysis: {poisson_strain: 0.01}
    checks: {modulus_ratio_tolerance: 0.005}

bench:
  scenes: [bone, composite, elastic]
  culsm_backends: [cpu, cuda]
  culsm_threads: 1
  lammps_ranks: [1, 2]
  steps: 2000

report:
  title: ImageMech default scenes
