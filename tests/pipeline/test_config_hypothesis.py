"""Property tests (hypothesis) of the workflow config: the shipped configs with one random change
(a key's value replaced by a value of any type, a key removed, an unknown key added) are either
accepted by validation, the cross-key checks and the plan, or refused with one ConfigError line
that starts with a key path of the config; never another exception. Random sweep grids over the
sweep base expand to one scene per grid point, each carrying its point's values.

The example counts go to the faults table of docs/faults.md (``fault_tally``); the examples are
derandomized so that the counts are the same in every run.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Iterator
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fault_tally import run_counted
from pipeline_support import CONFIGS
from imagemech.pipeline import config as pc

BASES = {name: yaml.safe_load(path.read_text(encoding="utf-8")) for name, path in CONFIGS.items()}
SETTINGS = settings(max_examples=120, derandomize=True, database=None, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module", autouse=True)
def schema_parsed_once() -> Iterator[None]:
    """snakemake.utils.validate parses the schema YAML (pure Python) on every call: 90% of a
    validation. The schema does not change during the tests, so parse it once."""
    import snakemake.utils

    load = snakemake.utils._load_configfile
    cache: dict[str, Any] = {}

    def cached(source: Any, filetype: str = "Config") -> Any:
        if str(source) not in cache:
            cache[str(source)] = load(source, filetype=filetype)
        return copy.deepcopy(cache[str(source)])

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(snakemake.utils, "_load_configfile", cached)
        yield
KeyPath = tuple[str | int, ...]


def key_paths(tree: Any, prefix: KeyPath = ()) -> Iterator[KeyPath]:
    """Every key (mapping key or list index) of ``tree``, parents before children."""
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else ()
    for key, value in items:
        yield (*prefix, key)
        yield from key_paths(value, (*prefix, key))


def parent_of(tree: Any, path: KeyPath) -> Any:
    for key in path[:-1]:
        tree = tree[key]
    return tree


ANY_VALUE = st.one_of(
    st.none(), st.booleans(), st.integers(-10**9, 10**9), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6), st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


@st.composite
def changed_configs(draw: st.DrawFn) -> tuple[dict[str, Any], str]:
    """A shipped config with one change, and what the change was."""
    name = draw(st.sampled_from(sorted(BASES)))
    cfg = copy.deepcopy(BASES[name])
    path = draw(st.sampled_from(list(key_paths(cfg))))
    parent, key = parent_of(cfg, path), path[-1]
    how = draw(st.sampled_from(["replace", "remove", "add"]))
    if how == "replace":
        parent[key] = draw(ANY_VALUE)
    elif how == "remove":
        del parent[key]
    elif isinstance(parent[key], dict):
        parent[key][draw(st.text("abcdefghij_", min_size=1, max_size=6))] = draw(ANY_VALUE)
    else:
        parent[key] = draw(ANY_VALUE)
        how = "replace"
    return cfg, f"{name}: {how} {pc.key_path(path)}"


def names_a_key(message: str, cfg: dict[str, Any], changed: str) -> bool:
    """The message's leading key path is one of the config's as the user wrote it (after the
    change; a sweep's grid key, never an expanded sweep scene), the changed key itself (a removed
    one), or <config>."""
    head = message.split(": ", 1)[0]
    return head in {pc.key_path(p) for p in key_paths(cfg)} | {"<config>", changed.rsplit(" ", 1)[-1]}


CATEGORY = "property: config schema"  # the row of the faults table


def test_changed_configs_are_accepted_or_refused_naming_a_key(record_property) -> None:
    examples = 0

    @SETTINGS
    @given(changed_configs())
    def prop(case: tuple[dict[str, Any], str]) -> None:
        nonlocal examples
        examples += 1
        cfg, changed = case
        try:
            plan = pc.make_plan(pc.validate(cfg))
        except pc.ConfigError as exc:
            message = str(exc)
            assert "\n" not in message, message
            assert names_a_key(message, cfg, changed), f"{changed}: {message}"
        else:
            assert plan.scenes  # accepted: a plan with scenes to run

    run_counted(prop, record_property, CATEGORY, "the shipped configs with one key replaced by a value of any "
                "type, removed, or joined by an unknown key", lambda: examples)


AXES = {  # sweep axis label -> (path in the sweep base, valid values)
    "af": ("generator.params.area_fraction", [0.05, 0.1, 0.2, 0.3, 0.4]),
    "ks": ("springs.1.K", [1.0e-6, 1.0e-5, 1.0e-4]),
    "seed": ("generator.params.seed", [0, 1, 2, 3, 7]),
    "dt": ("dt", [0.25, 0.5, 1.0]),
    "rate": ("loading.strain_rate", [1.0e-6, 2.0e-6, 5.0e-6]),
}


@st.composite
def grids(draw: st.DrawFn) -> dict[str, Any]:
    labels = draw(st.lists(st.sampled_from(sorted(AXES)), min_size=1, max_size=3, unique=True))
    return {label: {"path": AXES[label][0],
                    "values": draw(st.lists(st.sampled_from(AXES[label][1]), min_size=1, max_size=3, unique=True))}
            for label in labels}


def test_sweep_grids_expand_to_one_scene_per_point(record_property) -> None:
    examples = 0

    @settings(SETTINGS, max_examples=40)
    @given(grids())
    def prop(grid: dict[str, Any]) -> None:
        nonlocal examples
        examples += 1
        cfg = copy.deepcopy(BASES["sweep"])
        cfg["sweep"]["grid"] = grid
        plan = pc.make_plan(pc.validate(cfg))
        assert len(plan.sweep) == math.prod(len(a["values"]) for a in grid.values())
        assert len({p.scene for p in plan.sweep}) == len(plan.sweep)
        combos = {tuple(p.values[label] for label in grid) for p in plan.sweep}
        assert combos == set(itertools.product(*(a["values"] for a in grid.values())))
        for point in plan.sweep:
            scene = plan.scenes[point.scene]
            for label, value in point.values.items():
                node: Any = scene
                for part in AXES[label][0].split("."):
                    node = node[int(part)] if isinstance(node, list) else node[part]
                assert node == value

    run_counted(prop, record_property, CATEGORY, "random sweep grids (1-3 axes) over the sweep base", lambda: examples)


@pytest.mark.parametrize("name", sorted(BASES))
def test_validation_is_a_fixed_point(name: str) -> None:
    once = pc.validate(copy.deepcopy(BASES[name]))
    assert pc.validate(copy.deepcopy(once)) == once
