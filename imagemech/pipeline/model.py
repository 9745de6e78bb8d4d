"""From a scene config to a particle model: segmentation, img2particle lattice, oscillator.

The image path is split in two rules so that each stage has its own outputs and figure:
``segment`` (read, preprocess, segment: img2particle's :func:`phases_from_image`) writes the phase
labels as a PNG, and ``lattice`` reads that PNG as a label image (segment method ``labels``, same
physical size) to build the lattice, clamps, notches and springs. Generated microstructures go
straight to ``lattice``. The oscillator of the paper's Fig. 3 is two particles written directly.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, Mapping, Sequence

import cv2
import numpy as np

log = logging.getLogger(__name__)

# img2particle model keys the scene's ``model`` section passes through
_MODEL_KEYS = ("masses", "clamp_mass", "thickness", "drop_floating")
# phase 1 dark blue, phase 2 light blue (the paper's stiff and soft), then other colours; clamps red
_PHASE_COLOURS = ("#1f3f8f", "#7fb3e6", "C2", "C1", "C4", "C5", "C6", "C8")


def _springs_for_i2p(springs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The scene's spring list in img2particle's layout (no ``style``, no null values)."""
    out = []
    for sp in springs:
        out.append({k: v for k, v in sp.items() if k != "style" and v is not None})
    return out


def i2p_mapping(scene: Mapping[str, Any], data: str, *, labels: str | None = None,
                segment_info: Mapping[str, Any] | None = None, phase_image: str | None = None) -> dict[str, Any]:
    """The img2particle config mapping of a lattice scene (see docs/img2particle.md).

    ``labels`` (with ``segment_info``) is the phase-label PNG of an image scene; otherwise the
    scene's generator is used.
    """
    m: dict[str, Any] = {
        "lattice": dict(scene["lattice"]),
        "clamps": {"axis": scene["loading"]["axis"], "width": scene["clamps"]["width"]},
        "notches": [dict(n) for n in scene["notches"]],
        "model": {k: scene["model"][k] for k in _MODEL_KEYS if k in scene["model"]},
        "output": {"data": data, "phase_image": phase_image},
    }
    if scene["springs"]:
        m["springs"] = _springs_for_i2p(scene["springs"])
    if labels is not None:
        if segment_info is None:
            raise ValueError("a label image needs its segment info (extent, number of phases)")
        m["image"] = {"path": labels, "size": list(segment_info["extent"])}
        m["segment"] = {"method": "labels", "n_phases": int(segment_info["n_phases"])}
    elif "generator" in scene:
        m["generator"] = {"name": scene["generator"]["name"], **scene["generator"]["params"]}
    else:
        raise ValueError("an image scene needs its segmented labels")
    return m


def _image_source(scene: Mapping[str, Any], image: str) -> dict[str, Any]:
    img = scene["image"]
    src: dict[str, Any] = {"path": image, "pixel_size": img["pixel_size"]}
    if img["size"] is not None:
        src["size"] = list(img["size"])
    return src


def segment_step(scene: Mapping[str, Any], image: str, labels: str, figure: str, info: str) -> None:
    """Rule ``segment``: preprocess and segment ``image``; write labels PNG, figure, info JSON."""
    import img2particle as i2p

    cfg = i2p.config_from_mapping({"image": _image_source(scene, image), "preprocess": dict(scene["preprocess"]),
                                   "segment": dict(scene["segment"]), "output": {"data": "unused.data"}})
    field, source_info = i2p.phases_from_image(cfg.source, cfg.preprocess, cfg.segment)
    Path(labels).parent.mkdir(parents=True, exist_ok=True)
    ok, buf = cv2.imencode(".png", field.labels)
    if not ok:
        raise OSError(f"{labels}: PNG encoding failed")
    Path(labels).write_bytes(buf.tobytes())
    counts = np.bincount(field.labels.ravel(), minlength=field.n_phases + 1)
    doc = {"extent": list(field.extent), "n_phases": int(field.n_phases), "shape": list(field.labels.shape),
           "fractions": (counts / counts.sum()).tolist(), "source": source_info}
    Path(info).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
    segmentation_figure(image, field.labels, field.n_phases, figure)
    log.info("%s: %d phases, label fractions %s", image, field.n_phases, np.round(doc["fractions"], 3).tolist())


def segmentation_figure(image: str, labels: np.ndarray, n_phases: int, path: str) -> None:
    """The input picture beside its phase labels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gray = cv2.imread(image, cv2.IMREAD_GRAYSCALE)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    axes[0].imshow(gray, cmap="gray", vmin=0, vmax=255)
    axes[0].set_title("input image")
    im = axes[1].imshow(labels, cmap="viridis", vmin=0, vmax=max(n_phases, 1), interpolation="nearest")
    axes[1].set_title(f"segmentation: 0 = void, 1..{n_phases} = phases")
    fig.colorbar(im, ax=axes[1], shrink=0.8, ticks=range(n_phases + 1))
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _optional(value: Any) -> str | None:
    """A named Snakemake input that may be an empty list."""
    if value is None or (not isinstance(value, str) and len(value) == 0):
        return None
    return str(value if isinstance(value, str) else value[0])


def lattice_step(scene: Mapping[str, Any], data: str, springs: str, meta: str, phases: str, figure: str,
                 labels: Any = None, segment_info: Any = None) -> None:
    """Rule ``lattice``: img2particle from the generator or the segmented labels."""
    import img2particle as i2p

    labels_path, info_path = _optional(labels), _optional(segment_info)
    info = json.loads(Path(info_path).read_text(encoding="utf-8")) if info_path else None
    mapping = i2p_mapping(scene, data, labels=labels_path, segment_info=info, phase_image=phases)
    mapping["output"].update({"springs": springs, "metadata": meta})
    result = i2p.run(i2p.config_from_mapping(mapping), durable=False)
    log.info("%s: %d particles, %d springs", data, result.model.n_atoms, result.model.n_bonds)
    model_figure(data, springs, figure)


def model_figure(data: str, springs: str, path: str) -> None:
    """The particle model: particles coloured by type, clamps in red (cf. the paper's Fig. 4A)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imagemech.io.datafile import read_data

    d = read_data(data)
    side = json.loads(Path(springs).read_text(encoding="utf-8"))
    roles = {t["type"]: t for t in side["atom_types"]}
    fig, ax = plt.subplots(figsize=(8, 8 * np.ptp(d.x[:, 1]) / max(np.ptp(d.x[:, 0]), 1e-12) + 0.8))
    size = max(0.2, min(6.0, 2.0e4 / max(d.natoms, 1)))
    for t in sorted(set(d.types.tolist())):
        sel = d.types == t
        role = roles.get(t, {}).get("role", "phase")
        label = f"type {t}: " + (f"phase {roles[t]['phase']}" if role == "phase" else role)
        phase = roles.get(t, {}).get("phase") or 1
        color = "C3" if role.startswith("clamp") else _PHASE_COLOURS[(int(phase) - 1) % len(_PHASE_COLOURS)]
        ax.scatter(d.x[sel, 0], d.x[sel, 1], s=size, c=color, label=f"{label} ({int(sel.sum())})", linewidths=0)
    ax.set_aspect("equal")
    ax.legend(fontsize=7, markerscale=4, loc="upper right")
    ax.set_title(f"{d.natoms} particles, {d.nbonds} springs", fontsize=9)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


# --- the oscillator (paper Fig. 3) --------------------------------------------------------------

def oscillator_data(osc: Mapping[str, Any]) -> str:
    """LAMMPS data file of the oscillator: type 1 free at x0, type 2 fixed at 0, one spring."""
    x0, r0, m = float(osc["x0"]), float(osc["r0"]), float(osc["mass"])
    half = 2.0 * max(abs(x0), r0) + r0
    return "\n".join([
        "two-particle harmonic oscillator (paper Fig. 3), written by imagemech.pipeline", "",
        "2 atoms", "1 bonds", "2 atom types", "1 bond types", "",
        f"{-half!r} {half!r} xlo xhi", f"{-half!r} {half!r} ylo yhi", "-0.5 0.5 zlo zhi", "",
        "Masses", "", f"1 {m!r}", f"2 {m!r}", "",
        "Atoms # bond", "", "1 1 2 0.0 0.0 0.0", f"2 1 1 {x0!r} 0.0 0.0", "",
        "Bonds", "", "1 1 1 2", "",
    ])


def oscillator_step(scene: Mapping[str, Any], data: str) -> None:
    """Rule ``oscillator_model``: the two-particle data file."""
    Path(data).parent.mkdir(parents=True, exist_ok=True)
    Path(data).write_text(oscillator_data(scene["oscillator"]), encoding="utf-8")
