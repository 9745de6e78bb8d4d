"""LAMMPS reference runs: the mpich wheel's MPI library, matched inputs, in-process and MPI runs, and the
quasi-static twin of CuLSM's ``quasistatic`` (:mod:`imagemech.lammps.quasistatic`)."""

from imagemech.lammps.input import NEIGHBOR_SETTINGS, thermo_columns, to_lammps_input
from imagemech.lammps.mpi import lmp_executable, mpi_environment, mpi_library, mpiexec, preload_mpi
from imagemech.lammps.quasistatic import QuasiStaticResult, run_quasistatic
from imagemech.lammps.runner import LammpsError, LammpsRun, run, run_inprocess, run_mpi
from imagemech.lammps.scene_run import LammpsSceneResult, run_lammps_scene, write_lammps_data
from imagemech.lammps.styles import BREAK_METHODS, BondTypeMap, LammpsBondType, bond_type_map


def load_lammps():
    """``import lammps`` after making its MPI library loadable; returns the module."""
    preload_mpi()
    import lammps

    return lammps


__all__ = [
    "NEIGHBOR_SETTINGS", "thermo_columns", "to_lammps_input",
    "lmp_executable", "mpi_environment", "mpi_library", "mpiexec", "preload_mpi",
    "LammpsError", "LammpsRun", "run", "run_inprocess", "run_mpi",
    "LammpsSceneResult", "run_lammps_scene", "write_lammps_data", "QuasiStaticResult", "run_quasistatic",
    "BREAK_METHODS", "BondTypeMap", "LammpsBondType", "bond_type_map", "load_lammps",
]
