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
    items: {type: string, enum: [accuracy, stability, drift, hardcases, fig7]}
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
