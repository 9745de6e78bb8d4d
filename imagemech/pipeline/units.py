"""Physical units for a lattice scene: spring laws from moduli and strengths, and the scale factors
that turn the reported properties into MPa, MJ/m^3, J/m^2 and micrometres.

A scene's ``units`` section (docs/workflow.md) gives the length of one model unit and the
specimen's thickness in micrometres, and per phase its Young's modulus (GPa) and either its
fracture energy (J/m^2) or its tensile strength (MPa). docs/validation.md ("Physical units")
derives the relations used here, for the triangular lattice of nearest-neighbour springs:

* modulus: E = 2 K / (sqrt(3) t), K the spring constant (N/m) and t the thickness: a 2D lattice's
  stress is a force per length, and dividing it by t gives a 3D stress;
* strength: eps_c = sigma_t / E for axis x (the springs along the load carry the whole strain),
  2 sigma_t / (3 E) for axis y (the diagonals, most strained, take 2/3 of it); RC = R0 (1 + eps_c);
* fracture energy: a straight cut normal to the loading axis crosses n springs per unit length,
  n = 2 / a (axis y, the cut along the lattice rows) or 4 / (sqrt(3) a) (axis x, across them),
  each storing K (RC - R0)^2 / 2 at breaking, so G t = n K (a eps_c)^2 / 2.

The model's force unit is chosen so that the stiffest phase's spring constant is REFERENCE_K
(the paper's stiff spring, for which the default time step and tolerances were set); every other
K follows its modulus. Springs between two phases are two half springs in series, the harmonic
mean 2 K1 K2 / (K1 + K2), and break at the smaller of the two strains, unless the scene's
``springs`` list gives that pair (in model units): the list wins.
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping

from imagemech.pipeline.config import ConfigError

REFERENCE_K = 1.0e-3  # model spring constant of the stiffest calibrated phase
LATTICE_POISSON = 1.0 / 3.0  # Poisson's ratio of any central-force triangular lattice

# The unit of each reported quantity: model (uncalibrated) and physical (calibrated).
MODEL_STRESS = "model units (energy/length^2)"
MODEL_ENERGY_PER_LENGTH = "model units (energy/length)"
STRESS_KIND = ("youngs_modulus", "tensile_strength", "fit_intercept", "youngs_modulus_middle")
ENERGY_DENSITY_KIND = ("toughness",)
FRACTURE_KIND = ("fracture_energy", "fracture_energy_springs")
PHYSICAL_UNITS = {**{k: "MPa" for k in STRESS_KIND}, **{k: "MJ/m^3" for k in ENERGY_DENSITY_KIND},
                  **{k: "J/m^2" for k in FRACTURE_KIND}}


class UnitsError(ConfigError):
    """A ``units`` section that cannot calibrate its scene; the message starts with the key path."""


@dataclass(frozen=True)
class PhaseLaw:
    """The calibrated spring of one phase: model spring constant and breaking strain."""

    K: float
    epsc: float


@dataclass(frozen=True)
class Calibration:
    """Physical value per model unit of each kind of reported quantity."""

    stress_MPa: float            # MPa (= MJ/m^3) per model stress (force / length in 2D)
    fracture_energy_J_m2: float  # J/m^2 per model energy / length
    length_um: float             # micrometres per model length

    def factor(self, quantity: str) -> float | None:
        """Scale of a quantity of :data:`PHYSICAL_UNITS` (None: dimensionless, left as it is)."""
        if quantity in STRESS_KIND or quantity in ENERGY_DENSITY_KIND:
            return self.stress_MPa
        if quantity in FRACTURE_KIND:
            return self.fracture_energy_J_m2
        return None

    def as_mapping(self) -> dict[str, float]:
        return asdict(self)


def spring_constant_N_m(youngs_modulus_GPa: float, thickness_um: float) -> float:
    """K = sqrt(3) E t / 2 (N/m): the spring constant of a triangular lattice of modulus E, thickness t."""
    return math.sqrt(3.0) / 2.0 * youngs_modulus_GPa * 1e9 * thickness_um * 1e-6


def springs_cut_per_spacing(axis: str) -> float:
    """Springs a straight cut normal to ``axis`` crosses per lattice spacing: 2 along the rows
    (axis y), 4 / sqrt(3) across them (axis x)."""
    return 2.0 if axis == "y" else 4.0 / math.sqrt(3.0)


def strain_from_strength(tensile_strength_MPa: float, youngs_modulus_GPa: float, axis: str) -> float:
    """eps_c of the springs most strained by uniaxial stress sigma_t: sigma_t / E along the rows
    (axis x: the springs along the load take the whole strain), 2 sigma_t / (3 E) across them
    (axis y: the diagonals take 2/3 of it)."""
    return tensile_strength_MPa / (youngs_modulus_GPa * 1e3) * (1.0 if axis == "x" else 2.0 / 3.0)


def strain_from_fracture_energy(fracture_energy_J_m2: float, youngs_modulus_GPa: float, spacing_um: float,
                                axis: str) -> float:
    """eps_c of G t = n K (a eps_c)^2 / 2 with K = sqrt(3) E t / 2 and n springs per spacing a:
    eps_c = sqrt(4 G / (sqrt(3) n E a)); the thickness cancels."""
    n = springs_cut_per_spacing(axis)
    return math.sqrt(4.0 * fracture_energy_J_m2 / (math.sqrt(3.0) * n * youngs_modulus_GPa * 1e9 * spacing_um * 1e-6))


def phase_key(key: Any, at: str) -> int:
    """A phase number of ``units.phases`` (YAML gives 1 or "1")."""
    text = str(key)
    if isinstance(key, bool) or not (text.isascii() and text.isdigit()) or int(text) < 1:
        raise UnitsError(f"{at}.units.phases.{key}: a phase is a number 1, 2, ...")
    return int(text)


def phase_laws(units: Mapping[str, Any], spacing: float, axis: str, at: str = "<scene>") -> dict[int, PhaseLaw]:
    """The model spring of each calibrated phase (K relative to the stiffest, at REFERENCE_K)."""
    phases = {phase_key(k, at): v for k, v in units["phases"].items()}
    stiffest = max(float(p["youngs_modulus_GPa"]) for p in phases.values())
    spacing_um = spacing * float(units["length_um"])
    laws = {}
    for number, p in sorted(phases.items()):
        where = f"{at}.units.phases.{number}"
        E = float(p["youngs_modulus_GPa"])
        strength, energy = p.get("tensile_strength_MPa"), p.get("fracture_energy_J_m2")
        if (strength is None) == (energy is None):
            raise UnitsError(f"{where}: give exactly one of tensile_strength_MPa and fracture_energy_J_m2")
        epsc = (strain_from_strength(float(strength), E, axis) if strength is not None
                else strain_from_fracture_energy(float(energy), E, spacing_um, axis))
        laws[number] = PhaseLaw(REFERENCE_K * E / stiffest, epsc)
    return laws


def calibration(units: Mapping[str, Any]) -> Calibration:
    """Scale factors of a ``units`` section: model stress s times stress_MPa is sigma in MPa, since
    the stiffest phase's K_phys = sqrt(3) E t / 2 is REFERENCE_K model units (force unit / length
    unit c = K_phys / REFERENCE_K N/m) and sigma = s c / t; G = G_model c l / t = G_model stress_MPa l_um."""
    stiffest = max(float(p["youngs_modulus_GPa"]) for p in units["phases"].values())
    stress_MPa = math.sqrt(3.0) / 2.0 * stiffest * 1e3 / REFERENCE_K
    length_um = float(units["length_um"])
    return Calibration(stress_MPa=stress_MPa, fracture_energy_J_m2=stress_MPa * length_um, length_um=length_um)


def pair_spring(a: PhaseLaw, b: PhaseLaw) -> PhaseLaw:
    """Two half springs in series (each of stiffness 2 K_i): K = 2 K_a K_b / (K_a + K_b); the
    weaker breaking strain."""
    return PhaseLaw(2.0 * a.K * b.K / (a.K + b.K), min(a.epsc, b.epsc))


def _listed(springs: list[Mapping[str, Any]]) -> set[tuple[int, int]]:
    return {(min(sp["phases"]), max(sp["phases"])) for sp in springs if sp.get("shell", 1) == 1}


def check_units(at: str, scene: Mapping[str, Any]) -> None:
    """The rules of a lattice scene's ``units`` a schema cannot say: a triangular nearest-neighbour
    lattice, one breaking law per phase, and no phase spring also given in model units."""
    units = scene.get("units")
    if units is None:
        return
    if scene["lattice"]["kind"] != "triangular":
        raise UnitsError(f"{at}.units: calibrates a triangular lattice only (lattice.kind: {scene['lattice']['kind']})")
    if scene["lattice"]["shells"] != 1:
        raise UnitsError(f"{at}.units: calibrates nearest-neighbour springs only (lattice.shells: 1)")
    laws = phase_laws(units, float(scene["lattice"]["spacing"]), scene["loading"]["axis"], at)
    for k, sp in enumerate(scene["springs"]):
        a, b = sp["phases"]
        if a == b and a in laws:
            raise UnitsError(f"{at}.springs[{k}]: phases {sp['phases']} are calibrated by units.phases.{a}; "
                             "give the phase in one of the two")
        if sp["shell"] != 1:
            raise UnitsError(f"{at}.springs[{k}]: a calibrated scene has nearest-neighbour springs only (shell 1)")
    for number, law in laws.items():
        if not law.epsc < 1.0:
            raise UnitsError(f"{at}.units.phases.{number}: a breaking strain of {law.epsc:.3g} (1 or more) "
                             "is not a lattice spring's")


def calibrated_springs(scene: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The scene's spring list with every calibrated phase and phase pair added (model units);
    pairs the list already gives are kept as given."""
    units = scene["units"]
    laws = phase_laws(units, float(scene["lattice"]["spacing"]), scene["loading"]["axis"])
    springs = [dict(sp) for sp in scene["springs"]]
    given = _listed(springs)
    numbers = sorted(laws)
    for i, a in enumerate(numbers):
        for b in numbers[i:]:
            if (a, b) in given:
                continue
            law = laws[a] if a == b else pair_spring(laws[a], laws[b])
            springs.append({"phases": [a, b], "K": law.K, "R0": None, "RC": None, "epsc": law.epsc,
                            "shell": 1, "style": "leb"})
    return springs


def apply_units(scene: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a (checked) lattice scene whose springs include the calibrated ones."""
    out = copy.deepcopy(dict(scene))
    if out.get("units") is not None:
        out["springs"] = calibrated_springs(out)
    return out


def poisson_notes(name: str, scene: Mapping[str, Any]) -> list[str]:
    """A note per calibrated phase whose Poisson's ratio the lattice cannot have."""
    units = scene.get("units") or {}
    notes = []
    for key, p in (units.get("phases") or {}).items():
        nu = p.get("poissons_ratio")
        if nu is not None and abs(float(nu) - LATTICE_POISSON) > 1e-9:
            notes.append(f"scenes.{name}.units.phases.{key}.poissons_ratio: {float(nu):g} is not honoured: a "
                         "central-force triangular lattice has Poisson's ratio 1/3 whatever its springs")
    return notes


def unit_of(quantity: str, model_unit: str, cal: Calibration | None) -> str:
    """The unit properties.csv and the report give a quantity: physical with a calibration."""
    if cal is None or quantity not in PHYSICAL_UNITS:
        return model_unit
    return PHYSICAL_UNITS[quantity]


def physical_scales(cal: Mapping[str, float] | None) -> dict[str, tuple[float, str]] | None:
    """quantity -> (physical value per model unit, unit) of a scene.json's ``analysis.units``
    (None: an uncalibrated scene, reported in model units)."""
    if cal is None:
        return None
    c = Calibration(**cal)
    return {q: (c.factor(q), unit) for q, unit in PHYSICAL_UNITS.items()}  # type: ignore[misc]
