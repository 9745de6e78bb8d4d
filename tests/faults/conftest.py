"""Fixtures of the fault tests, and the session's faults ledger.

Tests anywhere in tests/ report what they tried with ``record_property("fault_tally", {...})``
(fault_tally.tally); at the end of the session the tallies go to the ledger file and, when the
session ran every category of docs/faults.md, the doc's table must equal the counts.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from faults_support import PulledLattice, Reference, culsm, final_files, fresh_dir
from faults_table import DOC, drift, ledger_path, merge, write_ledger


@pytest.fixture(scope="session")
def reference(culsm_bin: Path, tmp_path_factory: pytest.TempPathFactory) -> Reference:
    scene = PulledLattice()
    folder = fresh_dir(tmp_path_factory.mktemp("reference"))
    scene.write_data(folder / "lattice.data")
    (folder / "in.fresh").write_text(scene.fresh_script(), encoding="utf-8")
    start = time.perf_counter()
    res = culsm(culsm_bin, "--threads", "1", "in.fresh", cwd=folder)
    seconds = time.perf_counter() - start
    assert res.returncode == 0, res.stderr
    files = {k: v for k, v in final_files(folder).items() if k not in ("lattice.data", "in.fresh")}
    lines = files["thermo.csv"].decode().splitlines()
    broken = int(lines[-1].split(",")[lines[1].split(",").index("broken")])
    assert broken > 0, "no spring broke: the checkpoints would not carry broken springs"
    return Reference(scene, folder, files, seconds)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    tallies = [value for item in session.items for name, value in getattr(item, "user_properties", [])
               if name == "fault_tally"]
    if not tallies:
        return
    write_ledger(ledger_path(), tallies)
    problems = drift(merge(tallies), DOC.read_text(encoding="utf-8")) if DOC.is_file() else []
    if problems:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        text = ("docs/faults.md: its table differs from what the tests counted (refresh it with "
                ".venv/bin/python tests/faults/faults_table.py --write):\n" + "\n".join(problems))
        if reporter is not None:
            reporter.write("\n")
            reporter.write_line(text, red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
