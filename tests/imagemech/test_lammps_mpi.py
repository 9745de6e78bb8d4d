"""The mpich wheel's libmpi is found and made loadable, in-process and for mpiexec children."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from imagemech.lammps import LammpsError, mpi_environment, mpi_library, mpiexec, run_inprocess, run_mpi
from imagemech.lammps.mpi import MPI_SONAME, lmp_executable

TINY = """units lj
dimension 2
boundary p p p
atom_style bond
lattice hex 0.9
region box block 0 8 0 8 -0.5 0.5
create_box 1 box bond/types 1 extra/bond/per/atom 6
create_atoms 1 box
mass 1 1.0
velocity all create 0.1 12345
fix 1 all nve
thermo 50
run 100
"""


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    return env


def test_library_and_launcher_come_from_the_mpich_wheel():
    assert mpi_library().name == MPI_SONAME and mpi_library().is_file()
    assert mpiexec().is_file() and os.access(mpiexec(), os.X_OK)
    assert lmp_executable().parent.name == "lammps"


def test_child_environment_has_the_library_folder_first_and_keeps_the_rest():
    env = mpi_environment({"LD_LIBRARY_PATH": "/opt/x", "OMP_NUM_THREADS": "3"})
    assert env["LD_LIBRARY_PATH"].split(os.pathsep) == [str(mpi_library().parent), "/opt/x"]
    assert env["OMP_NUM_THREADS"] == "3"
    assert mpi_environment({})["OMP_NUM_THREADS"] == "1"


def test_lammps_loads_in_a_fresh_interpreter_without_library_paths():
    # A fresh process, LD_LIBRARY_PATH removed: only load_lammps() can make liblammps resolvable.
    code = ("from imagemech.lammps import load_lammps\n"
            "l = load_lammps().lammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
            "print(l.version()); l.close()")
    out = subprocess.run([sys.executable, "-c", code], env=_clean_env(), capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) >= 20250722


def test_plain_import_needs_the_preload():
    # Guards the premise of imagemech.lammps.mpi: without the preload the wheel fails to load.
    # If a future wheel fixes its RPATH this test fails and the preload can go.
    code = "import lammps\nlammps.lammps(cmdargs=['-log', 'none', '-screen', 'none'])"
    out = subprocess.run([sys.executable, "-c", code], env=_clean_env(), capture_output=True, text=True,
                         timeout=120)
    assert out.returncode != 0 and MPI_SONAME in out.stderr


def test_inprocess_and_two_rank_runs_agree(tmp_path, monkeypatch):
    # the launcher's children get the library folder from mpi_environment(), not from the caller
    monkeypatch.delenv("LD_LIBRARY_PATH", raising=False)
    one = run_inprocess(TINY, tmp_path / "one")
    two = run_mpi(TINY, tmp_path / "two", 2)
    log1, log2 = one.log_path.read_text(), two.log_path.read_text()
    assert "on 1 procs" in log1 and "on 2 procs" in log2
    assert two.version.startswith("22 Jul 2025")
    from imagemech.io.thermo import read_lammps_log

    t1, t2 = read_lammps_log(one.log_path), read_lammps_log(two.log_path)
    # same seed, same velocities; 2 ranks sum forces in another order: round-off only
    assert t1["etotal"].to_numpy() == pytest.approx(t2["etotal"].to_numpy(), rel=1e-10)


@pytest.mark.parametrize("runner", ["inprocess", "mpi"])
def test_lammps_errors_become_one_line_exceptions(tmp_path, runner):
    bad = "units lj\nfrobnicate now\n"
    with pytest.raises(LammpsError) as err:
        if runner == "inprocess":
            run_inprocess(bad, tmp_path)
        else:
            run_mpi(bad, tmp_path, 2)
    msg = str(err.value)
    assert "\n" not in msg and "log.lammps" in msg and "Unknown command: frobnicate now" in msg


def test_mpi_rank_count_is_validated(tmp_path):
    with pytest.raises(ValueError, match="nranks"):
        run_mpi(TINY, tmp_path, 0)
