"""The studies' pure functions: parsing, metrics, fits, fronts, bisection, the linear analysis."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from imagemech.reference import _forces, spring_table
from imagemech.scene import Clamp, Scene, Spring
from imagemech.studies import accuracy, fig7, lattices, modes, timing
from imagemech.studies.engine import NO_GPU, UNSUPPORTED, Capabilities, nonfinite_in, nonfinite_outputs, parse_version
from imagemech.studies.stability import Trial, bisect_threshold, energy_drift


# --- engine ------------------------------------------------------------------------------------

def test_version_parsing_with_and_without_cuda():
    assert parse_version("culsm 0.1.0 (commit abc)\nbackends: cpu\n") == ("culsm 0.1.0 (commit abc)", ("cpu",), 0)
    assert parse_version("culsm 0.2 (commit d)\nbackends: cpu cuda\ncuda devices: 2\n")[1:] == (("cpu", "cuda"), 2)


@pytest.mark.parametrize("backends, devices, precisions, backend, precision, expected", [
    (("cpu",), 0, {"float64": True, "mixed": False}, "cpu", "float64", None),
    (("cpu",), 0, {"float64": True, "mixed": False}, "cpu", "mixed", UNSUPPORTED),
    (("cpu",), 0, {"float64": True, "mixed": True}, "cuda", "float64", NO_GPU),
    (("cpu", "cuda"), 0, {"float64": True, "mixed": True}, "cuda", "mixed", NO_GPU),   # compiled, no device
    (("cpu", "cuda"), 1, {"float64": True, "mixed": True}, "cuda", "mixed", None),
    (("cpu", "cuda"), 1, {"float64": True, "mixed": False}, "cuda", "mixed", UNSUPPORTED),
])
def test_unavailable_names_the_reason(backends, devices, precisions, backend, precision, expected):
    caps = Capabilities("culsm", "culsm x", backends, devices, any(precisions.values()), precisions)
    assert caps.unavailable(backend, precision) == expected


def test_precision_flag_only_where_the_build_has_it():
    old = Capabilities("culsm", "v", ("cpu",), 0, False, {"float64": True, "mixed": False})
    new = Capabilities("culsm", "v", ("cpu",), 0, True, {"float64": True, "mixed": True})
    assert old.precision_args("float64") == [] and new.precision_args("mixed") == ["--precision", "mixed"]
    with pytest.raises(ValueError):
        old.unavailable("opencl", "float64")


def test_nonfinite_tokens_are_found_and_words_are_not(tmp_path):
    (tmp_path / "thermo.csv").write_text("# culsm info precision float64\nstep,pe\n1,0.5\n2,-nan\n3,inf\n")
    (tmp_path / "dump.1").write_text("ITEM: ATOMS id x\n1 1e-300\n2 Infinity\n3 nan(0x8000)\n")
    (tmp_path / "in.culsm").write_text("run nan 1\n")  # the input script is not an output
    found = {(p.path.rsplit("/", 1)[1], p.line, p.token) for p in nonfinite_outputs(tmp_path)}
    assert found == {("thermo.csv", 4, "-nan"), ("thermo.csv", 5, "inf"), ("dump.1", 3, "Infinity"),
                     ("dump.1", 4, "nan(0x8000)")}
    assert nonfinite_in("infinite information, 1.5e+300 nanometres") == []


# --- linear analysis ----------------------------------------------------------------------------

def _scene(data, path, k=(1.0,), fixed=True, rc=2.0):
    spec_types = data.natomtypes
    clamps = (Clamp(spec_types - 1, (0.0, 0.0, None)), Clamp(spec_types, (0.0, 0.0, None))) if fixed else ()
    return Scene(data_file=path, springs={t + 1: Spring("leb", kk, 1.0, rc) for t, kk in enumerate(k)}, dt=0.1,
                 steps=1, clamps=clamps)


def test_hessian_is_the_derivative_of_the_forces(tmp_path):
    """Against central differences of the oracle's forces, pre-stretched (geometric stiffness on)."""
    spec = lattices.LatticeSpec(nx=6, ny=5, clamp_columns=0)
    data = lattices.build(spec, scale=1.003)
    rng = np.random.default_rng(3)
    data.x[:, :2] += rng.uniform(-0.01, 0.01, size=(data.natoms, 2))
    scene = Scene(data_file=tmp_path / "x.data", springs={1: Spring("leb", 1.7, 1.0, 2.0)}, dt=0.1, steps=1)
    h = modes.hessian(data, scene).toarray()
    st = spring_table(scene, data)
    x = data.x[:, :2].copy()
    eps = 1e-6
    fd = np.zeros_like(h)
    for col in range(h.shape[0]):
        xp, xm = x.copy(), x.copy()
        xp.flat[col] += eps
        xm.flat[col] -= eps
        fp = _forces(xp, st, np.zeros(data.nbonds, bool), data.natoms)[0]
        fm = _forces(xm, st, np.zeros(data.nbonds, bool), data.natoms)[0]
        fd[:, col] = -(fp - fm).ravel() / (2 * eps)
    assert np.abs(h - h.T).max() <= 1e-14 * np.abs(h).max()  # block sums in either order
    # central differences: error ~ eps^2 |F'''| ~ 1e-12, round-off ~ 1e-16 / eps = 1e-10
    assert np.abs(h - fd).max() < 1e-8 * np.abs(h).max()


def test_sparse_and_dense_eigenvalues_agree(tmp_path):
    spec = lattices.LatticeSpec(nx=26, ny=14, n_phases=2, phase_of=lattices.disc(12, 6, 3), masses={2: 0.3})
    data = lattices.build(spec)
    scene = _scene(data, tmp_path / "d.data", k=(1.0, 0.5, 0.2))
    a = modes.dynamical_matrix(data, scene)
    assert a.shape[0] > 400  # the eigsh path
    dense = math.sqrt(np.linalg.eigvalsh(a.toarray())[-1])
    assert abs(modes.omega_max(data, scene).omega_max / dense - 1) < 1e-10


def test_gershgorin_bounds_and_is_sharp_where_it_must_be(tmp_path):
    """The bound holds on an irregular scene, and on a homogeneous lattice it is 2 sqrt(3 K/m)
    (an interior particle: 6 springs x K (1 + 1)), sqrt(2) above the bulk's sqrt(6 K / m)."""
    spec = lattices.LatticeSpec(nx=20, ny=12)
    data = lattices.build(spec)
    scene = _scene(data, tmp_path / "h.data")
    g = modes.gershgorin_omega_max(data, scene)
    w = modes.omega_max(data, scene).omega_max
    assert g == pytest.approx(2 * math.sqrt(3.0), rel=1e-14)
    assert w < math.sqrt(6.0) * (1 + 1e-12) and w > 0.97 * math.sqrt(6.0)
    spec2 = lattices.LatticeSpec(nx=16, ny=10, n_phases=2, phase_of=lattices.stripes(6.0), masses={2: 0.01})
    data2 = lattices.build(spec2)
    scene2 = _scene(data2, tmp_path / "m.data", k=(1.0, 3.0, 0.1))
    assert modes.gershgorin_omega_max(data2, scene2) >= modes.omega_max(data2, scene2).omega_max


def test_prescribed_components_are_not_degrees_of_freedom(tmp_path):
    spec = lattices.LatticeSpec(nx=8, ny=6)
    data = lattices.build(spec)
    free = modes.dynamical_matrix(data, _scene(data, tmp_path / "a.data", fixed=False)).shape[0]
    held = modes.dynamical_matrix(data, _scene(data, tmp_path / "a.data", fixed=True)).shape[0]
    n_clamped = int(np.isin(data.types, (spec.left_type, spec.right_type)).sum())
    assert free == 2 * data.natoms and held == 2 * (data.natoms - n_clamped)


# --- bisection, drift -----------------------------------------------------------------------------

def test_bisection_brackets_a_known_threshold():
    calls = []

    def fake(dt):
        calls.append(dt)
        return Trial(dt, dt > 0.8372, "ok", 1.0, 0)

    th = bisect_threshold(fake, 0.5, rtol=1e-4)
    assert th.bracket[0] <= 0.8372 < th.bracket[1] and (th.bracket[1] - th.bracket[0]) / th.bracket[0] <= 1e-4
    down = bisect_threshold(fake, 3.0, rtol=1e-3)  # an unstable start shrinks
    assert down.bracket[0] <= 0.8372 < down.bracket[1]
    with pytest.raises(RuntimeError):
        bisect_threshold(lambda dt: Trial(dt, False, "ok", 1.0, 0), 1.0, max_expand=3)


def test_energy_drift_separates_growth_from_oscillation():
    t = np.arange(0, 10001, 10)
    osc = pd.DataFrame({"step": t, "etotal": 1.0 + 1e-3 * np.sin(0.37 * t)})
    grow = pd.DataFrame({"step": t, "etotal": 1.0 + 1e-3 * np.sin(0.37 * t) + 1e-6 * t})
    d0, d1 = energy_drift(osc), energy_drift(grow)
    assert abs(d0.drift) < 1e-4 and d0.late_max / d0.early_max < 1.05
    assert d1.drift == pytest.approx(1e-2, rel=0.05) and d1.late_max > 5 * d1.early_max


# --- accuracy metrics and analysis ----------------------------------------------------------------

def test_steps_per_interval_rounds_and_dedupes():
    assert accuracy.steps_per_interval([1.8, 1.4, 1.1, 0.9, 0.05, 0.04999], 18.2574, 100.0) == [3, 4, 5, 6, 110]


def test_position_energy_and_first_break_metrics():
    x0 = np.zeros((3, 2))
    ref = np.array([[1.0, 0.0], [0.0, 2.0], [0.5, 0.5]])
    assert accuracy.position_error(ref + 1e-3, ref, x0) == pytest.approx(5e-4)
    th = pd.DataFrame({"step": [0, 10, 20, 30], "etotal": [1.0, 2.0, 3.0, 4.0], "broken": [0, 0, 2, 5]})
    assert accuracy.first_break_time(th, 0.5) == 10.0
    assert math.isnan(accuracy.first_break_time(th.assign(broken=0), 0.5))
    ref_th = accuracy.aligned(th.assign(etotal=[1.0, 2.0, 3.1, 4.0]), 10)
    assert accuracy.energy_error(accuracy.aligned(th, 10), ref_th, 3) == pytest.approx(0.1 / 3.1)
    assert accuracy.energy_error(accuracy.aligned(th, 10), ref_th, 2) == 0.0


def test_pareto_front_keeps_exactly_the_non_dominated():
    df = pd.DataFrame({"wall_s": [1.0, 2.0, 2.0, 3.0, 4.0, 0.5], "e": [0.1, 0.05, 0.2, 0.05, 0.01, 0.5]})
    front = accuracy.pareto_front(df, "e")
    assert list(front.index) == [5, 0, 1, 4]


def test_order_fit_recovers_slope_and_ignores_unstable_and_roundoff():
    dt = np.array([0.01, 0.02, 0.04, 0.08, 0.16, 2.0])
    err = 3.0 * dt**2
    err[0] = 1e-15  # round-off floor: ignored
    df = pd.DataFrame({"dt": dt, "dt_over_critical": dt, "position": err})
    fit = accuracy.order_of_accuracy(df, "position", 0.5)
    assert fit.points == 4 and fit.slope == pytest.approx(2.0, abs=1e-12)


def test_largest_dt_within_stops_at_the_first_miss():
    df = pd.DataFrame({"dt": [1, 2, 3, 4], "position": [1e-5, 1e-4, 1e-2, 1e-5]})
    assert accuracy.largest_dt_within(df, {"position": 1e-3})["dt"] == 2
    assert accuracy.largest_dt_within(df, {"position": 1e-6}) is None


def test_segmented_script_runs_the_whole_time_in_three_thermo_segments(tmp_path):
    scene = Scene(data_file=tmp_path / "m.data", springs={1: Spring("leb", 1.0, 1.0, 1.1)}, dt=1.0, steps=10,
                  clamps=(Clamp(2, (0.1, 0.0, None)),), halt_failure=None)
    grid = accuracy.TimeGrid(tau=10.0, k_end=20, k_pos=4, window=(7, 11))
    text, files, patterns = accuracy.segmented_script(scene, 5, grid, 100.0, "t")
    lines = text.splitlines()
    runs = [ln for ln in lines if ln.startswith("run ")]
    thermos = [ln for ln in lines if ln.startswith("thermo ")]
    assert [r.split()[1] for r in runs] == ["2.0"] * 3 and sum(int(r.split()[2]) for r in runs) == 100
    assert [t.split()[1] for t in thermos] == ["5", "1", "5"] and files == ["thermo0.csv", "thermo1.csv", "thermo2.csv"]
    assert f"dump {accuracy.POSITION_DUMP} 20 id type x y" in lines and patterns[1] == accuracy.CADENCE_DUMP
    assert lines[-1] == "write_data final.data"


def test_settings_reject_a_cadence_off_the_thermo_grid():
    with pytest.raises(ValueError, match="multiple"):
        accuracy.Settings(thermo_time=100.0, dt_fractions=(1.0,), cadences={"x": 150.0})


# --- Fig. 7 and timing ------------------------------------------------------------------------------

@pytest.mark.parametrize("label", fig7.VARIANTS)
def test_variant_labels_round_trip(label):
    assert fig7.parse_variant(label).label == label


@pytest.mark.parametrize("bad", ["culsm-gpu", "lammps-r2-paper10", "lammps-2", "culsm-cpu-tx"])
def test_unknown_variants_are_refused(bad):
    with pytest.raises(ValueError, match="unknown Fig. 7 variant"):
        fig7.parse_variant(bad)


def test_records_are_validated_and_speedups_stay_on_one_machine(tmp_path):
    cols = ",".join(fig7.RECORD_COLUMNS)
    good = tmp_path / "r.csv"
    good.write_text(f"# recorded on a GPU machine\n{cols}\n"
                    "a,100,300,1000,culsm-cuda,0.5,0.4,3,H100,gpu1,culsm 0.1,2026-12-13,recorded\n"
                    "a,100,300,1000,culsm-cpu-t1,2.0,1.9,3,EPYC,gpu1,culsm 0.1,2026-12-13,recorded\n")
    rec = fig7.read_records(good)
    here = pd.DataFrame([{"scene": "a", "natoms": 100, "nbonds": 300, "steps": 1000, "variant": "lammps-r1-paper4",
                          "status": "ok", "wall_s": 8.0, "loop_s": 7.0, "machine": "vm", "source": "measured",
                          "device": "EPYC"}])
    df = fig7.combine([here], rec)
    sp = fig7.speedups(df)
    assert list(zip(sp["slower"], sp["faster"], sp["speedup"])) == [("culsm-cpu-t1", "culsm-cuda", 4.0)]
    # A GPU machine named like this one ("vm") is still another host: its CPU row pairs with its
    # GPU row, never with this machine's.
    here_t1 = here.assign(variant="culsm-cpu-t1", wall_s=3.0)
    same_name = fig7.read_records(good).assign(machine="vm")
    sp = fig7.speedups(fig7.combine([here, here_t1], same_name))
    assert sorted(zip(sp["slower"], sp["faster"], sp["speedup"])) == [("culsm-cpu-t1", "culsm-cuda", 4.0),
                                                                       ("lammps-r1-paper4", "culsm-cpu-t1", 8.0 / 3.0)]
    assert df.loc[df["variant"] == "lammps-r1-paper4", "projected_100k_s"].item() == pytest.approx(1.0 + 7.0 * 100)
    bad = tmp_path / "bad.csv"
    bad.write_text(good.read_text().replace(",0.5,0.4,", ",-1,0.4,"))
    with pytest.raises(ValueError, match="wall_s"):
        fig7.read_records(bad)
    (tmp_path / "short.csv").write_text("scene,variant\na,culsm-cuda\n")
    with pytest.raises(ValueError, match="missing"):
        fig7.read_records(tmp_path / "short.csv")
    assert fig7.read_records(tmp_path / "absent.csv").empty


def test_interleaved_repeats_and_medians():
    order = []
    out = timing.interleaved(["a", "b"], lambda k, r: order.append((k, r)) or r, 3)
    assert order == [("a", 0), ("b", 0), ("a", 1), ("b", 1), ("a", 2), ("b", 2)] and out["a"] == [0, 1, 2]
    t = timing.median_of([3.0, 1.0, 2.0, float("nan")])
    assert t.median_s == 2.0 and t.spread == 1.0
