"""The grips' start-up transient: the wave speed that bounds it, and the peak search that skips it.

A suddenly moved grip launches a wave; until the waves from both grips have crossed the specimen,
the clamp reaction is the grip's impedance (about rho c v), not the material's response. The
peak search skips ``startup_steps`` = transits x L0 / c / dt, with c the fastest longitudinal wave
(:func:`longitudinal_wave_speed`). References: the analytic long-wavelength speeds of the
triangular lattice, sqrt(9/8) a sqrt(K/m) in the bulk and a sqrt(K/m) in a strip with free sides
(the bar speed sqrt(E/rho), E = 2K/sqrt 3, rho = 2m/(sqrt 3 a^2)), and the arrival of the wave at
the far grip of a CuLSM run.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from lattice_builder import LatticeSpec, triangular_lattice

from imagemech.analysis.properties import StressStrainCurve, longitudinal_wave_speed, material_properties
from imagemech.culsm import run_culsm_scene
from imagemech.io import write_data
from imagemech.scene import Clamp, Scene, Spring

C_BULK = np.sqrt(9.0 / 8.0)  # a sqrt(K/m) units


def _strip(nx: int, ny: int, K: float = 1.0, m: float = 1.0):
    """Triangular strip (spacing 1) with its row ends typed as grips: 3/5 left, 4/6 right."""
    d = triangular_lattice(LatticeSpec(nx=nx, ny=ny, mass=m))
    x = d.x[:, 0]
    t = d.types.copy()
    first, last = x.min(), x.max()
    t[x == first], t[x == first + 0.5], t[x == last], t[x == last - 0.5] = 3, 5, 4, 6
    d.types, d.natomtypes, d.masses = t, 6, {k: m for k in range(1, 7)}
    return d


@pytest.mark.parametrize("K, m, a", [(1.0, 1.0, 1.0), (4.0, 1.0, 1.0), (1.0, 9.0, 1.0), (1e-3, 1.0, 10.0)])
def test_the_wave_speed_of_a_triangular_lattice_is_analytic(K, m, a):
    d = _strip(20, 8, m=m)
    d.x *= a
    c = longitudinal_wave_speed(d, {t: K for t in np.unique(d.bond_types)}, "x", exclude_types=(3, 4, 5, 6))
    # exact at interior sites (six full neighbours): c = a sqrt(9 K / 8 m); the lattice is isotropic
    assert c == pytest.approx(C_BULK * a * np.sqrt(K / m), rel=1e-12)
    assert longitudinal_wave_speed(d, {t: K for t in np.unique(d.bond_types)}, "y") == pytest.approx(c, rel=1e-12)


def test_a_composite_takes_its_stiffest_lightest_phase():
    d = _strip(20, 8)
    bt = np.unique(d.bond_types)
    soft = longitudinal_wave_speed(d, {t: 1e-2 for t in bt})
    mixed = longitudinal_wave_speed(d, {t: (1.0 if t == bt[0] else 1e-2) for t in bt})
    assert soft == pytest.approx(C_BULK * 0.1, rel=1e-12) and soft < mixed <= C_BULK + 1e-12


def test_wave_speed_errors():
    d = _strip(6, 4)
    with pytest.raises(ValueError, match="no spring constant for bond types"):
        longitudinal_wave_speed(d, {})
    with pytest.raises(ValueError, match="every particle is of an excluded type"):
        longitudinal_wave_speed(d, {t: 1.0 for t in np.unique(d.bond_types)}, exclude_types=range(1, 7))


def test_no_signal_reaches_the_far_grip_before_one_transit(tmp_path, culsm_bin):
    """The left grip is jerked to a constant speed, the right one held: its reaction stays below
    1e-3 of its plateau until 0.95 L0 / c (the lattice's precursor decays exponentially ahead of
    the fastest wave) and rises to
    half its first plateau by the bar-speed arrival L0 / (a sqrt(K/m)) within 5% (the front's
    width grows as t^(1/3) in a discrete lattice; measured: 5e-5 of the plateau at 0.95 L0 / c, half
    of it 1.6% after L0 / (a sqrt(K/m)))."""
    d = _strip(160, 6)
    path = write_data(tmp_path / "strip.data", d)
    v = 1e-4
    scene = Scene(data_file=path, springs={int(t): Spring("leb", 1.0, 1.0, 2.0) for t in np.unique(d.bond_types)},
                  dt=0.05, steps=4400, clamps=(Clamp(3, (-v, None, None)), Clamp(5, (-v, None, None)),
                                               Clamp(4, (0.0, None, None)), Clamp(6, (0.0, None, None))),
                  thermo_every=10)
    th = run_culsm_scene(scene, tmp_path / "run", binary=culsm_bin).thermo
    x = d.x[:, 0]
    L0 = float(x[np.isin(d.types, (4, 6))].min() - x[np.isin(d.types, (3, 5))].max())
    c = longitudinal_wave_speed(d, {int(t): 1.0 for t in np.unique(d.bond_types)}, exclude_types=(3, 4, 5, 6))
    t = th["step"].to_numpy() * scene.dt
    far = np.abs(th["fx_4"].to_numpy() + th["fx_6"].to_numpy())
    plateau = far[t > 1.3 * L0].max()
    assert plateau > 0
    assert far[t < 0.95 * L0 / c].max() < 1e-3 * plateau
    t_half = t[np.flatnonzero(far > 0.5 * plateau)[0]]
    assert L0 / c < t_half < 1.05 * L0, (t_half, L0 / c, L0)


def _spiked(startup_peak: float = 5.0) -> StressStrainCurve:
    """A start-up reaction (steps 0-200) above a linear rise to 2.0 at step 6000, then a drop."""
    step = np.arange(0, 8001, 100)
    e = step * 1e-6
    s = np.where(step <= 6000, 2.0 * step / 6000, 0.0)
    s[1:3] = startup_peak
    return StressStrainCurve(step, e, s, 100.0, 10.0, "x")


def test_the_peak_search_skips_the_start_up_reaction():
    c = _spiked()
    whole = material_properties(c, fit_window=(1e-3, 5e-3))
    assert whole.tensile_strength == 5.0 and whole.strain_at_peak == pytest.approx(1e-4)
    assert whole.strength_note is None
    p = material_properties(c, fit_window=(1e-3, 5e-3), startup_steps=1000)
    assert p.tensile_strength == 2.0 and p.strain_at_peak == pytest.approx(6e-3)
    assert p.failure_strain == pytest.approx(6.1e-3)
    assert p.strength_note.startswith("the start-up reaction, 5 at strain 0.0001 (within the first 1000 steps")
    # a start-up reaction below the later peak changes nothing and needs no note
    q = material_properties(_spiked(1.0), fit_window=(1e-3, 5e-3), startup_steps=1000)
    assert q.tensile_strength == 2.0 and q.strength_note is None


def test_a_run_shorter_than_its_transient_has_no_strength():
    p = material_properties(_spiked(), fit_window=(1e-3, 5e-3), startup_steps=10_000)
    assert p.tensile_strength is None and p.strain_at_peak is None and p.failure_strain is None
    assert p.strength_note.startswith("not determined: the run ends within its start-up transient")
    with pytest.raises(ValueError, match="startup_steps"):
        material_properties(_spiked(), fit_window=(1e-3, 5e-3), startup_steps=-1)


def test_a_fracture_energy_is_only_a_release():
    c = _spiked()
    # the PE rises from the peak (step 6000) to failure (step 6100): no energy was released
    th = pd.DataFrame({"step": c.step, "pe": np.where(c.step >= 6100, 1.5, 1.0)})
    p = material_properties(c, fit_window=(1e-3, 5e-3), startup_steps=1000, thermo=th, crack_length=10.0)
    assert p.fracture_energy is None
    assert p.fracture_energy_note.startswith("not determined: the potential energy rose by 0.5 from the peak")
    th["pe"] = np.where(c.step >= 6100, 0.5, 1.0)
    p = material_properties(c, fit_window=(1e-3, 5e-3), startup_steps=1000, thermo=th, crack_length=10.0)
    assert p.fracture_energy == pytest.approx(0.05) and p.fracture_energy_note is None


@pytest.mark.parametrize("window, n", [((0.00195, 0.00205), 1), ((0.5, 0.6), 0)])
def test_a_fit_window_with_too_few_points_gives_no_modulus(window, n):
    p = material_properties(_spiked(), fit_window=window)
    assert p.youngs_modulus is None and p.fit_r2 is None
    assert p.modulus_note.startswith(f"not determined: {n} thermo row") and p.modulus_note.endswith("needs 3")
