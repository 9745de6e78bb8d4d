"""The springs sidecar (``model.springs.json``): what each atom and bond type of the data file is.

The engine script reads it to issue ``bond T leb K R0 RC`` per bond type and ``fix TYPE ...``
per clamp type; see docs/img2particle.md for the layout.
"""

from __future__ import annotations

import json
import os
from typing import Any

from .clamps import ClampParams
from .model import ParticleModel

FORMAT = "img2particle-springs/1"


def springs_document(model: ParticleModel, clamps: ClampParams, data_file: str | os.PathLike[str]) -> dict[str, Any]:
    atom_counts = model.atom_counts()
    bond_counts = model.bond_counts()
    clamp_types = [t for t in model.atom_types if t.role != "phase"]
    return {
        "format": FORMAT,
        "data_file": os.path.basename(os.fspath(data_file)),
        "bond_style": "leb",
        "n_phases": model.n_phases,
        "spring_typing": "unordered pair of the end particles' phases (clamp particles keep their phase), "
        "type = (shell - 1) * P(P+1)/2 + pair_index(a, b) + 1, pairs (1,1), (1,2), ..., (1,P), (2,2), ...",
        "atom_types": [
            {"type": t.type, "role": t.role, "phase": t.phase, "mass": t.mass, "count": atom_counts[t.type]}
            for t in model.atom_types
        ],
        "bond_types": [
            {
                "type": b.type,
                "phases": list(b.phases),
                "shell": b.shell,
                "K": b.K,
                "R0": b.R0,
                "RC": b.RC,
                "count": bond_counts[b.type],
            }
            for b in model.bond_types
        ],
        "clamps": None
        if not clamp_types
        else {
            "axis": clamps.axis,
            "width_in_spacings": clamps.width,
            "lower_type": clamp_types[0].type,
            "upper_type": clamp_types[1].type,
        },
    }


def dumps(document: dict[str, Any]) -> bytes:
    """Deterministic JSON (floats via repr, so round-trip exact)."""
    return (json.dumps(document, indent=2, allow_nan=False) + "\n").encode("utf-8")
