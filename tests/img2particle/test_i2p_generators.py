"""Generators: reproducible for a seed, on target for the requested area fraction or porosity."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from img2particle.errors import ParameterError
from img2particle.generators import GENERATORS, generate
from img2particle.generators.seeds import STYLES, seed_points

SMALL = {
    "poisson-composite": {"lx": 240, "ly": 200, "radius": 12, "area_fraction": 0.3},
    "foam": {"lx": 160, "ly": 120, "n_cells": 30, "porosity": 0.6},
    "bone": {"lx": 320, "ly": 240, "shell_thickness": 16, "foam_depth": 30, "foam_cells": 30, "strut_width": 6},
}


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_same_seed_same_output(name: str) -> None:
    a = generate(name, {**SMALL[name], "seed": 11})
    b = generate(name, {**SMALL[name], "seed": 11})
    c = generate(name, {**SMALL[name], "seed": 12})
    np.testing.assert_array_equal(a.field.labels, b.field.labels)
    assert a.info == b.info
    assert not np.array_equal(a.field.labels, c.field.labels)


@pytest.mark.parametrize("style", STYLES)
def test_foam_styles_same_seed(style: str) -> None:
    params = {**SMALL["foam"], "style": style, "seed": 5}
    np.testing.assert_array_equal(generate("foam", params).field.labels, generate("foam", params).field.labels)


@pytest.mark.parametrize("fraction", [0.1, 0.3, 0.45])
@pytest.mark.parametrize("seed", [0, 1])
def test_poisson_composite_area_fraction(fraction: float, seed: int) -> None:
    """Within half an inclusion's area (the granularity of adding one inclusion)."""
    params = {"lx": 400, "ly": 300, "radius": 15, "area_fraction": fraction, "seed": seed}
    g = generate("poisson-composite", params)
    labels = g.field.labels
    achieved = np.count_nonzero(labels == 2) / labels.size
    tolerance = math.pi * 15**2 / (400 * 300) / 2.0
    assert abs(achieved - fraction) <= tolerance
    assert g.info["area_fraction"] == pytest.approx(achieved, abs=1e-15)


def test_poisson_composite_inclusions_are_separate_discs() -> None:
    g = generate("poisson-composite", {"lx": 400, "ly": 300, "radius": 15, "area_fraction": 0.3, "gap": 2.0, "seed": 4})
    regions, count = ndimage.label(g.field.labels == 2)
    assert count == g.info["inclusions"]  # a gap keeps every inclusion its own region
    sizes = np.bincount(regions.ravel())[1:]
    assert sizes.max() <= math.pi * 15**2 * 1.05  # a disc of radius 15 at most (pixel rounding)


def test_poisson_composite_void_inclusions() -> None:
    g = generate("poisson-composite", {"lx": 200, "ly": 200, "radius": 10, "area_fraction": 0.2, "inclusion_phase": 0})
    assert g.field.n_phases == 1
    assert set(np.unique(g.field.labels)) == {0, 1}


def test_poisson_composite_out_of_reach() -> None:
    with pytest.raises(ParameterError, match="out of reach"):
        generate("poisson-composite", {"lx": 200, "ly": 200, "radius": 20, "area_fraction": 0.85})


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("porosity", [0.3, 0.7])
def test_foam_porosity_is_exact(style: str, porosity: float) -> None:
    g = generate("foam", {**SMALL["foam"], "style": style, "porosity": porosity, "seed": 2})
    labels = g.field.labels
    pores = np.count_nonzero(labels == 0)
    assert abs(pores - porosity * labels.size) <= 0.5  # the order statistic hits it to a pixel
    # walls are connected networks, not specks: the largest wall component dominates
    walls, count = ndimage.label(labels == 1, structure=np.ones((3, 3)))
    assert np.bincount(walls.ravel())[1:].max() > 0.9 * np.count_nonzero(labels == 1)


def test_seed_styles() -> None:
    rng = np.random.default_rng(0)
    for style in STYLES:
        points = seed_points(style, 50, 100.0, 80.0, rng)
        assert points.shape[1] == 2 and points.shape[0] >= 40
        centre = (points.min(axis=0) + points.max(axis=0)) / 2.0
        if style in ("square", "hexagonal", "fibonacci"):
            np.testing.assert_allclose(centre, [50.0, 40.0], atol=1e-9 if style != "fibonacci" else 30.0)
    fib = seed_points("fibonacci", 200, 100.0, 100.0, rng)
    radius = np.hypot(fib[:, 0] - 50.0, fib[:, 1] - 50.0)
    assert np.all(np.diff(radius) > 0)  # the spiral winds outwards


def test_bone_parts() -> None:
    """Dense shell from the x ends inwards, a foam lining inside it, a mostly hollow core."""
    g = generate("bone", {**SMALL["bone"], "seed": 3})  # 320 x 240, a = 160, b = 100.8, shell 16, foam 30
    labels = g.field.labels
    h, w = labels.shape
    assert np.all(labels[h // 2, 1:15] == 1) and np.all(labels[h // 2, w - 15 : w - 1] == 1)
    assert np.all(labels[:5, :] == 0) and np.all(labels[:, :1][: h // 4] == 0)  # void outside the shell
    yy, xx = np.mgrid[0:h, 0:w]
    r = np.hypot((xx + 0.5 - 160.0) / 160.0, (yy + 0.5 - 120.0) / 100.8)
    lining = (r < 1 - 16 / 160) & (r > 1 - 46 / 100.8)
    core = r < 1 - 50 / 100.8
    assert np.count_nonzero(labels[lining] == 2) > 0.2 * lining.sum()  # foam walls
    assert np.count_nonzero(labels[core] == 2) == 0  # no foam in the hollow
    assert np.count_nonzero(labels[core] == 0) > 0.6 * core.sum()  # hollow apart from struts
    assert np.count_nonzero(labels[core] == 1) > 0  # struts cross it
    frac = np.bincount(labels.ravel(), minlength=3) / labels.size
    assert g.info["fractions"] == pytest.approx(list(frac), abs=1e-15)


@pytest.mark.parametrize(
    "name, params, message",
    [
        ("poisson-composite", {"area_fraction": 1.5}, "area_fraction"),
        ("poisson-composite", {"radius": 0}, "radius"),
        ("poisson-composite", {"lx": -5}, "lx"),
        ("foam", {"porosity": 1.0}, "porosity"),
        ("foam", {"style": "spiral"}, "style"),
        ("foam", {"n_cells": 1}, "n_cells"),
        ("bone", {"shell_thickness": 500}, "shell_thickness"),
        ("bone", {"colour": 3}, "unknown key"),
        ("nope", {}, "unknown generator"),
    ],
)
def test_bad_generator_parameters(name: str, params: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        generate(name, params)


def test_string_parameters_from_the_command_line() -> None:
    a = generate("foam", {"lx": "160", "ly": "120", "n_cells": "30", "porosity": "0.6", "seed": "3"})
    b = generate("foam", {"lx": 160.0, "ly": 120.0, "n_cells": 30, "porosity": 0.6, "seed": 3})
    np.testing.assert_array_equal(a.field.labels, b.field.labels)
