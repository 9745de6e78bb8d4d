// Per-particle virial stress, defined exactly as LAMMPS compute stress/atom NULL (units lj, so
// nktv2p = 1): S_ab = -[ m v_a v_b + sum over engaged springs of 1/2 del_a del_b fbond ], where
// del = x_i - x_j and fbond = -f (f from spring_force_factor), the bond term split half to each
// end. Units are pressure x volume; divide by a local volume for a stress. Positive in tension.
#pragma once

#include "physics/precision.hpp"

namespace culsm {

// Voigt order of the six components, as in LAMMPS: xx yy zz xy xz yz (component q = a b).
CULSM_HD int voigt_a(int q) { return q < 3 ? q : (q == 5 ? 1 : 0); }
CULSM_HD int voigt_b(int q) { return q < 3 ? q : (q == 3 ? 1 : 2); }

// Contribution of one engaged spring to either end (the same for both: del enters twice).
CULSM_HD real spring_virial_term(real f, real del_a, real del_b) { return real(0.5) * f * del_a * del_b; }

CULSM_HD real kinetic_stress_term(real m, real v_a, real v_b) { return -m * v_a * v_b; }

}  // namespace culsm
