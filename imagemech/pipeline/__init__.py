"""The logic behind the Snakemake workflow: one small module per stage, called by the rules.

Modules (each a set of pure functions plus one ``*_step`` entry point per rule):

    config      schema validation, sweep expansion, the plan of which scene needs which stage
    layout      where every file of a run lives (RESULTS/scenes/NAME/...)
    images      synthetic pictures the workflow draws itself (CT-like bone slice, blobs, uniform)
    model       segmentation, img2particle lattices, the oscillator's data file
    scenes      the typed imagemech Scene of a scene config (scene.json)
    runs        CuLSM and LAMMPS runs, with the backend and precision chosen from the config
    oscillator  the two-particle check against the analytic solution (paper Fig. 3)
    curves      stress-strain curves, properties, crack patterns
    compare     CuLSM against its LAMMPS twin: energies, fracture, fields (paper Figs. 4-6)
    bench       wall time against particle number (paper Fig. 7)
    sweep       parameter-grid table and plots
    provenance  versions, commit, machine, GPU, seeds
    report      the self-contained HTML report and its summary.json
    smk         the adaptor a workflow/scripts/*.py wrapper uses to call a step
"""
