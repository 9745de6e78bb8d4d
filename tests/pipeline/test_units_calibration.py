"""Physical units of a scene (imagemech.pipeline.units): the spring calibration against its
formulas, the config errors, and a calibrated homogeneous strip through the properties step,
whose modulus comes back in MPa."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from pipeline_support import CONFIGS
from imagemech.analysis.properties import MaterialProperties, properties_table
from imagemech.pipeline import config as pc
from imagemech.pipeline import curves, images, model, report, runs, scenes, units

E_GPA, STRENGTH_MPA, G_J_M2 = 20.0, 400.0, 300.0


def validated() -> dict:
    return pc.validate(yaml.safe_load(CONFIGS["config"].read_text(encoding="utf-8")))


def calibrated(cfg: dict, phases: dict, name: str = "elastic", **extra) -> dict:
    """``cfg`` with scene ``name`` calibrated (its model-unit springs removed)."""
    s = cfg["scenes"][name]
    s["springs"] = []
    s["units"] = {"length_um": 1.0, "thickness_um": 2.0, "phases": phases, **extra}
    return cfg


# --- the calibration's formulas ---------------------------------------------------------------------

def test_modulus_and_strength_give_k_and_the_breaking_strain():
    u = {"length_um": 1.0, "thickness_um": 2.0,
         "phases": {1: {"youngs_modulus_GPa": E_GPA, "tensile_strength_MPa": STRENGTH_MPA},
                    2: {"youngs_modulus_GPa": E_GPA / 4, "tensile_strength_MPa": STRENGTH_MPA / 2}}}
    laws = units.phase_laws(u, 10.0, "x")
    assert laws[1].K == units.REFERENCE_K and laws[2].K == pytest.approx(units.REFERENCE_K / 4)
    assert laws[1].epsc == pytest.approx(STRENGTH_MPA / (E_GPA * 1e3))  # sigma_t / E = 0.02
    assert laws[2].epsc == pytest.approx(0.04)
    # along y the diagonals take 2/3 of the strain: eps_c = 2 sigma_t / (3 E)
    assert units.phase_laws(u, 10.0, "y")[1].epsc == pytest.approx(2 / 3 * 0.02)
    # E = 2 K / (sqrt 3 t): the model modulus times the stress scale is the input modulus
    cal = units.calibration(u)
    assert 2 * laws[1].K / math.sqrt(3) * cal.stress_MPa == pytest.approx(E_GPA * 1e3, rel=1e-12)
    assert 2 * laws[2].K / math.sqrt(3) * cal.stress_MPa == pytest.approx(E_GPA * 1e3 / 4, rel=1e-12)
    # the physical spring constant sqrt 3 E t / 2 is K model units of force / length
    k_phys = units.spring_constant_N_m(E_GPA, 2.0)
    assert k_phys == pytest.approx(math.sqrt(3) / 2 * 20e9 * 2e-6)
    # between phases: two half springs in series, the weaker strain
    mixed = units.pair_spring(laws[1], laws[2])
    assert mixed.K == pytest.approx(2 * 1e-3 * 2.5e-4 / (1e-3 + 2.5e-4)) and mixed.epsc == laws[1].epsc


@pytest.mark.parametrize("axis, per_spacing", [("y", 2.0), ("x", 4.0 / math.sqrt(3.0))])
def test_fracture_energy_is_the_energy_of_the_springs_a_straight_cut_crosses(axis, per_spacing):
    a_um, t_um = 10.0, 2.0
    eps = units.strain_from_fracture_energy(G_J_M2, E_GPA, a_um, axis)
    k = units.spring_constant_N_m(E_GPA, t_um)
    # n springs per spacing a, each K (RC - R0)^2 / 2 = K (a eps)^2 / 2, per crack area (length x t)
    energy = per_spacing / (a_um * 1e-6) * 0.5 * k * (a_um * 1e-6 * eps) ** 2 / (t_um * 1e-6)
    assert energy == pytest.approx(G_J_M2, rel=1e-12)
    closed = math.sqrt(2 * G_J_M2 / (math.sqrt(3) * E_GPA * 1e9 * a_um * 1e-6)) if axis == "y" else \
        math.sqrt(G_J_M2 / (E_GPA * 1e9 * a_um * 1e-6))
    assert eps == pytest.approx(closed, rel=1e-12)
    # the fracture-energy scale: G_model (energy per length) x stress scale x length
    u = {"length_um": 1.0, "thickness_um": t_um, "phases": {1: {"youngs_modulus_GPa": E_GPA,
                                                               "fracture_energy_J_m2": G_J_M2}}}
    law, cal = units.phase_laws(u, a_um, axis)[1], units.calibration(u)
    g_model = per_spacing / a_um * 0.5 * law.K * (a_um * law.epsc) ** 2
    assert g_model * cal.fracture_energy_J_m2 == pytest.approx(G_J_M2, rel=1e-12)


def test_the_plan_writes_the_calibrated_springs_and_notes_the_poissons_ratio(caplog):
    cfg = calibrated(validated(), {1: {"youngs_modulus_GPa": E_GPA, "tensile_strength_MPa": STRENGTH_MPA,
                                       "poissons_ratio": 0.2}})
    with caplog.at_level("WARNING"):
        plan = pc.make_plan(pc.validate(cfg))
    assert plan.scenes["elastic"]["springs"] == [{"phases": [1, 1], "K": 1e-3, "R0": None, "RC": None,
                                                  "epsc": pytest.approx(0.02), "shell": 1, "style": "leb"}]
    note = [n for n in plan.notes if "poissons_ratio" in n]
    assert note and note[0].startswith("scenes.elastic.units.phases.1.poissons_ratio: 0.2 is not honoured")
    assert "1/3" in caplog.text
    assert report.plan_for_report(plan)["notes"] == list(plan.notes)  # shown in the report's head


def test_an_explicit_spring_between_two_phases_wins():
    cfg = validated()
    s = cfg["scenes"]["composite"]
    s["units"] = {"length_um": 1.0, "thickness_um": 1.0,
                  "phases": {1: {"youngs_modulus_GPa": E_GPA, "tensile_strength_MPa": STRENGTH_MPA},
                             2: {"youngs_modulus_GPa": 1.0, "fracture_energy_J_m2": 10.0}}}
    s["springs"] = [{"phases": [1, 2], "K": 5e-5, "RC": 10.4}]
    springs = pc.make_plan(pc.validate(cfg)).scenes["composite"]["springs"]
    by_pair = {tuple(sp["phases"]): sp for sp in springs}
    assert set(by_pair) == {(1, 2), (1, 1), (2, 2)}
    assert by_pair[(1, 2)]["K"] == 5e-5 and by_pair[(1, 2)]["RC"] == 10.4
    assert by_pair[(2, 2)]["K"] == pytest.approx(1e-3 / 20)


# --- errors ------------------------------------------------------------------------------------------

PHASE = {"youngs_modulus_GPa": E_GPA, "tensile_strength_MPa": STRENGTH_MPA}


@pytest.mark.parametrize("change, message", [
    (lambda s: s["units"].pop("length_um"), "scenes.elastic.units: 'length_um' is a required property"),
    (lambda s: s["units"].update(pixel=1), "scenes.elastic.units: Additional properties are not allowed ('pixel'"),
    (lambda s: s["units"]["phases"][1].update(youngs_modulus_GPa=-1),
     "scenes.elastic.units.phases[1].youngs_modulus_GPa: -1 is less than or equal to the minimum of 0"),
    (lambda s: s["units"]["phases"][1].update(fracture_energy_J_m2=3),
     "scenes.elastic.units.phases.1: give exactly one of tensile_strength_MPa and fracture_energy_J_m2"),
    (lambda s: s["units"]["phases"][1].pop("tensile_strength_MPa"),
     "scenes.elastic.units.phases.1: give exactly one of tensile_strength_MPa and fracture_energy_J_m2"),
    (lambda s: s["units"]["phases"].update({0: dict(PHASE)}), "scenes.elastic.units.phases.0: a phase is a number"),
    (lambda s: s["units"]["phases"].update({"matrix": dict(PHASE)}),
     "scenes.elastic.units.phases.matrix: a phase is a number"),
    (lambda s: s["units"]["phases"][1].update(tensile_strength_MPa=3e4),
     "scenes.elastic.units.phases.1: a breaking strain of 1.5 (1 or more)"),
    (lambda s: s["springs"].append({"phases": [1, 1], "K": 1e-3, "RC": 11}),
     "scenes.elastic.springs[0]: phases [1, 1] are calibrated by units.phases.1; give the phase in one of the two"),
    (lambda s: s["lattice"].update(kind="square"), "scenes.elastic.units: calibrates a triangular lattice only"),
    (lambda s: s["lattice"].update(shells=2), "scenes.elastic.units: calibrates nearest-neighbour springs only"),
])
def test_bad_units_name_the_key(change, message):
    cfg = calibrated(validated(), {1: dict(PHASE)})
    change(cfg["scenes"]["elastic"])
    with pytest.raises(pc.ConfigError) as err:
        pc.make_plan(pc.validate(cfg))
    assert str(err.value).startswith(message), str(err.value)
    assert "\n" not in str(err.value)


def test_an_oscillator_has_no_units():
    cfg = validated()
    cfg["scenes"]["oscillator"]["units"] = {"length_um": 1.0, "thickness_um": 1.0, "phases": {1: dict(PHASE)}}
    with pytest.raises(pc.ConfigError, match=r"^scenes\.oscillator\.units: an oscillator scene has no units$"):
        pc.make_plan(pc.validate(cfg))


# --- reported units ----------------------------------------------------------------------------------

def _props() -> MaterialProperties:
    return MaterialProperties(1e-3, (0.0, 0.01), 0.999, 2e-5, 0.02, 3e-7, 0.03, 0.05,
                              fracture_energy_springs=0.04)


def test_without_units_the_table_says_model_units():
    df = properties_table(_props(), {"scene": "s"}).set_index("quantity")
    assert df.loc["youngs_modulus", "unit"] == "model units (energy/length^2)"
    assert df.loc["fracture_energy", "unit"] == "model units (energy/length)"
    assert "model_value" not in df.columns and df.loc["youngs_modulus", "value"] == 1e-3


def test_with_units_the_table_gives_mpa_and_j_per_m2_and_keeps_the_model_value():
    cal = units.calibration({"length_um": 2.0, "thickness_um": 1.0, "phases": {1: dict(PHASE)}})
    df = properties_table(_props(), {"scene": "s"}, units.physical_scales(cal.as_mapping())).set_index("quantity")
    assert df.loc["youngs_modulus", "unit"] == "MPa" and df.loc["toughness", "unit"] == "MJ/m^3"
    assert df.loc["fracture_energy", "unit"] == "J/m^2" and df.loc["fracture_energy_springs", "unit"] == "J/m^2"
    assert df.loc["youngs_modulus", "value"] == pytest.approx(1e-3 * cal.stress_MPa)
    assert df.loc["fracture_energy", "value"] == pytest.approx(0.05 * cal.stress_MPa * 2.0)
    assert df.loc["youngs_modulus", "model_value"] == 1e-3
    assert df.loc["youngs_modulus", "model_unit"] == "model units (energy/length^2)"
    assert df.loc["strain_at_peak", "unit"] == "1" and df.loc["strain_at_peak", "value"] == 0.02


# --- a calibrated strip through the workflow's functions and the engine ------------------------------

def test_a_calibrated_homogeneous_strip_gives_back_its_modulus_in_mpa(tmp_path, culsm_bin):
    """The strip of tests/pipeline/test_quasistatic.py (3000 x 40, spacing 10, four increments of
    5e-4, transverse-free grips, FTOL 1e-10), calibrated to E = 20 GPa: its modulus must come back
    as 20,000 MPa within 0.2%, the tolerance that test justifies (the rigid grips' end effect,
    -0.11% from the static solution, and the relaxation's residual, at most 0.2% at this FTOL)."""
    from imagemech.pipeline.layout import Layout

    lay = Layout(str(tmp_path / "results"))
    cfg = calibrated(validated(), {1: {"youngs_modulus_GPa": E_GPA, "tensile_strength_MPa": STRENGTH_MPA}})
    s = cfg["scenes"]["elastic"]
    s["loading"].update(strain_step=5e-4, final_strain=2e-3, halt_failure=None, ftol=1e-10)
    s["analysis"].update(poisson_strain=1e-3)
    s["checks"].update(modulus_ratio_tolerance=0.002)
    plan = pc.make_plan(pc.validate(cfg))
    scene_cfg = plan.scenes["elastic"]
    spec = dict(cfg["images"]["uniform"], width=3000, height=40)
    png, labels = tmp_path / "uniform.png", tmp_path / "phases.png"
    images.image_step(spec, str(png), str(tmp_path / "uniform.json"))
    model.segment_step(scene_cfg, str(png), str(labels), str(tmp_path / "seg.png"), str(tmp_path / "seg.json"))
    data, springs = lay.model("model.data", "strip"), lay.model("model.springs.json", "strip")
    Path(data).parent.mkdir(parents=True)
    model.lattice_step(scene_cfg, data, springs, lay.model("model.meta.json", "strip"),
                       lay.model("phases.png", "strip"), lay.model("model.png", "strip"), labels=str(labels),
                       segment_info=str(tmp_path / "seg.json"))
    scenes.scene_step("strip", scene_cfg, data, lay.scene_json("strip"), springs, images={"uniform": spec})
    out = {k: lay.run("culsm", f, "strip") for k, f in
           (("thermo", "thermo.csv"), ("final", "final.data"), ("dumps", "dumps"), ("run", "run.json"))}
    runs.culsm_step(lay.scene_json("strip"), str(culsm_bin), backend="cpu", precision="float64", **out)
    props = {w: lay.stage("properties", w, "strip") for w in
             ("properties.csv", "stress_strain.csv", "stress_strain.png", "crack.png", "properties.json")}
    Path(props["properties.json"]).parent.mkdir(parents=True, exist_ok=True)
    curves.properties_step(lay.scene_json("strip"), out["thermo"], data, out["final"], out["dumps"], out["run"],
                           *props.values())
    table = pd.read_csv(props["properties.csv"]).set_index("quantity")
    assert table.loc["youngs_modulus", "unit"] == "MPa"
    assert abs(table.loc["youngs_modulus", "value"] / (E_GPA * 1e3) - 1) < 0.002, table.loc["youngs_modulus"]
    assert table.loc["youngs_modulus", "model_unit"] == "model units (energy/length^2)"
    doc = json.loads(Path(props["properties.json"]).read_text(encoding="utf-8"))
    assert doc["check"]["passed"] is True  # the model-unit check is the same one
    assert doc["units"]["quantities"]["youngs_modulus"]["unit"] == "MPa"
    html = report.properties_html(doc, json.loads(Path(out["run"]).read_text(encoding="utf-8")))
    assert "<td>MPa</td>" in html and report.units_note(doc).startswith("Physical units")
    # the same strip without units: model units, no calibration in properties.json
    assert report.units_note({**copy.deepcopy(doc), "units": None}) is None
