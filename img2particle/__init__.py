"""img2particle: images and generated microstructures to typed, bonded, notched lattice spring models.

Public API (see docs/img2particle.md)::

    run(config) -> RunResult                                   # whole conversion, all-or-nothing files
    load_config(path) / config_from_mapping(dict) -> Config
    phases_from_image(ImageSource, PreprocessParams, SegmentParams) -> (PhaseField, info)
    generate(name, params) -> Generated                        # .field is a PhaseField
    build_model(PhaseField, ModelParams) -> ParticleModel
    write_outputs(model, OutputPaths, metadata, clamps)        # data file + springs + metadata
"""

from .clamps import ClampParams
from .config import Config, GeneratorSource, ImageSource, OutputPaths, config_from_mapping, load_config
from .errors import Img2ParticleError
from .generators import BoneParams, FoamParams, PoissonCompositeParams, generate
from .lattice import LatticeParams, SquareLattice, TriangularLattice, fit_lattice
from .metadata import tool_version
from .model import ModelParams, ParticleModel, build_model
from .notch import Crack, EdgeNotch, MaskNotch
from .phase_field import PhaseField
from .pipeline import RunResult, build_metadata, phases_from_image, run, write_outputs
from .preprocess import PreprocessParams
from .segment import SegmentParams
from .springs import SpringLaw, SpringTable

__version__ = tool_version()

__all__ = [
    "BoneParams",
    "ClampParams",
    "Config",
    "Crack",
    "EdgeNotch",
    "FoamParams",
    "GeneratorSource",
    "ImageSource",
    "Img2ParticleError",
    "LatticeParams",
    "MaskNotch",
    "ModelParams",
    "OutputPaths",
    "ParticleModel",
    "PhaseField",
    "PoissonCompositeParams",
    "PreprocessParams",
    "RunResult",
    "SegmentParams",
    "SpringLaw",
    "SpringTable",
    "SquareLattice",
    "TriangularLattice",
    "build_metadata",
    "build_model",
    "config_from_mapping",
    "fit_lattice",
    "generate",
    "load_config",
    "phases_from_image",
    "run",
    "write_outputs",
]
