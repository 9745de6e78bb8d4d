"""Spring (bond) types and their parameters.

A spring's type is the unordered pair of its end particles' phases (clamp particles use their
phase), per neighbour shell:

    type = (shell - 1) * P(P+1)/2 + pair_index(a, b) + 1,   a <= b,
    pair_index(a, b) = (a-1) P - (a-1)(a-2)/2 + (b - a)

so for P = 2: 1 = (1,1), 2 = (1,2), 3 = (2,2). All P(P+1)/2 pairs get a type even if no spring
of that pair exists, so the numbering depends only on P and the shells. Parameters (the engine's
``bond T leb K R0 RC``) come from the caller; R0 defaults to the lattice distance of the shell
and RC may be given as a critical strain ``epsc`` (RC = R0 (1 + epsc)).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .errors import ParameterError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SpringLaw:
    """Linear elastic breakable spring for one phase pair and shell."""

    phases: tuple[int, int]
    K: float
    R0: float | None = None  # rest length; default: the shell's lattice distance
    RC: float | None = None  # breaking length
    epsc: float | None = None  # critical strain, alternative to RC
    shell: int = 1

    @property
    def key(self) -> tuple[int, int, int]:
        a, b = sorted(self.phases)
        return (a, b, self.shell)


@dataclass(frozen=True)
class BondType:
    """A resolved spring type as written to the sidecar."""

    type: int
    phases: tuple[int, int]
    shell: int
    K: float
    R0: float
    RC: float


# The paper's Table 1 with phase 1 = stiff (matrix) and phase 2 = soft (inclusions), at
# R0 = 10: stiff-stiff K 1e-3 RC 10.1, soft-soft 1e-5 RC 11, stiff-soft 6.25e-5 RC 10.4.
# As defaults they are applied as critical strains so that any spacing gives the same material.
PAPER_LAWS: tuple[SpringLaw, ...] = (
    SpringLaw((1, 1), 1.0e-3, epsc=0.01),
    SpringLaw((2, 2), 1.0e-5, epsc=0.10),
    SpringLaw((1, 2), 6.25e-5, epsc=0.04),
)


def n_pairs(n_phases: int) -> int:
    return n_phases * (n_phases + 1) // 2


def pair_index(a: np.ndarray, b: np.ndarray, n_phases: int) -> np.ndarray:
    """0-based index of the unordered phase pair (a, b), phases 1-based (vectorised)."""
    lo = np.minimum(a, b).astype(np.int64) - 1
    hi = np.maximum(a, b).astype(np.int64) - 1
    return lo * n_phases - lo * (lo - 1) // 2 + (hi - lo)


def bond_types_of(phase_i: np.ndarray, phase_j: np.ndarray, shell: np.ndarray, n_phases: int) -> np.ndarray:
    """Spring type (1-based) of each spring from its end phases and shell.

    One gather from a (shell, phase, phase) table: no wide integer temporaries per spring, which
    would dominate the peak memory of a 30-million-spring model.
    """
    shells = int(shell.max()) if shell.size else 1
    s, a, b = np.meshgrid(np.arange(shells + 1), np.arange(n_phases + 1), np.arange(n_phases + 1), indexing="ij")
    table = ((s - 1) * n_pairs(n_phases) + pair_index(np.maximum(a, 1), np.maximum(b, 1), n_phases) + 1).astype(np.int32)
    return table[shell, phase_i, phase_j]  # rows of shell 0 and phase 0 are never used


def all_pairs(n_phases: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(1, n_phases + 1) for b in range(a, n_phases + 1)]


@dataclass(frozen=True)
class SpringTable:
    """The caller's spring laws; resolved against a model's phases and lattice shells."""

    laws: tuple[SpringLaw, ...] = PAPER_LAWS
    builtin: bool = True  # the paper's table: unused phases are fine, missing ones say so

    def resolve(self, n_phases: int, shell_distances: Sequence[float]) -> tuple[BondType, ...]:
        """Bond types 1..shells * P(P+1)/2; errors name the spring table, not the picture."""
        try:
            return self._resolve(n_phases, shell_distances)
        except ParameterError as exc:
            raise exc.with_source("built-in spring table" if self.builtin else "spring table")

    def _resolve(self, n_phases: int, shell_distances: Sequence[float]) -> tuple[BondType, ...]:
        by_key: dict[tuple[int, int, int], SpringLaw] = {}
        for law in self.laws:
            if law.key in by_key:
                raise ParameterError(f"spring parameters for phases {law.key[:2]} shell {law.shell} given twice")
            by_key[law.key] = law
        shells = len(shell_distances)
        wanted = [(a, b, s) for s in range(1, shells + 1) for a, b in all_pairs(n_phases)]
        extra = sorted(set(by_key) - set(wanted))
        if extra and not self.builtin:
            raise ParameterError(
                f"spring parameters for {', '.join(_pair_text(k) for k in extra)} but the model has "
                f"{n_phases} phase(s) and {shells} shell(s)"
            )
        missing = [k for k in wanted if k not in by_key]
        if missing:
            raise ParameterError(
                f"no spring parameters for {', '.join(_pair_text(k) for k in missing)}"
                + (" (it covers phases 1 and 2, shell 1: give --springs FILE or a springs section)" if self.builtin else "")
            )
        resolved = []
        for number, (a, b, s) in enumerate(wanted, start=1):
            resolved.append(_resolve_law(number, by_key[(a, b, s)], shell_distances[s - 1]))
        return tuple(resolved)


def _pair_text(key: tuple[int, int, int]) -> str:
    return f"phases ({key[0]}, {key[1]}) shell {key[2]}"


def _resolve_law(number: int, law: SpringLaw, distance: float) -> BondType:
    where = f"spring {_pair_text(law.key)}"
    r0 = distance if law.R0 is None else float(law.R0)
    if (law.RC is None) == (law.epsc is None):
        raise ParameterError(f"{where}: give exactly one of RC and epsc")
    rc = float(law.RC) if law.RC is not None else r0 * (1.0 + float(law.epsc))  # type: ignore[arg-type]
    if not (math.isfinite(law.K) and law.K > 0):
        raise ParameterError(f"{where}: K {law.K} must be > 0")
    if not (math.isfinite(r0) and r0 > 0):
        raise ParameterError(f"{where}: R0 {r0} must be > 0")
    if not (math.isfinite(rc) and rc > r0):
        raise ParameterError(f"{where}: RC {rc} must be > R0 {r0}")
    if abs(r0 - distance) > 1e-9 * distance:
        log.warning("%s: R0 %g differs from the lattice distance %g; the model starts pre-stressed", where, r0, distance)
    return BondType(number, (law.key[0], law.key[1]), law.shell, float(law.K), r0, rc)


def laws_from_config(items: Iterable[Mapping[str, Any]]) -> SpringTable:
    """Spring table from config entries ``{phases: [a, b], K: .., R0: .., RC: .. | epsc: .., shell: 1}``."""
    from .config import dataclass_from_mapping  # local: config imports this module

    laws = []
    for item in items:
        law = dataclass_from_mapping(SpringLaw, item, "spring")
        if len(law.phases) != 2 or min(law.phases) < 1:
            raise ParameterError(f"spring phases {law.phases}: need two phase numbers >= 1")
        laws.append(law)
    if not laws:
        raise ParameterError("spring table is empty")
    return SpringTable(tuple(laws), builtin=False)
