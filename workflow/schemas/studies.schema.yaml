$schema: "https://json-schema.org/draft/2020-12/schema"
title: ImageMech studies (issue 7)
description: >
  The studies section of a workflow configuration (config/studies.yaml): run time against error,
  stability threshold, long NVE runs, hard cases and the measured Fig. 7. The main schema checks the
  section to be a mapping; workflow/rules/studies.smk validates it against this file (filling in
  the defaults) before any job runs. docs/studies.md describes every study and its tolerances.
type: object
additionalProperties: false
default: {}
properties:
  run:
    type: array
    items: {type: string, enum: [accuracy, stability, drift, hardcases, fig7, griffith, rate]}
    uniqueItems: true
    description: The studies to run (target `studies`); empty runs none.
    default: []
  accuracy:
    type: object
    description: Sweep of dt, precision, backend, threads and output cadence against a converged reference run.
    additionalProperties: false
    default: {}
    properties:
      scenes:
        type: array
        items: {type: string}
        description: Lattice scenes of the scenes section (a homogeneous lattice, a composite, an image-derived scene).
        default: []
      thermo_time:
        type: number
        exclusiveMinimum: 0
        description: Time between thermo rows, shared by all runs; every dt is thermo_time / n for an integer n.
        default: 100.0
      dt_fractions:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 3
        description: Time steps as fractions of the engine's stability estimate (rounded to thermo_time / n).
        default: [1.8, 1.4, 1.1, 0.9, 0.7, 0.35, 0.17, 0.085, 0.043]
      refinement:
        type: integer
        minimum: 2
        description: The reference runs at the smallest swept dt divided by this (its error is refinement^-2 of that run's).
        default: 8
      position_fraction:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        description: Positions are compared at this fraction of the reference's first-break time.
        default: 0.5
      precisions:
        type: array
        items: {type: string, enum: [float64, mixed]}
        description: Precisions to sweep; one this build does not run is recorded as unsupported.
        default: [float64, mixed]
      backends:
        type: array
        items: {type: string, enum: [cpu, cuda]}
        description: Backends to sweep; cuda without a CUDA device is recorded as "no GPU here".
        default: [cpu, cuda]
      threads:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 1
        description: CPU thread counts to sweep (the job reserves the largest).
        default: [1, 2]
      cadences:
        type: object
        description: "Output cadences by name: dumps (id type x y vx vy) every this many time units (a multiple of thermo_time), null for none."
        minProperties: 1
        additionalProperties:
          type: [number, "null"]
          exclusiveMinimum: 0
        default: {none: null, paper: 1000}
      repeats:
        type: integer
        minimum: 1
        description: Timed repeats per configuration (interleaved; the median is reported).
        default: 3
      records:
        type: [string, "null"]
        description: >
          CSV of CUDA rows recorded on a GPU machine (bench/accuracy_on_device.py collect;
          imagemech.studies.accuracy_records), relative to the repository; they stand in for this
          machine's "no GPU here" rows. Null for none.
        default: bench/results/accuracy_gpu.csv
      asymptotic_limit:
        type: number
        exclusiveMinimum: 0
        description: Order-of-accuracy fits use dt up to this fraction of 2/omega_max.
        default: 0.5
      targets:
        type: object
        description: Error targets of the recommended dt (relative errors; crack_distance in spacings).
        additionalProperties: false
        default: {}
        properties:
          position: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
          energy: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
          peak_stress: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
          modulus: {type: number, exclusiveMinimum: 0}
          jaccard: {type: number, exclusiveMinimum: 0}
          first_break: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
          crack_distance: {type: number, exclusiveMinimum: 0}
  stability:
    type: object
    description: Measured blow-up dt against 2/omega_max (eigsh) and the engine's estimate, on small clamped lattices.
    additionalProperties: false
    default: {}
    properties:
      scenes:
        type: object
        description: "Small lattices by name: {nx, ny, stiffness: {'1-1': K, '1-2': K, '2-2': K}, masses: {phase: m}, inclusion_radius, velocity, seed}."
        default: {}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            nx: {type: integer, minimum: 4, default: 24}
            ny: {type: integer, minimum: 4, default: 14}
            stiffness:
              type: object
              propertyNames: {pattern: "^[12]-[12]$"}
              additionalProperties: {type: number, exclusiveMinimum: 0}
              default: {"1-1": 1.0}
            masses:
              type: object
              propertyNames: {pattern: "^[12]$"}
              additionalProperties: {type: number, exclusiveMinimum: 0}
              default: {}
            inclusion_radius: {type: number, minimum: 0, default: 0.0}
            velocity: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
            seed: {type: integer, minimum: 0, default: 1}
            description: {type: string, default: ""}
      steps:
        type: integer
        minimum: 100
        description: Steps of one trial run.
        default: 4000
      growth:
        type: number
        exclusiveMinimum: 1
        description: A trial is unstable when its total energy exceeds growth x the initial one (or the engine stops).
        default: 10000.0
      rtol:
        type: number
        exclusiveMinimum: 0
        description: Bisection stops when the bracket's relative width is below this.
        default: 1.0e-4
      tolerance:
        type: number
        exclusiveMinimum: 0
        description: The claim checked - |measured / (2/omega_max) - 1| <= tolerance.
        default: 0.1
  drift:
    type: object
    description: Long NVE runs of a clamped lattice with random velocities; relative energy error against time.
    additionalProperties: false
    default: {}
    properties:
      nx: {type: integer, minimum: 4, default: 24}
      ny: {type: integer, minimum: 4, default: 14}
      velocity: {type: number, exclusiveMinimum: 0, description: rms initial velocity (strains ~ velocity)., default: 1.0e-3}
      dt_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: dt as a fraction of 2/omega_max (the paper's dt = 1 is 0.04 of it)., default: 0.04}
      steps: {type: integer, minimum: 1000, default: 1000000}
      every: {type: integer, minimum: 1, default: 1000}
      precisions:
        type: array
        items: {type: string, enum: [float64, mixed]}
        default: [float64, mixed]
  hardcases:
    type: object
    description: Cases the engine must run correctly (against LAMMPS) or stop with its instability message.
    additionalProperties: false
    default: {}
    properties:
      cases:
        type: array
        items:
          type: string
          enum: [contrast_1e4, contrast_1e4_soft_dt, light_1e4, light_1e4_heavy_dt, mass_breaking, through_crack,
                 through_crack_dt_1.2, flying_fragment]
        default: [contrast_1e4, contrast_1e4_soft_dt, light_1e4, light_1e4_heavy_dt, mass_breaking, through_crack,
                  through_crack_dt_1.2, flying_fragment]
      lammps_ranks: {type: integer, minimum: 1, default: 1}
      neighbor: {type: string, enum: [paper4, paper100], default: paper4}
  fig7:
    type: object
    description: Wall time against particle number (paper Fig. 7).
    additionalProperties: false
    default: {}
    properties:
      scenes:
        type: array
        items: {type: string}
        description: Lattice scenes to time (the paper's seven composites).
        default: []
      variants:
        type: array
        items:
          type: string
          pattern: "^(culsm-cpu-t[0-9]+|culsm-cuda|lammps-r[0-9]+-(paper4|paper100))$"
        default: [culsm-cpu-t1, culsm-cpu-t2, culsm-cuda, lammps-r1-paper4, lammps-r2-paper4, lammps-r1-paper100,
                  lammps-r2-paper100]
      steps: {type: integer, minimum: 1, description: Steps of a timing run (the paper ran 100000)., default: 1000}
      repeats: {type: integer, minimum: 1, default: 3}
      records:
        type: [string, "null"]
        description: CSV of GPU-machine records (imagemech.studies.fig7.RECORD_COLUMNS), relative to the repository; null for none.
        default: bench/results/fig7_gpu.csv
  griffith:
    type: object
    description: >
      Centre-cracked plates of a homogeneous triangular lattice loaded quasi-statically to failure
      (imagemech.studies.griffith); the failure stress against the crack length, K_IC against sqrt(E G).
    additionalProperties: false
    default: {}
    properties:
      nx: {type: integer, minimum: 8, description: "Particles per row; W = (nx - 1/2) a.", default: 80}
      aspect: {type: number, minimum: 0.5, description: H / W (the rows follow; an even number)., default: 1.5}
      a: {type: number, exclusiveMinimum: 0, description: Lattice spacing (= R0)., default: 1.0}
      k: {type: number, exclusiveMinimum: 0, description: Spring constant K., default: 1.0}
      eps_c: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5, description: "Breaking strain: RC = a (1 + eps_c).", default: 0.01}
      cracks:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 0.7}
        minItems: 2
        uniqueItems: true
        description: Crack lengths 2c / W (each rounded to an odd number of cut springs, 2c = n a / 2).
        default: [0.1, 0.2, 0.3, 0.4]
      policies:
        type: array
        items: {type: string, enum: [one, all]}
        minItems: 1
        uniqueItems: true
        description: Breaking policies (min_modify break); every crack runs with each, the first is the one fitted.
        default: [one, all]
      ftol_fraction: {type: number, exclusiveMinimum: 0, description: FTOL as a fraction of the breaking force K (RC - R0)., default: 1.0e-5}
      maxiter: {type: integer, minimum: 100, description: FIRE iterations per relaxation at most., default: 200000}
      increments_to_failure: {type: integer, minimum: 10, description: Load increments up to the linear first-break prediction (the peak's resolution)., default: 200}
      overshoot: {type: number, minimum: 1.05, description: Increments run up to this x the prediction (halt failure ends them sooner)., default: 1.5}
      halt: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: halt failure FRACTION., default: 0.5}
      modulus_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: The uncracked plate is loaded to this x its first-break load., default: 0.2}
      modulus_increments: {type: integer, minimum: 1, default: 5}
      correction:
        type: string
        enum: [tada, feddersen, none]
        description: Finite-width correction F(2c/W) of the fit and the claims (all three are tabled).
        default: tada
      size_series:
        type: array
        items: {type: integer, minimum: 8}
        description: Widths nx of the self-similar plates solved linearly (the toughness at large c / a); empty for none.
        default: [20, 40, 80, 160, 320]
      size_crack: {type: number, exclusiveMinimum: 0, maximum: 0.7, description: 2c / W of the size series., default: 0.2}
      tolerance: {type: number, exclusiveMinimum: 0, description: "The claim checked: |K_IC / sqrt(E G) - 1| <= tolerance.", default: 0.1}
      slope_tolerance: {type: number, exclusiveMinimum: 0, description: "The claim checked: |slope / (-1/2) - 1| <= slope_tolerance.", default: 0.1}
  rate:
    type: object
    description: >
      Dynamic loading (run, constant-velocity grips, light damping) of a notched composite at falling
      strain rates against its quasi-static curve (imagemech.studies.rate).
    additionalProperties: false
    default: {}
    properties:
      nx: {type: integer, minimum: 8, description: Particles per row., default: 40}
      aspect: {type: number, minimum: 0.5, description: H / W., default: 1.0}
      a: {type: number, exclusiveMinimum: 0, default: 1.0}
      notch: {type: number, exclusiveMinimum: 0, maximum: 0.7, description: Edge crack depth / W (from the left edge, middle row line)., default: 0.25}
      inclusion_radius: {type: number, exclusiveMinimum: 0, description: Radius of the soft discs (phase 2) in a., default: 3.0}
      inclusion_fraction: {type: number, minimum: 0, maximum: 0.5, description: Area fraction of the discs., default: 0.2}
      seed: {type: integer, minimum: 0, default: 1}
      springs:
        type: object
        description: "Per phase pair ('1-1', '1-2', '2-2'): {k, eps_c}; R0 = a, RC = a (1 + eps_c)."
        propertyNames: {pattern: "^[12]-[12]$"}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [k, eps_c]
          properties:
            k: {type: number, exclusiveMinimum: 0}
            eps_c: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5}
        default: {"1-1": {k: 1.0, eps_c: 0.01}, "1-2": {k: 0.3, eps_c: 0.02}, "2-2": {k: 0.1, eps_c: 0.05}}
      damping: {type: number, minimum: 0, description: damp GAMMA of the dynamic runs., default: 0.01}
      dt_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: dt as a fraction of the engine's stability estimate., default: 0.1}
      rates:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 2
        uniqueItems: true
        description: Strain rates of the dynamic runs (per time unit).
        default: [1.0e-4, 1.0e-5, 1.0e-6]
      final_strain: {type: number, exclusiveMinimum: 0, description: Every run stops here at the latest (halt failure sooner)., default: 0.012}
      halt: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: halt failure FRACTION., default: 0.2}
      thermo_rows: {type: integer, minimum: 10, description: Thermo rows of a dynamic run up to final_strain., default: 2000}
      increments: {type: integer, minimum: 10, description: Quasi-static load increments up to final_strain., default: 2400}
      ftol_fraction: {type: number, exclusiveMinimum: 0, description: FTOL as a fraction of the smallest breaking force., default: 1.0e-5}
      maxiter: {type: integer, minimum: 100, default: 200000}
      fit_window:
        type: array
        items: {type: number, minimum: 0}
        minItems: 2
        maxItems: 2
        description: The modulus is fitted over this range x the quasi-static peak strain.
        default: [0.1, 0.5]
      tolerance: {type: number, exclusiveMinimum: 0, description: "The claim checked: modulus and peak at the slowest rate within this of the quasi-static ones.", default: 0.01}
