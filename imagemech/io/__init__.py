"""Readers and writers: LAMMPS data files, text dumps, LAMMPS logs and CuLSM thermo CSV."""

from imagemech.io.errors import InputFormatError
from imagemech.io.datafile import LatticeData, read_data, write_data
from imagemech.io.dump import DumpFrame, read_dump, read_dump_series
from imagemech.io.thermo import read_culsm_thermo, read_lammps_log, read_loop_times, write_thermo_csv

__all__ = [
    "InputFormatError",
    "LatticeData", "read_data", "write_data",
    "DumpFrame", "read_dump", "read_dump_series",
    "read_culsm_thermo", "read_lammps_log", "read_loop_times", "write_thermo_csv",
]

