"""ImageMech validators: scenes, CuLSM and LAMMPS runners, readers, fields and comparisons.

Subpackages:
    imagemech.io        readers/writers for LAMMPS data files, dumps, thermo logs and CSV
    imagemech.lammps    MPI library handling, matched LAMMPS inputs, in-process and MPI runs
    imagemech.analysis  virial stress fields, Lagrangian strain, comparisons, material properties
Modules:
    imagemech.scene     the typed scene description and the CuLSM script writer
    imagemech.culsm     locating and running the CuLSM engine
    imagemech.reference a small numpy implementation of the engine contract (test oracle)
    imagemech.validate  both engines on one scene -> CSV tables and the paper's Fig. 4-6 figures
"""

__version__ = "0.1.0"
