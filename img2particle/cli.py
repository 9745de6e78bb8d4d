"""Command line: ``img2particle IMAGE -o model.data [options]``.

Options mirror the config file (``--config``); options given on the command line override it.
Exit codes: 0 success, 1 usage error, 2 input error (bad image, parameter, notch, empty model),
4 I/O error. Errors are one line on stderr: ``img2particle: error: SOURCE: problem``.
"""

from __future__ import annotations

import argparse
import logging
import sys
from typing import Any, NoReturn, Sequence

from .config import config_from_mapping, load_yaml
from .errors import EXIT_OK, EXIT_USAGE, Img2ParticleError, ParameterError
from .generators import GENERATORS
from .metadata import to_jsonable, tool_version
from .notch import parse_notch_spec
from .pipeline import run
from .segment import METHODS

PROG = "img2particle"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Turn an image (or a generated microstructure) into a typed, bonded, notched lattice "
        "spring model: a LAMMPS data file (atom_style bond) plus a springs sidecar and metadata JSON.",
        epilog="Phases are numbered by increasing gray level (phase 1 = darkest; --phase-order bright-first "
        "reverses it). Clamp types follow the phases: "
        "P+1 = left (bottom) margin, P+2 = right (top) margin. Exit codes: 0 ok, 1 usage, 2 bad input, "
        "4 I/O error; on error nothing is written. See docs/img2particle.md.",
    )
    p.add_argument("image", nargs="?", help="input image (PNG, JPEG, TIFF 8/16-bit, BMP)")
    p.add_argument("-o", "--output", help="output data file, e.g. model.data")
    p.add_argument("--config", help="YAML/JSON config; command-line options override it")
    p.add_argument("--version", action="version", version=f"%(prog)s {tool_version()}")
    p.add_argument("-v", "--verbose", action="store_true", help="log stage timings")
    p.add_argument("-q", "--quiet", action="store_true", help="only errors")

    g = p.add_argument_group("outputs")
    g.add_argument("--springs-out", help="springs sidecar JSON (default: <output stem>.springs.json)")
    g.add_argument("--metadata-out", help="metadata JSON (default: <output stem>.meta.json)")
    g.add_argument("--preview-dir", help="write a PNG preview of every stage into this folder")
    g.add_argument("--phase-image", help="write the phase labels (0 void, 1..P) as a PNG")
    g.add_argument("--no-sync", action="store_true", help="do not fsync outputs before renaming them")

    g = p.add_argument_group("geometry")
    g.add_argument("--pixel-size", type=float, help="model units per pixel (default 1)")
    g.add_argument("--size", type=float, nargs=2, metavar=("LX", "LY"), help="model size (default: pixels x pixel size)")

    g = p.add_argument_group("preprocessing")
    g.add_argument("--crop", type=int, nargs=4, metavar=("X", "Y", "W", "H"), help="crop in pixels (y down)")
    g.add_argument("--resize", type=int, nargs=2, metavar=("W", "H"), help="resample to W x H pixels")
    g.add_argument("--denoise", choices=("none", "gaussian", "median"))
    g.add_argument("--denoise-size", type=int, help="odd kernel size (default 3)")
    g.add_argument("--normalize", choices=("none", "minmax", "equalize", "clahe"))
    g.add_argument("--invert", action="store_true", default=None, help="invert gray levels")

    g = p.add_argument_group("segmentation")
    g.add_argument("-t", "--phases", type=int, help="number of phases (default 2)")
    g.add_argument("--segment", choices=METHODS, help="segmentation method (default otsu)")
    g.add_argument(
        "--phase-order",
        choices=("dark-first", "bright-first"),
        help="phase 1 = darkest (default) or brightest gray level (the original Img2Particle's bins)",
    )
    g.add_argument("--min-island", type=int, help="merge islands smaller than this many pixels")
    g.add_argument("--void-phase", type=int, action="append", help="segmented phase that becomes void (repeatable)")
    g.add_argument("--seed", type=int, help="seed for k-means and generators (default 0)")

    g = p.add_argument_group("lattice")
    g.add_argument("--lattice", choices=("triangular", "square"))
    g.add_argument("-s", "--spacing", type=float, help="particle spacing (default 10)")
    g.add_argument("--shells", type=int, help="neighbour shells with springs (square: 1 or 2)")
    g.add_argument("--clamp-axis", choices=("x", "y", "none"), help="loading axis of the clamps (default x)")
    g.add_argument("--clamp-width", type=float, help="clamp margin width in spacings (default 2)")

    g = p.add_argument_group("notches and springs")
    g.add_argument(
        "--notch",
        action="append",
        metavar="SPEC",
        help="edge:bottom,depth=D,width=W[,position=P] | crack:length=L[,width=W,angle=A,x=X,y=Y] | mask:FILE (repeatable)",
    )
    g.add_argument("--springs", help="YAML/JSON spring table (default: the paper's Table 1 for phases 1, 2)")
    g.add_argument("--masses", help="comma-separated mass per phase (default 1)")
    g.add_argument("--clamp-mass", type=float)
    g.add_argument("--thickness", type=float, help="z thickness of the 2D slab (default 1)")
    g.add_argument("--drop-floating", action="store_true", default=None, help="remove clusters no clamp holds")

    g = p.add_argument_group("generators")
    g.add_argument("--generator", choices=sorted(GENERATORS), help="generate the microstructure instead of reading IMAGE")
    g.add_argument("--gen", action="append", metavar="KEY=VALUE", help="generator parameter (repeatable)")
    return p


def _set(section: dict[str, Any], key: str, value: Any) -> None:
    if value is not None:
        section[key] = value


def mapping_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Config mapping: the --config file (if any) overridden by the command-line options."""
    data: dict[str, Any] = load_yaml(args.config) if args.config else {}
    sections = ("output", "preprocess", "segment", "lattice", "clamps", "model")
    for name in sections:
        value = data.get(name)
        if name == "output" and isinstance(value, str):
            value = {"data": value}
        data[name] = dict(value) if isinstance(value, dict) else {}
    if args.image is not None and args.generator is not None:
        raise ParameterError("give either IMAGE or --generator, not both")
    if args.image is not None:
        data.pop("generator", None)
        image = data.get("image")
        data["image"] = dict(image) if isinstance(image, dict) else {}
        data["image"]["path"] = args.image
    if args.generator is not None:
        data.pop("image", None)
        data["generator"] = {"name": args.generator}
    if "image" in data and not isinstance(data["image"], dict):
        data["image"] = {"path": data["image"]}
    if "image" in data:
        _set(data["image"], "pixel_size", args.pixel_size)
        _set(data["image"], "size", args.size)
    if "generator" in data:
        gen = data["generator"] = dict(data["generator"])
        for item in args.gen or []:
            key, eq, value = item.partition("=")
            if not eq:
                raise ParameterError(f"--gen {item!r}: expected KEY=VALUE")
            gen[key.strip()] = value.strip()
        if args.size is not None:
            gen["lx"], gen["ly"] = args.size
        _set(gen, "pixel_size", args.pixel_size)
        _set(gen, "seed", args.seed)
    elif args.gen:
        raise ParameterError("--gen needs --generator")
    out = data["output"]
    _set(out, "data", args.output)
    _set(out, "springs", args.springs_out)
    _set(out, "metadata", args.metadata_out)
    _set(out, "previews", args.preview_dir)
    _set(out, "phase_image", args.phase_image)
    if "data" not in out:
        raise ParameterError("no output: give -o model.data")
    pre = data["preprocess"]
    for key in ("crop", "resize", "denoise", "denoise_size", "normalize", "invert"):
        _set(pre, key, getattr(args, key))
    seg = data["segment"]
    _set(seg, "n_phases", args.phases)
    _set(seg, "method", args.segment)
    _set(seg, "order", args.phase_order)
    _set(seg, "min_island_area", args.min_island)
    _set(seg, "void_phases", args.void_phase)
    _set(seg, "seed", args.seed)
    lat = data["lattice"]
    _set(lat, "kind", args.lattice)
    _set(lat, "spacing", args.spacing)
    _set(lat, "shells", args.shells)
    clamps = data["clamps"]
    _set(clamps, "axis", args.clamp_axis)
    _set(clamps, "width", args.clamp_width)
    model = data["model"]
    _set(model, "masses", args.masses)
    _set(model, "clamp_mass", args.clamp_mass)
    _set(model, "thickness", args.thickness)
    _set(model, "drop_floating", args.drop_floating)
    if args.notch:
        data["notches"] = [_notch_mapping(spec) for spec in args.notch]
    if args.springs:
        table = load_yaml(args.springs)
        if "springs" not in table:
            raise ParameterError("spring table needs a 'springs' list", args.springs)
        data["springs"] = table["springs"]
    return data


def _notch_mapping(spec: str) -> dict[str, Any]:
    mapping: dict[str, Any] = to_jsonable(parse_notch_spec(spec))
    return mapping


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.ERROR if args.quiet else (logging.INFO if args.verbose else logging.WARNING)
    logging.basicConfig(level=level, format=f"{PROG}: %(levelname)s: %(message)s", stream=sys.stderr)
    try:
        if args.image is None and args.generator is None and not args.config:
            parser.error("give an IMAGE, --generator NAME or --config FILE")
        data = mapping_from_args(args)
        config = config_from_mapping(data)
        result = run(config, durable=not args.no_sync)
    except Img2ParticleError as exc:
        if exc.source is None:  # a parameter, not a file: name the config file or the command line
            exc.with_source(args.config or "command line")
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; no output written", file=sys.stderr)
        return 130
    if not args.quiet:
        m = result.model
        out = result.outputs
        print(f"{out.data}: {m.n_atoms} particles, {m.n_bonds} springs, {len(m.atom_types)} atom types, "
              f"{len(m.bond_types)} bond types; {out.springs}; {out.metadata}", file=sys.stderr)
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
