"""CUDA rows recorded on a GPU machine stand in for this machine's "no GPU here" rows, and only
for the scene definition they were recorded for; the backend recommendation names both machines."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml

from imagemech.studies import accuracy, accuracy_records
from imagemech.studies.config import accuracy_settings, records_path
from imagemech.studies.config import validate as validate_studies
from imagemech.studies.engine import NO_GPU, OK

REPO = Path(__file__).resolve().parents[2]
SETTINGS = accuracy.Settings(thermo_time=100.0, dt_fractions=(0.5, 0.2), refinement=8, precisions=("float64",),
                             backends=("cpu", "cuda"), threads=(1,), cadences={"none": None}, repeats=1)


def _rows(scene: str, natoms: int, cpu_wall: float) -> pd.DataFrame:
    rows = []
    for n, frac in ((20, 0.5), (50, 0.2)):
        for backend in ("cpu", "cuda"):
            ran = backend == "cpu"
            rows.append({"scene": scene, "natoms": natoms, "variant": f"n{n}_float64_{backend}_t1_none", "n": n,
                         "dt": 100.0 / n, "dt_over_estimate": frac, "precision": "float64", "backend": backend,
                         "threads": 1, "cadence": "none", "status": OK if ran else NO_GPU,
                         "wall_s": cpu_wall * n / 20 if ran else float("nan"), "position": 1e-3 / n if ran else float("nan")})
    return pd.DataFrame(rows)


def _recorded(local: pd.DataFrame, wall: float, **change) -> pd.DataFrame:
    rec = local[local["backend"] == "cuda"].assign(status=OK, wall_s=wall, machine="GPU box", version="culsm 9", date="d")
    rec["position"] = local[local["backend"] == "cpu"]["position"].to_numpy()  # same trajectory, same errors
    return rec.assign(**change)


def test_recorded_rows_replace_only_the_no_gpu_rows_and_say_where_they_ran():
    local = pd.concat([_rows("small", 100, 0.05), _rows("large", 5000, 2.0)], ignore_index=True)
    rec = _recorded(local, 0.4)
    out = accuracy_records.with_records(local, rec, "VM CPU", "rec.csv")
    assert len(out) == len(local) and (out["status"] == OK).all()
    cuda = out[out["backend"] == "cuda"]
    assert (cuda["source"] == accuracy_records.RECORDED).all() and (cuda["machine"] == "GPU box").all()
    cpu = out[out["backend"] == "cpu"]
    assert (cpu["source"] == accuracy_records.MEASURED).all() and (cpu["machine"] == "VM CPU").all()
    pd.testing.assert_series_equal(cpu["wall_s"], local[local["backend"] == "cpu"]["wall_s"])

    # A row this machine ran is never replaced: here the local CUDA rows ran.
    ran = local.assign(status=OK, wall_s=1.0)
    kept = accuracy_records.with_records(ran, rec, "VM", "rec.csv")
    assert (kept["source"] == accuracy_records.MEASURED).all() and (kept["wall_s"] == 1.0).all()
    assert accuracy_records.with_records(local, pd.DataFrame(), "VM")["status"].eq(local["status"]).all()


def test_the_backend_is_chosen_per_scene_at_the_recommended_dt():
    local = pd.concat([_rows("small", 100, 0.05), _rows("large", 5000, 2.0)], ignore_index=True)
    df = accuracy_records.with_records(local, _recorded(local, 0.4), "VM CPU")
    rec = accuracy.backend_recommendation(df, SETTINGS, 0.2)  # recommended dt: the n = 50 rows
    assert rec["value"] == "by scene: large cuda, small cpu", rec
    assert "small (100 particles): cpu 0.125 s on VM CPU, cuda 0.4 s on GPU box -> cpu" in rec["reason"]
    assert "large (5000 particles): cpu 5 s on VM CPU, cuda 0.4 s on GPU box -> cuda" in rec["reason"]
    assert accuracy.backend_recommendation(df[df["scene"] == "large"], SETTINGS, 0.2)["value"] == "cuda"


def test_records_of_another_scene_definition_are_refused_naming_the_file():
    local = _rows("small", 100, 0.05)
    with pytest.raises(ValueError, match=r"rec.csv: scene 'small' variant 'n20_float64_cuda_t1_none': recorded "
                                         r"for 101 particles .* another scene definition"):
        accuracy_records.with_records(local, _recorded(local, 0.4, natoms=101), "VM", "rec.csv")
    other_dt = _recorded(local, 0.4)
    other_dt["dt"] = other_dt["dt"] * 1.01
    with pytest.raises(ValueError, match="at dt 5.05, swept here with 100 at 5"):
        accuracy_records.with_records(local, other_dt, "VM", "rec.csv")


def test_a_records_file_holds_cuda_rows_once_each(tmp_path):
    local = _rows("small", 100, 0.05)
    rec = _recorded(local, 0.4)
    path = tmp_path / "rec.csv"
    path.write_text("# a comment line\n" + rec.to_csv(index=False))
    assert len(accuracy_records.read_records(path)) == len(rec)
    assert accuracy_records.read_records(tmp_path / "absent.csv").empty
    pd.concat([rec, rec.iloc[:1]]).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"rec.csv: row 4: scene 'small' variant 'n20_float64_cuda_t1_none' twice"):
        accuracy_records.read_records(path)
    rec.assign(backend="cpu").to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"rec.csv: row 2: backend 'cpu'; only CUDA rows are recorded"):
        accuracy_records.read_records(path)
    rec.drop(columns=["machine"]).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"columns \['machine'\] missing"):
        accuracy_records.read_records(path)


def test_the_committed_records_cover_every_cuda_variant_of_the_studies_config():
    cfg = yaml.safe_load((REPO / "config" / "studies.yaml").read_text(encoding="utf-8"))
    acc = validate_studies(cfg["studies"], {k: {"kind": "lattice"} for k in cfg["scenes"]})
    path = records_path(acc, REPO, "accuracy")
    assert path is not None, "config/studies.yaml names no accuracy records file that exists"
    rec = accuracy_records.read_records(path)
    st = accuracy_settings(acc["accuracy"])
    per_scene = len(st.dt_fractions) * len(st.precisions) * len(st.cadences)
    assert set(rec["scene"]) == set(acc["accuracy"]["scenes"])
    for scene, g in rec.groupby("scene"):
        assert len(g) == per_scene, scene
        assert set(g["precision"]) == set(st.precisions) and set(g["cadence"]) == set(st.cadences)
        assert g["machine"].str.contains("NVIDIA").all() and g["version"].str.startswith("culsm").all()
        assert (g["status"] == OK).sum() >= per_scene - len(st.precisions) * len(st.cadences)  # one dt above the limit
