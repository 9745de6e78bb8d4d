"""Fields, strain, fracture metrics, comparisons and material properties."""

from imagemech.analysis.compare import (FIGURE_NAMES, compare_energies, compare_fields,
                                        compare_fracture, compare_stress_strain, save_figure)
from imagemech.analysis.fields import GridField, grid_field, strain_field, stress_field, triangular_atom_area
from imagemech.analysis.fracture import (broken_from_data, fracture_metrics, hausdorff, jaccard,
                                         midpoints, overstretched, spring_keys)
from imagemech.analysis.properties import (MaterialProperties, StressStrainCurve, clamp_separation, crack_length,
                                           lattice_cross_section, material_properties, properties_table,
                                           stress_strain_from_thermo, youngs_modulus)
from imagemech.analysis.strain import StrainResult, lagrangian_strain, neighbour_pairs
from imagemech.analysis.tables import write_table

__all__ = [
    "FIGURE_NAMES", "compare_energies", "compare_fields", "compare_fracture", "compare_stress_strain",
    "save_figure", "GridField", "grid_field", "strain_field", "stress_field", "triangular_atom_area",
    "broken_from_data", "fracture_metrics", "hausdorff", "jaccard", "midpoints", "overstretched",
    "spring_keys", "MaterialProperties", "StressStrainCurve", "clamp_separation", "crack_length",
    "lattice_cross_section", "material_properties", "properties_table", "stress_strain_from_thermo",
    "youngs_modulus", "StrainResult", "lagrangian_strain", "neighbour_pairs", "write_table",
]
