"""Outputs that cannot be written where the script says: a missing folder, a folder that is a
file, a final name that is a folder, a folder without write permission, a name too long for the
file system. For each output (thermo CSV, dump, checkpoint, final data file) the run must stop with
exit code 4 and one line ``culsm: error: PATH: what: errno text``, with nothing under the bad
path and no temporary anywhere."""

from __future__ import annotations

import errno
import os
import shutil
import stat
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import PulledLattice, crashed, final_files, is_line_prefix, temporaries

OUTPUTS = ("thermo", "dump", "restart", "write_data")
NOBODY = 65534


def command(output: str, path: str) -> str:
    return {"thermo": f"thermo 10 {path}", "dump": f"dump {path} 50 id x y", "restart": f"restart {path} 50",
            "write_data": f"write_data {path}"}[output]


def script(output: str | None = None, path: str = "") -> str:
    """A short run of the pulled lattice with every output in good/ but ``output``, at ``path``."""
    lines = {"thermo": "thermo 10 good/thermo.csv", "dump": "dump good/dump.%d 50 id x y",
             "restart": "restart good/restart.%d 50", "write_data": "write_data good/final.data"}
    if output is not None:
        lines[output] = command(output, path)
    body = [lines[k] for k in ("thermo", "dump", "restart")]
    return ("read_data lattice.data\nbond 1 leb 1 1 1.02\nfix 2 0 0 0\nfix 3 0.01 0 0\n" + "\n".join(body) +
            "\nrun 0.1 120\n" + lines["write_data"] + "\n")


# Each fault and the errno it must be reported with.
FAULTS = {"missing folder": errno.ENOENT, "folder is a file": errno.ENOTDIR, "final name is a folder": errno.EISDIR,
          "no write permission": errno.EACCES, "name too long": errno.ENAMETOOLONG}


def bad_path(work: Path, fault: str) -> str:
    """Sets up ``fault`` in ``work``; returns the output path (relative to ``work``) it spoils."""
    if fault == "folder is a file":
        (work / "plain").write_text("x")
        return "plain/out.file"
    if fault == "final name is a folder":
        (work / "taken").mkdir()
        return "taken"
    if fault == "no write permission":
        (work / "locked").mkdir(mode=0o555)
        return "locked/out.file"
    if fault == "name too long":
        return "x" * 300  # NAME_MAX is 255
    return "nowhere/out.file"


@pytest.fixture
def world_readable(tmp_path: Path) -> Iterator[Path]:
    """A folder others may enter (pytest's tmp folders are private): root runs culsm as nobody
    here, the only way to be refused permission."""
    folder = Path(tempfile.mkdtemp(prefix="culsm-unwritable-"))
    folder.chmod(0o755)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def as_nobody() -> None:
    os.setgid(NOBODY)
    os.setuid(NOBODY)


def test_unwritable_outputs_fail_with_path_and_errno(culsm_bin: Path, world_readable: Path,
                                                     record_property: RecordProperty) -> None:
    binary = world_readable / "culsm"
    shutil.copy(culsm_bin, binary)  # readable by nobody wherever the build is
    binary.chmod(0o755)
    def prepare(work: Path, text: str) -> None:
        (work / "good").mkdir(parents=True)
        PulledLattice(nx=12, ny=8).write_data(work / "lattice.data")
        (work / "in.s").write_text(text, encoding="utf-8")

    prepare(world_readable / "reference", script())
    subprocess.run([str(binary), "--quiet", "in.s"], cwd=world_readable / "reference", check=True, timeout=60)
    reference = final_files(world_readable / "reference" / "good")
    problems, crashes, cases = [], 0, 0
    for output in OUTPUTS:
        for name, code in FAULTS.items():
            work = world_readable / f"{output}-{name.replace(' ', '-')}"
            prepare(work, "")
            rel = bad_path(work, name)
            (work / "in.s").write_text(script(output, rel), encoding="utf-8")
            for p in [work, *work.rglob("*")]:  # nobody may write everywhere but in locked/
                p.chmod(p.stat().st_mode | stat.S_IROTH | stat.S_IXOTH | (0 if p.name == "locked" else stat.S_IWOTH))
            res = subprocess.run([str(binary), "--quiet", "in.s"], cwd=work, capture_output=True, text=True,
                                 timeout=60, check=False, preexec_fn=as_nobody if os.geteuid() == 0 else None)
            cases += 1
            crashes += crashed(res.returncode, res.stderr)
            last = res.stderr.strip().splitlines()[-1] if res.stderr.strip() else ""
            want = f"culsm: error: {rel}: "
            what = f"{output}, {name}"
            if res.returncode != 4 or not last.startswith(want) or not last.endswith(": " + os.strerror(code)):
                problems.append(f"{what}: exit {res.returncode}, {last!r}")
            for f, data in final_files(work / "good").items():  # what was written before the failure
                want = reference.get(f)
                if want is None or not (is_line_prefix(data, want) if f == "thermo.csv" else data == want):
                    problems.append(f"{what}: good/{f} is not what the unhindered run wrote")
            if temporaries(work):
                problems.append(f"{what}: temporaries left: {temporaries(work)}")
            bad = work / rel if name != "name too long" else None
            if bad is not None and name != "final name is a folder" and bad.exists():
                problems.append(f"{what}: {rel} was written")
    tally(record_property, "unwritable path",
          "missing folder, folder that is a file, final name that is a folder, no write permission, name too long; "
          "for the thermo CSV, dumps, checkpoints and write_data",
          cases=cases, crashes=crashes, data_lost=len(problems))
    assert not problems, "\n".join(problems)
