"""Seeded, reproducible microstructure generators; each returns a :class:`PhaseField`.

=================  ============================================  ===========================
name               what                                          parameters
=================  ============================================  ===========================
poisson-composite  the paper's soft inclusions in a stiff matrix :class:`PoissonCompositeParams`
foam               the original ImgGenerator's Voronoi foams     :class:`FoamParams`
bone               hollow bone cross-section (paper Fig. 1)      :class:`BoneParams`
=================  ============================================  ===========================
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Callable, Mapping

from ..config import dataclass_from_mapping
from ..errors import ParameterError
from ..phase_field import PhaseField
from .bone import BoneParams, hollow_bone
from .foam import FoamParams, foam
from .poisson_composite import PoissonCompositeParams, poisson_composite


@dataclass(frozen=True)
class Generator:
    params: type
    run: Callable[[Any], tuple[PhaseField, dict[str, Any]]]


GENERATORS: dict[str, Generator] = {
    "poisson-composite": Generator(PoissonCompositeParams, poisson_composite),
    "foam": Generator(FoamParams, foam),
    "bone": Generator(BoneParams, hollow_bone),
}


@dataclass(frozen=True)
class Generated:
    field: PhaseField
    name: str
    params: Any  # the generator's parameter dataclass
    info: dict[str, Any]

    def describe(self) -> dict[str, Any]:
        return {"kind": "generator", "name": self.name, "params": asdict(self.params), "info": self.info}


def generator_params(name: str, values: Mapping[str, Any]) -> Any:
    if name not in GENERATORS:
        raise ParameterError(f"unknown generator {name!r} (choose from {', '.join(GENERATORS)})")
    return dataclass_from_mapping(GENERATORS[name].params, values, name)


def generate(name: str, values: Mapping[str, Any] | Any) -> Generated:
    """Run generator ``name`` with a parameter mapping (or its parameter dataclass)."""
    params = values if not isinstance(values, Mapping) else generator_params(name, values)
    if name not in GENERATORS:
        raise ParameterError(f"unknown generator {name!r} (choose from {', '.join(GENERATORS)})")
    field, info = GENERATORS[name].run(params)
    return Generated(field, name, params, info)


__all__ = [
    "GENERATORS",
    "BoneParams",
    "FoamParams",
    "Generated",
    "PoissonCompositeParams",
    "generate",
    "generator_params",
]
