$schema: "https://json-schema.org/draft/2020-12/schema"
title: ImageMech workflow configuration
description: >
  The configuration of the ImageMech Snakemake workflow (config/config.yaml, config/paper.yaml,
  config/sweep.yaml). It is validated with snakemake.utils.validate before any job is planned:
  an unknown key or a value of the wrong type or range stops the run at once, and the message
  names the key. Defaults below are filled in for every key that is left out. docs/workflow.md is
  the reference with examples.
type: object
additionalProperties: false
properties:
  results:
    type: string
    description: Folder that receives every result of this configuration (relative to the working directory).
    default: results/default
  logs:
    type: string
    description: Folder of the per-job log files.
    default: logs
  benchmarks:
    type: string
    description: Folder of Snakemake's per-job benchmark tables (wall time, memory).
    default: benchmarks
  engine:
    type: object
    description: How the CuLSM engine is built and run.
    additionalProperties: false
    default: {}
    properties:
      binary:
        type: [string, "null"]
        description: >
          Use this prebuilt culsm executable instead of building one (the build rule is then left
          out). Null: build the engine with CMake into build_dir.
        default: null
      build_dir:
        type: string
        description: CMake build folder; a relative path is relative to the repository (the Snakefile's folder), as for `make engine`.
        default: build
      cuda:
        type: string
        enum: ["AUTO", "ON", "OFF"]
        description: CMake option CULSM_CUDA. AUTO builds the CUDA backend when nvcc is found.
        default: AUTO
      build_threads:
        type: integer
        minimum: 1
        description: Parallel compile jobs of the build rule.
        default: 2
      backend:
        type: string
        enum: [auto, cpu, cuda]
        description: >
          Default backend of every CuLSM run (a scene may override it). auto: the CUDA backend
          when this machine has a GPU (nvidia-smi lists one), and such jobs request a GPU
          (resource gpu=1); otherwise the CPU backend.
        default: auto
      gpu:
        type: string
        enum: [auto, present, absent]
        description: >
          Whether the machines that run the jobs have a GPU. auto detects it on the machine that
          plans the run (nvidia-smi); a cluster profile whose login node has none sets present.
        default: auto
      threads:
        type: [integer, "null"]
        minimum: 1
        description: >
          OpenMP threads of a CPU-backend run. Null lets the engine choose (one thread per 2048
          particles, at most max_threads): small scenes then run on one thread, which also keeps
          them fast on shared cores. Results do not depend on it.
        default: null
      max_threads:
        type: integer
        minimum: 1
        description: Cores a CuLSM job reserves (its Snakemake threads, capped by --cores) and the most threads it may use.
        default: 2
  lammps:
    type: object
    description: The matched LAMMPS twin runs (imagemech.lammps).
    additionalProperties: false
    default: {}
    properties:
      ranks:
        type: integer
        minimum: 1
        description: MPI ranks of a twin run (1 runs in-process).
        default: 1
      method:
        type: string
        enum: ["shiftcut+break", "harmonic+break", "bpm"]
        description: How breakable springs are expressed in LAMMPS (docs/lammps-matching.md).
        default: "shiftcut+break"
      neighbor:
        type: string
        enum: [paper4, paper100]
        description: "Neighbour and communication settings of the paper's Fig. 7: paper4 (r_comm = 4 r0, no rebuilds) or paper100 (100 r0, rebuild every 10 steps)."
        default: paper4
  images:
    type: object
    description: >
      Images the workflow draws itself (no download), by name; a scene uses one with
      image.generated NAME. Each is written to RESULTS/images/NAME.png.
    default: {}
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"
    additionalProperties:
      $ref: "#/$defs/image"
  scenes:
    type: object
    description: The scenes to run, by name (the name becomes a folder and a Snakemake wildcard).
    default: {}
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.+-]*$"
    additionalProperties:
      $ref: "#/$defs/scene"
  sweep:
    description: >
      A parameter grid: every combination of the axes' values applied to the base scene becomes a
      scene NAME_AXIS1VALUE_AXIS2VALUE..., run like any other, then aggregated into one table and
      plots (RESULTS/sweep/). Null: no sweep.
    default: null
    $ref: "#/$defs/sweep"
  bench:
    type: object
    description: Wall-time benchmark (paper Fig. 7) of scenes on CuLSM and LAMMPS.
    additionalProperties: false
    default: {}
    properties:
      scenes:
        type: array
        items: {type: string}
        description: Lattice scenes to time; empty runs no benchmark.
        default: []
      culsm_backends:
        type: array
        items: {type: string, enum: [cpu, cuda]}
        description: CuLSM backends to time; cuda is dropped on a machine without a GPU.
        default: [cpu, cuda]
      culsm_threads:
        type: integer
        minimum: 1
        description: CPU threads of the CuLSM timing runs (the paper's "1 CPU" is 1).
        default: 1
      lammps_ranks:
        type: array
        items: {type: integer, minimum: 1}
        description: LAMMPS MPI rank counts to time.
        default: [1, 2]
      steps:
        type: [integer, "null"]
        minimum: 1
        description: Steps of a timing run (null = the scene's own number of steps).
        default: null
  studies:
    type: object
    description: >
      The measured studies of issue 7 (run time against error, stability, hard cases, Fig. 7;
      config/studies.yaml, docs/studies.md), run by the target `studies`. Its keys are checked
      and its defaults filled against studies.schema.yaml by workflow/rules/studies.smk (also
      before any job runs; a $ref would not fill defaults, and Snakemake does not resolve one
      from a workflow's source cache).
    default: {}
  report:
    type: object
    description: The self-contained HTML report (RESULTS/report/report.html).
    additionalProperties: false
    default: {}
    properties:
      title:
        type: string
        description: Title of the report.
        default: ImageMech report
  resources:
    type: object
    description: >
      Per-rule resources, by rule name (build_engine, image, segment, lattice, scene, culsm, lammps,
      fields, compare, properties, oscillator, bench, bench_table, sweep_table, provenance, report),
      and "default" for the rest. A cluster profile may override them with set-resources.
    default: {}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        mem_mb: {type: integer, minimum: 1, description: Memory in MB.}
        runtime: {type: integer, minimum: 1, description: Wall-time limit in minutes.}

$defs:
  image:
    type: object
    description: A synthetic picture drawn by imagemech.pipeline.images.
    additionalProperties: false
    required: [kind]
    properties:
      kind:
        type: string
        enum: [ct-bone, blobs, uniform]
        description: >
          ct-bone: a CT-like slice of a hollow bird bone (img2particle's bone generator rendered
          in gray levels, blurred, with noise; cf. the paper's Fig. 1); blobs: a two-phase
          micrograph (smoothed random field cut at area_fraction); uniform: one gray level.
        default: ct-bone
      width: {type: integer, minimum: 8, description: Width in pixels., default: 600}
      height: {type: integer, minimum: 8, description: Height in pixels., default: 400}
      seed: {type: integer, minimum: 0, description: Seed of the random parts., default: 0}
      levels:
        type: array
        items: {type: integer, minimum: 0, maximum: 255}
        description: Gray level per label (ct-bone - void, dense bone, foam; blobs - matrix, inclusions; uniform - the level).
        default: [40, 210, 130]
      blur: {type: number, minimum: 0, description: Gaussian blur sigma in pixels (the scanner's point spread)., default: 1.5}
      noise: {type: number, minimum: 0, description: Gaussian noise sigma in gray levels., default: 12.0}
      area_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: blobs - fraction of the second phase., default: 0.35}
      correlation: {type: number, exclusiveMinimum: 0, description: blobs - correlation length of the random field in pixels., default: 12.0}
      params:
        type: object
        description: ct-bone - parameters of img2particle's bone generator (lx, ly, shell_thickness, foam_depth, ...; lx, ly default to width, height).
        default: {}

  spring:
    type: object
    description: Spring law of one phase pair (the engine's `bond T leb K R0 RC`).
    additionalProperties: false
    required: [phases, K]
    properties:
      phases:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        maxItems: 2
        description: The two phases (1-based, unordered) the spring joins.
      K: {type: number, exclusiveMinimum: 0, description: Spring constant.}
      R0: {type: [number, "null"], exclusiveMinimum: 0, description: Rest length (null = the lattice distance)., default: null}
      RC: {type: [number, "null"], exclusiveMinimum: 0, description: Breaking length (give RC or epsc)., default: null}
      epsc: {type: [number, "null"], exclusiveMinimum: 0, description: Critical strain, RC = R0 (1 + epsc)., default: null}
      shell: {type: integer, minimum: 1, description: Neighbour shell., default: 1}
      style:
        type: string
        enum: [leb, cut]
        description: leb breaks irreversibly beyond RC; cut carries no force beyond RC and re-engages.
        default: leb

  scene:
    type: object
    description: One simulation - geometry, material, loading, outputs.
    additionalProperties: false
    properties:
      kind:
        type: string
        enum: [lattice, oscillator]
        description: lattice - an image or generated microstructure turned into a lattice and pulled; oscillator - the two-particle check of the paper's Fig. 3.
        default: lattice
      description: {type: string, description: Free text shown in the report., default: ""}
      generator:
        type: object
        description: A generated microstructure (give generator or image).
        additionalProperties: false
        required: [name]
        properties:
          name: {type: string, enum: [poisson-composite, foam, bone], description: img2particle generator.}
          params: {type: object, description: Generator parameters (img2particle docs; e.g. lx, ly, radius, area_fraction, seed)., default: {}}
      image:
        type: object
        description: A picture to segment (give generator or image).
        additionalProperties: false
        properties:
          generated: {type: [string, "null"], description: Name of an image of the images section., default: null}
          path: {type: [string, "null"], description: Path of an image file (PNG, TIFF, ...)., default: null}
          pixel_size: {type: number, exclusiveMinimum: 0, description: Model units per pixel., default: 1.0}
          size:
            type: [array, "null"]
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            description: Model size [lx, ly] instead of pixels x pixel_size.
            default: null
      preprocess:
        type: object
        description: Image preprocessing (img2particle PreprocessParams - crop, resize, denoise, denoise_size, normalize, clahe_clip, clahe_tiles, invert).
        additionalProperties: false
        default: {}
        properties:
          crop: {type: [array, "null"], items: {type: integer}, minItems: 4, maxItems: 4, description: "x, y, width, height in pixels", default: null}
          resize: {type: [array, "null"], items: {type: integer}, minItems: 2, maxItems: 2, description: "width, height after cropping", default: null}
          denoise: {type: string, enum: [none, gaussian, median], description: Denoising filter., default: none}
          denoise_size: {type: integer, minimum: 3, description: Odd kernel size., default: 3}
          normalize: {type: string, enum: [none, minmax, equalize, clahe], description: Contrast normalisation., default: none}
          clahe_clip: {type: number, exclusiveMinimum: 0, description: CLAHE clip limit., default: 2.0}
          clahe_tiles: {type: integer, minimum: 1, description: CLAHE tiles per side., default: 8}
          invert: {type: boolean, description: Invert gray levels., default: false}
      segment:
        type: object
        description: Segmentation of gray levels into phases (img2particle SegmentParams).
        additionalProperties: false
        default: {}
        properties:
          n_phases: {type: integer, minimum: 1, description: Number of segmented phases., default: 2}
          method: {type: string, enum: [otsu, multiotsu, kmeans, bins, labels], description: Segmentation method., default: otsu}
          min_island_area: {type: integer, minimum: 0, description: Merge islands smaller than this many pixels., default: 0}
          connectivity: {type: integer, enum: [4, 8], description: Island connectivity., default: 8}
          void_phases: {type: array, items: {type: integer, minimum: 1}, description: Segmented phases that become void., default: []}
          seed: {type: integer, minimum: 0, description: k-means seed., default: 0}
          histogram_bins: {type: integer, minimum: 2, description: Multi-Otsu bins for 16-bit images., default: 1024}
          order: {type: string, enum: [dark-first, bright-first], description: Phase 1 is the darkest or the brightest level., default: dark-first}
      lattice:
        type: object
        description: The particle lattice.
        additionalProperties: false
        default: {}
        properties:
          kind: {type: string, enum: [triangular, square], description: Lattice type., default: triangular}
          spacing: {type: number, exclusiveMinimum: 0, description: Particle spacing (the spring length r0)., default: 10.0}
          shells: {type: integer, minimum: 1, description: Neighbour shells with springs., default: 1}
      clamps:
        type: object
        description: Clamp margins at both ends of the loading axis (their particles are moved rigidly).
        additionalProperties: false
        default: {}
        properties:
          width: {type: number, exclusiveMinimum: 0, description: Margin width in lattice spacings., default: 2.0}
      notches:
        type: array
        description: "Notches and cracks (img2particle - {kind: edge, edge: bottom, depth, width[, position]}, {kind: crack, length[, width, angle, centre]}, {kind: mask, path})."
        default: []
        items:
          type: object
          required: [kind]
          properties:
            kind: {type: string, enum: [edge, crack, mask], description: Notch shape.}
      springs:
        type: array
        description: Spring law per phase pair; empty = the paper's Table 1 for phases 1 (stiff) and 2 (soft).
        default: []
        items:
          $ref: "#/$defs/spring"
      units:
        type: [object, "null"]
        description: >
          Physical units (docs/workflow.md "Physical units", docs/validation.md) - the springs of
          each listed phase are calibrated from its Young's modulus and its fracture energy or
          tensile strength (triangular nearest-neighbour lattice), and the properties are
          reported in MPa, MJ/m^3 and J/m^2. Null - model units throughout.
        default: null
        additionalProperties: false
        required: [length_um, thickness_um, phases]
        properties:
          length_um: {type: number, exclusiveMinimum: 0, description: "Micrometres per model length unit (an image scene - the pixel size in micrometres over image.pixel_size)."}
          thickness_um: {type: number, exclusiveMinimum: 0, description: Out-of-plane thickness of the specimen in micrometres (a 2D stress over it is the 3D stress).}
          phases:
            type: object
            description: "By phase number of the model (1, 2, ...; void phases removed and the rest renumbered) - {youngs_modulus_GPa, and fracture_energy_J_m2 or tensile_strength_MPa[, poissons_ratio]}."
            minProperties: 1
            additionalProperties:
              type: object
              additionalProperties: false
              required: [youngs_modulus_GPa]
              properties:
                youngs_modulus_GPa: {type: number, exclusiveMinimum: 0, description: Young's modulus in GPa.}
                fracture_energy_J_m2: {type: number, exclusiveMinimum: 0, description: "Fracture energy in J/m^2 (give it or tensile_strength_MPa) - the springs' energy a straight crack normal to the loading axis cuts."}
                tensile_strength_MPa: {type: number, exclusiveMinimum: 0, description: "Tensile strength in MPa (give it or fracture_energy_J_m2) - the breaking strain is sigma_t / E (axis x; 2 sigma_t / (3 E) for axis y)."}
                poissons_ratio: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, description: "Not honoured - a central-force triangular lattice has 1/3; a different value is noted in the report."}
      model:
        type: object
        description: Particle masses and model options.
        additionalProperties: false
        default: {}
        properties:
          masses: {type: array, items: {type: number, exclusiveMinimum: 0}, description: Mass per phase (empty = 1)., default: []}
          clamp_mass: {type: number, exclusiveMinimum: 0, description: Mass of clamp particles., default: 1.0}
          thickness: {type: number, exclusiveMinimum: 0, description: z thickness of the 2D slab., default: 1.0}
          drop_floating: {type: boolean, description: Remove clusters no clamp holds., default: false}
      loading:
        type: object
        description: >
          Displacement-controlled tension - the two clamps move apart along axis, either in time
          (mode dynamic - velocity Verlet steps of dt) or by load increments each relaxed to
          equilibrium (mode quasistatic - FIRE energy minimisation, docs/validation.md "Quasi-static protocol").
        additionalProperties: false
        default: {}
        properties:
          axis: {type: string, enum: [x, y], description: Loading axis., default: x}
          mode:
            type: string
            enum: [dynamic, quasistatic]
            description: >
              dynamic - the grips move at constant velocity and the specimen follows by velocity
              Verlet (waves, rate effects, impact); quasistatic - the grips move by strain_step per
              load increment and every increment is relaxed to mechanical equilibrium (FIRE) with
              its springs beyond RC broken one avalanche at a time (CuLSM `quasistatic`; dt,
              damping and thermo_every are then not used - one thermo row per increment).
            default: dynamic
          strain_rate: {type: number, exclusiveMinimum: 0, description: "Engineering strain per unit time (the clamps move apart at strain_rate x gauge length). quasistatic - only sets the clamp velocities, of which one increment moves strain_step / strain_rate time units' worth.", default: 1.0e-6}
          final_strain: {type: [number, "null"], exclusiveMinimum: 0, description: Run until this grip strain (or give steps)., default: 0.1}
          steps: {type: [integer, "null"], minimum: 1, description: "Number of steps (overrides final_strain); quasistatic - number of load increments.", default: null}
          strain_step:
            type: number
            exclusiveMinimum: 0
            description: >
              quasistatic - grip strain per load increment (the run has ceil(final_strain /
              strain_step) increments; dumps, fields and the crack figure fall on increments).
            default: 5.0e-4
          ftol:
            type: [number, "null"]
            exclusiveMinimum: 0
            description: >
              quasistatic - a relaxation stops once the largest force on a free particle is at most
              this (force units). Null - 0.01 pi K_mean a^2 strain_step / L0 (K_mean the mean spring
              constant of the specimen, a the spacing, L0 the gauge length): the residual force whose
              slowest mode, a half wave over the gauge, could change the first increment's stress by
              1% (docs/validation.md).
            default: null
          maxiter:
            type: integer
            minimum: 1
            description: quasistatic - most FIRE iterations of one relaxation; one that stops there is reported as not converged.
            default: 100000
          break_policy:
            type: string
            enum: [one, all]
            description: >
              quasistatic - at a load with springs beyond RC - one - break the most overstretched
              spring and relax, until none is left (the avalanche in order); all - break all of
              them at once and relax (fewer relaxations, a coarser avalanche).
            default: one
          transverse: {type: string, enum: [fixed, free], description: Clamp motion across the axis - held (fixed) or free., default: fixed}
          halt_failure: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 1, description: Stop once the load fell below this fraction of its peak (null - run all steps)., default: null}
      dt: {type: number, exclusiveMinimum: 0, description: Time step (dynamic loading; not used in quasistatic loading)., default: 1.0}
      damping: {type: number, minimum: 0, description: Viscous damping gamma (F -= gamma v; dynamic loading only)., default: 0.0}
      thermo_every: {type: integer, minimum: 1, description: Steps between thermo rows (energies, clamp forces; quasistatic loading writes one per increment)., default: 100}
      outputs:
        type: object
        description: What to write and compute; nothing that is not asked for is run.
        additionalProperties: false
        default: {}
        properties:
          dumps:
            type: object
            description: Particle dumps. Steps needed by fields and crack_strain are added automatically.
            additionalProperties: false
            default: {}
            properties:
              every: {type: [integer, "null"], minimum: 1, description: Steps (quasistatic - increments) between dumps (null - only what fields, crack_strain and Poisson's ratio need)., default: null}
              columns:
                type: array
                items: {type: string, enum: [id, type, x, y, z, vx, vy, vz, sxx, syy, szz, sxy, sxz, syz]}
                description: Extra columns (id type x y always; sxx syy sxy added when fields are asked for).
                default: []
          fields:
            type: object
            description: Virial stress and Lagrangian strain maps (paper Fig. 6).
            additionalProperties: false
            default: {}
            properties:
              strains: {type: array, items: {type: number, minimum: 0}, description: Grip strains of the maps (empty - no fields)., default: []}
              bins:
                type: [array, "null"]
                items: {type: integer, minimum: 1}
                minItems: 2
                maxItems: 2
                description: Grid [nx, ny] (null - about 3 spacings per bin).
                default: null
              strain_cutoff: {type: number, exclusiveMinimum: 0, description: Neighbour cutoff of the strain in spacings., default: 1.2}
          crack_strain: {type: [number, "null"], minimum: 0, description: Grip strain of the crack-pattern figure (paper Fig. 5 - 0.075; null - none)., default: null}
          lammps_twin: {type: boolean, description: Run the matched LAMMPS twin and compare (paper Figs. 4-6)., default: false}
      analysis:
        type: object
        description: How the stress-strain curve is read.
        additionalProperties: false
        default: {}
        properties:
          fit_window:
            type: [array, "null"]
            items: {type: number, minimum: 0}
            minItems: 2
            maxItems: 2
            description: "Strain window of the modulus fit (null - dynamic: 20% to 80% of the strain at the first broken spring; quasistatic: from 0 to the last increment before the first break)."
            default: null
          failure_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: Failure is the first strain after the peak with stress below this fraction of the peak., default: 0.1}
          min_fit_r2: {type: number, minimum: 0, maximum: 1, description: "The modulus is reported only if its linear fit has a positive slope and at least this R^2; otherwise it is null (not determined) with the reason, and a modulus_ratio_tolerance check fails.", default: 0.9}
          startup_transits: {type: number, minimum: 0, description: "The peak stress (strength, strain at peak, failure, fracture energy) is searched after this many crossings of the gauge length by the fastest longitudinal wave (the grips' start-up reaction before it is their impact, not the material's response); 0 searches the whole curve. Not used in quasistatic loading (no start-up transient).", default: 1}
          poisson_strain:
            type: [number, "null"]
            exclusiveMinimum: 0
            description: >
              quasistatic - grip strain of the dump Poisson's ratio is measured on (transverse over
              axial strain of the particles in the middle half of the gauge; it must lie in the
              elastic branch, before the first break). Null - the first increment.
            default: null
      checks:
        type: object
        description: Acceptance checks shown in the report (and asserted by the tests).
        additionalProperties: false
        default: {}
        properties:
          oscillator_error: {type: [number, "null"], exclusiveMinimum: 0, description: Largest allowed |x - x_analytic| / amplitude., default: null}
          energy_rel_diff: {type: [number, "null"], exclusiveMinimum: 0, description: Largest allowed CuLSM vs LAMMPS relative PE and KE difference before the first break., default: null}
          modulus_ratio_tolerance: {type: [number, "null"], exclusiveMinimum: 0, description: "Largest allowed |E / (2 K11 / sqrt 3) - 1| (homogeneous triangular lattice).", default: null}
      backend:
        type: [string, "null"]
        enum: [auto, cpu, cuda, null]
        description: CuLSM backend of this scene (null - engine.backend).
        default: null
      precision:
        type: string
        enum: [float64, mixed]
        description: Floating-point mode of the engine (mixed needs an engine with --precision).
        default: float64
      oscillator:
        type: object
        description: "kind oscillator - two particles joined by a spring, one fixed at x = 0, the other released at rest at x0 (paper Fig. 3)."
        additionalProperties: false
        default: {}
        properties:
          mass: {type: number, exclusiveMinimum: 0, description: Particle mass., default: 1.0}
          k: {type: number, exclusiveMinimum: 0, description: Spring constant., default: 1.0e-4}
          r0: {type: number, exclusiveMinimum: 0, description: Rest length., default: 10.0}
          x0: {type: number, exclusiveMinimum: 0, description: Initial position of the free particle., default: 15.0}
          dt: {type: number, exclusiveMinimum: 0, description: Time step., default: 1.0}
          duration: {type: number, exclusiveMinimum: 0, description: Simulated time., default: 1000.0}
          every: {type: integer, minimum: 1, description: Output interval in steps., default: 10}

  sweep:
    type: [object, "null"]
    description: A parameter grid over a base scene (null - no sweep).
    additionalProperties: false
    required: [base, grid]
    properties:
      name:
        type: string
        pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"
        description: Prefix of the generated scene names (default grid; no schema default, as snakemake.utils.validate cannot fill defaults inside a section that may be null).
      base:
        $ref: "#/$defs/scene"
        description: The scene every grid point starts from.
      grid:
        type: object
        description: "Axes by short label: {path: dotted key of the scene (list items by index, e.g. springs.2.K), values: [...]}."
        minProperties: 1
        propertyNames:
          pattern: "^[A-Za-z][A-Za-z0-9]*$"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [path, values]
          properties:
            path: {type: string, description: Dotted path of the scene key the axis sets.}
            values: {type: array, minItems: 1, description: Values of the axis.}
