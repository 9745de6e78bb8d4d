// Half-step velocity Verlet (LAMMPS fix nve: initial_integrate / final_integrate), per component.
//   initial: v += (dt / 2m) F;  x += dt v        final: v += (dt / 2m) F
// half_dt_over_m = 0.5 * dt / m is precomputed per particle type, as LAMMPS's dtfm.
// A fixed component (culsm `fix`, LAMMPS fix move linear) moves at its prescribed velocity and
// ignores forces.
#pragma once

#include "physics/precision.hpp"

namespace culsm {

CULSM_HD void initial_integrate(real& x, real& v, real f, real half_dt_over_m, real dt, bool fixed,
                                real v_fixed) {
  v = fixed ? v_fixed : v + half_dt_over_m * f;
  x += dt * v;
}

CULSM_HD void final_integrate(real& v, real f, real half_dt_over_m, bool fixed, real v_fixed) {
  v = fixed ? v_fixed : v + half_dt_over_m * f;
}

// Viscous damping force (LAMMPS fix viscous), applied after the spring forces with the velocity
// the particle has at that point of the step (the half-step velocity).
CULSM_HD real damping_force(real gamma, real v) { return -gamma * v; }

}  // namespace culsm
