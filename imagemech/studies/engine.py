"""The engine as the studies see it: what this culsm build can do, its stability estimate, and
the outcome of one run.

Nothing is assumed about the build: ``--version`` says which backends were compiled in and how
many CUDA devices are present, and ``--precision P --version`` exiting 0 says that precision P
is accepted. A requested combination the build cannot run is recorded with the reason
(:data:`UNSUPPORTED` or :data:`NO_GPU`), never dropped and never replaced by another one; a run
that did run is checked against the thermo provenance line (backend, threads and precision the
engine actually used).
"""

from __future__ import annotations

import dataclasses
import re
import resource
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from imagemech.culsm import CulsmError, CulsmInstabilityError, run_culsm
from imagemech.io.thermo import read_culsm_thermo
from imagemech.pipeline.runs import parse_provenance
from imagemech.scene import Scene, to_culsm_script

OK = "ok"
UNSTABLE = "unstable"          # exit code 3, the engine's instability stop during the run
REFUSED = "refused by the engine"  # exit code 3 before the first step: DT above the sharp limit
UNSUPPORTED = "unsupported"    # this build does not accept the precision
NO_GPU = "no GPU here"         # cuda requested, no CUDA device (or no CUDA backend compiled)
FAILED = "failed"              # any other non-zero exit
PRECISIONS = ("float64", "mixed")
BACKENDS = ("cpu", "cuda")

# the Gershgorin bound, from the DT warning or from a refusal
_ESTIMATE = re.compile(r"(?:stability estimate|Gershgorin bound) 2/omega_max = ([^\s;,)]+)")
# a refusal: "DT x exceeds the stability limit of velocity Verlet, 2/omega_max = y (Lanczos, ..." or
# "DT x is within the uncertainty of ..., 2/omega_max in [a, b] (Lanczos, ..."
_REFUSAL = "refused before the first step"
_SHARP = re.compile(r"stability limit of velocity Verlet, 2/omega_max (?:= (?P<dt>[^\s;,)]+)|"
                    r"in \[(?P<lo>[^,]+), (?P<hi>[^\]]+)\]) \(Lanczos, (?P<iterations>\d+) iterations")
_LOOP = re.compile(r"^Loop time of (\S+) s on (.+?) for (\d+) steps with (\d+) particles", re.MULTILINE)
# a non-finite number as C's printf or a shortest-round-trip writer spells it
_NONFINITE = re.compile(r"(?<![A-Za-z0-9_.])[+-]?(?:nan(?:\([^)]*\))?|inf(?:inity)?)(?![A-Za-z0-9_])", re.IGNORECASE)


@dataclass(frozen=True)
class Capabilities:
    """What one culsm binary can run."""

    binary: str
    version: str                      # first line of --version
    backends: tuple[str, ...]         # compiled in
    cuda_devices: int                 # CUDA devices present (0 without the CUDA backend)
    precision_flag: bool              # the build has a --precision option at all
    precisions: Mapping[str, bool]    # precision -> this build runs it

    def unavailable(self, backend: str, precision: str) -> str | None:
        """Why (backend, precision) cannot run here, or None."""
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        if backend == "cuda" and ("cuda" not in self.backends or self.cuda_devices < 1):
            return NO_GPU
        if not self.precisions.get(precision, False):
            return UNSUPPORTED
        return None

    def precision_args(self, precision: str) -> list[str]:
        """Command-line arguments selecting ``precision`` (none for a build without the option,
        which computes in float64 only: :meth:`unavailable` refuses anything else there)."""
        return ["--precision", precision] if self.precision_flag else []

    @property
    def gpu(self) -> bool:
        return "cuda" in self.backends and self.cuda_devices > 0


def parse_version(text: str) -> tuple[str, tuple[str, ...], int]:
    """(first line, backends, CUDA devices) of ``culsm --version`` output."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    first = lines[0] if lines else ""
    backends: tuple[str, ...] = ()
    devices = 0
    for ln in lines[1:]:
        if ln.startswith("backends:"):
            backends = tuple(ln.split(":", 1)[1].split())
        m = re.match(r"cuda devices:\s*(\d+)", ln)
        if m:
            devices = int(m.group(1))
    return first, backends, devices


def probe(binary: str | Path) -> Capabilities:
    """Ask the binary what it can do (a few ``--version`` calls, well under a second)."""
    exe = str(Path(binary).resolve())
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60, check=False)
    if out.returncode != 0:
        raise CulsmError(f"{exe} --version failed (exit {out.returncode}): {out.stderr.strip()}", out.returncode)
    first, backends, devices = parse_version(out.stdout)
    accepted = {}
    for p in PRECISIONS:
        res = subprocess.run([exe, "--precision", p, "--version"], capture_output=True, text=True,
                             timeout=60, check=False)
        accepted[p] = res.returncode == 0
    flag = any(accepted.values())
    if not flag:
        accepted["float64"] = True  # no --precision option: the engine computes in float64 only
    return Capabilities(exe, first, backends, devices, flag, accepted)


@dataclass
class RunOutcome:
    """One engine run: what happened, how long it took, and what it wrote."""

    status: str
    workdir: Path
    wall_s: float = float("nan")
    loop_s: float = float("nan")
    cpu_s: float = float("nan")      # user + system time of the engine process (all its threads)
    exit_code: int = 0
    message: str = ""
    warnings: list[str] = field(default_factory=list)
    thermo: pd.DataFrame | None = None
    provenance: dict[str, str] = field(default_factory=dict)
    stdout: str = ""

    @property
    def ok(self) -> bool:
        return self.status == OK


def loop_seconds(stdout: str) -> float:
    """Sum of the engine's ``Loop time of X s`` lines (the time loop, outputs included)."""
    times = [float(m.group(1)) for m in _LOOP.finditer(stdout)]
    return float(sum(times)) if times else float("nan")


def run_scene(scene: Scene, workdir: Path | str, *, binary: str | Path, caps: Capabilities,
              backend: str = "cpu", threads: int | None = 1, precision: str = "float64",
              timeout_s: float | None = None, header: str = "") -> RunOutcome:
    """Run ``scene`` once, or record why it cannot run; never raises for an engine verdict.

    The instability stop and the refusal of a DT above the stability limit (both exit 3, status
    :data:`UNSTABLE` and :data:`REFUSED`) are outcomes, not errors: the studies look for them. Any
    other failure is :data:`FAILED` with the engine's message. After a successful run the thermo
    provenance must name the requested backend, thread count and precision (else ValueError:
    a study must not report numbers of a configuration that did not run).
    """
    thermo = (scene.thermo_file,) if scene.thermo_every else ()
    return run_script(to_culsm_script(scene, header=header), workdir, thermo_files=thermo,
                      dump_patterns=[d.pattern for d in scene.dumps], binary=binary, caps=caps, backend=backend,
                      threads=threads, precision=precision, timeout_s=timeout_s)


def run_script(script: str, workdir: Path | str, *, thermo_files: Sequence[str], dump_patterns: Sequence[str],
               binary: str | Path, caps: Capabilities, backend: str = "cpu", threads: int | None = 1,
               precision: str = "float64", timeout_s: float | None = None) -> RunOutcome:
    """As :func:`run_scene` for a ready script whose thermo goes to ``thermo_files`` (in order;
    their rows are concatenated, a step repeated at a segment boundary kept once)."""
    workdir = Path(workdir)
    reason = caps.unavailable(backend, precision)
    if reason is not None:
        return RunOutcome(reason, workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    for pattern in dump_patterns:
        (workdir / pattern).parent.mkdir(parents=True, exist_ok=True)
    before = child_cpu_seconds()
    try:
        res = run_culsm(script, workdir, backend=backend, threads=threads, binary=Path(caps.binary), quiet=False,
                        extra_args=caps.precision_args(precision), timeout_s=timeout_s)
    except CulsmInstabilityError as exc:
        status = REFUSED if _REFUSAL in str(exc) else UNSTABLE
        return RunOutcome(status, workdir, exit_code=3, message=str(exc), warnings=_warnings(exc.stderr))
    except CulsmError as exc:
        return RunOutcome(FAILED, workdir, exit_code=exc.exit_code, message=str(exc), warnings=_warnings(exc.stderr))
    thermo = None
    prov: dict[str, str] = {}
    if thermo_files:
        parts = [read_culsm_thermo(workdir / f) for f in thermo_files]
        prov = parse_provenance(parts[0].attrs.get("provenance", ""))
        thermo = pd.concat(parts, ignore_index=True).drop_duplicates("step", keep="first").reset_index(drop=True)
        thermo.attrs.update(parts[0].attrs)
        if prov:
            _check_provenance(prov, backend, threads, precision, workdir)
    return RunOutcome(OK, workdir, wall_s=res.wall_s, loop_s=loop_seconds(res.stdout),
                      cpu_s=child_cpu_seconds() - before, warnings=_warnings(res.stderr), thermo=thermo,
                      provenance=prov, stdout=res.stdout)


def child_cpu_seconds() -> float:
    """User + system seconds of this process's finished children. The difference around one run
    is that run's CPU time: on a shared machine wall time grows with the load, while the CPU time
    of a one-thread run stays close to what it takes on an idle core."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def self_cpu_seconds() -> float:
    """User + system seconds of this process (an in-process LAMMPS run)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _warnings(stderr: str) -> list[str]:
    return [ln.strip() for ln in stderr.splitlines() if "warning" in ln.lower()]


def _check_provenance(prov: Mapping[str, str], backend: str, threads: int | None, precision: str,
                      where: Path) -> None:
    used = prov.get("backend", "")
    if not used.startswith(backend):
        raise ValueError(f"{where}: asked for backend {backend}, the engine ran {used!r}")
    if backend == "cpu" and threads is not None and int(prov.get("threads", -1)) != threads:
        raise ValueError(f"{where}: asked for {threads} threads, the engine ran {prov.get('threads')}")
    if prov.get("precision") != precision:
        raise ValueError(f"{where}: asked for precision {precision}, the engine ran {prov.get('precision')!r}")


def parse_estimate(stderr: str) -> float | None:
    """The engine's Gershgorin ``2/omega_max`` from its DT warning or refusal, or None when DT was
    below it (no message)."""
    m = _ESTIMATE.search(stderr)
    return float(m.group(1)) if m else None


def parse_sharp_limit(message: str) -> tuple[float, float, int] | None:
    """(lower, upper, Lanczos iterations) of the sharp 2/omega_max a refusal or warning names."""
    m = _SHARP.search(message)
    if not m:
        return None
    lo, hi = (m["dt"], m["dt"]) if m["dt"] else (m["lo"], m["hi"])
    return float(lo), float(hi), int(m["iterations"])


# The estimate is printed with %g: six significant digits.
ESTIMATE_DIGITS_RTOL = 5e-6


def engine_dt_estimate(scene: Scene, workdir: Path | str, *, binary: str | Path) -> float:
    """The engine's stability estimate 2/omega_max for ``scene`` (six significant digits).

    The engine names it only when DT exceeds it, so the scene is run for zero steps with
    DT = 1e30, which the engine refuses (exit 3, expected here) with a message naming the
    Gershgorin bound and its sharp limit. Infinite when nothing can vibrate (no message at any DT).
    """
    probe_scene = dataclasses.replace(scene, dt=1e30, steps=0, dumps=(), thermo_every=0,
                                      halt_failure=None, write_data=None)
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.estimate").write_text(to_culsm_script(probe_scene, header="stability estimate"), encoding="utf-8")
    proc = subprocess.run([str(Path(binary).resolve()), "--quiet", "--backend", "cpu", "--threads", "1", "in.estimate"],
                          cwd=workdir, capture_output=True, text=True, timeout=300, check=False)
    if proc.returncode not in (0, 3):
        raise CulsmError(f"{workdir / 'in.estimate'}: culsm exit {proc.returncode}: {proc.stderr.strip()}",
                         proc.returncode, proc.stderr)
    value = parse_estimate(proc.stderr)
    return float("inf") if value is None else value


@dataclass(frozen=True)
class NonFinite:
    path: str
    line: int
    token: str


def nonfinite_outputs(workdir: Path | str, skip: Sequence[str] = ("in.culsm", "in.estimate")) -> list[NonFinite]:
    """Every non-finite number (nan, inf, ...) in the files the engine wrote under ``workdir``."""
    found: list[NonFinite] = []
    for path in sorted(Path(workdir).rglob("*")):
        if not path.is_file() or path.name in skip or path.suffix in (".png", ".json"):
            continue
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        for m in _NONFINITE.finditer(text):
            found.append(NonFinite(str(path), text.count("\n", 0, m.start()) + 1, m.group(0)))
    return found


def nonfinite_in(text: str) -> list[str]:
    """Non-finite number tokens in a text (e.g. the engine's stdout thermo table)."""
    return [m.group(0) for m in _NONFINITE.finditer(text)]
