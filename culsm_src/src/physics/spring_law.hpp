// The spring law and breaking rule: the single definition used by every backend.
//
// A spring between particles i and j with separation d = x_j - x_i, r = |d|, carries the
// linear elastic force F_i = K (r - R0) d / r (F_j = -F_i) and energy K (r - R0)^2 / 2 while it
// is engaged. Its cutoff is packed into one number, the "cutoff code", so that the hot loops read
// one array for both the breaking rule and the reversibility of the style:
//   code = +RC^2   irreversible spring (leb, lecs), intact: engaged while r^2 <= RC^2 and broken
//                  for good in the first evaluation with r^2 > RC^2 (code becomes 0);
//   code =  0      irreversible spring, broken: never engaged again;
//   code = -RC^2   reversible spring (cut): engaged exactly while r^2 <= RC^2.
// RC > R0 > 0 is enforced at input, so a live code is never 0. The comparison is done on r^2 so
// the break test needs no square root.
#pragma once

#include <cmath>

#include "physics/precision.hpp"

namespace culsm {

enum class SpringStyle : int { leb = 0, lecs = 1, cut = 2 };

CULSM_HD real encode_cutoff(SpringStyle style, real rc) {
  return style == SpringStyle::cut ? -(rc * rc) : rc * rc;
}

CULSM_HD bool is_reversible(real code) { return code < real(0); }
CULSM_HD bool is_broken_for_good(real code) { return code == real(0); }

// True when the spring transmits force at squared length r2. Written without short-circuit
// branches so that the CPU loops vectorise (bitwise & on bools).
CULSM_HD bool engaged(real code, real r2) { return (r2 <= fabs(code)) & (code != real(0)); }

// The cutoff code after an evaluation at squared length r2: only an intact irreversible spring
// stretched past RC changes (it breaks).
CULSM_HD real next_cutoff_code(real code, real r2) { return (code > real(0) && r2 > code) ? real(0) : code; }

// Force factor f with F_i = f * (x_j - x_i) and F_j = -F_i; zero when the spring is not engaged.
// Written as K (r - R0) / r, the same rounding as LAMMPS bond_style harmonic with K_lammps = K / 2.
// Branch-free: the factor is computed and then selected, so a disengaged spring with r = 0
// (coincident particles) yields 0, never NaN.
CULSM_HD real spring_force_factor(real k, real r0, real code, real r2) {
  const real r = sqrt(r2);
  const real f = k * (r - r0) / r;
  return engaged(code, r2) ? f : real(0);
}

// Spring energy. Irreversible styles: K (r - R0)^2 / 2 while engaged. The reversible style follows
// LAMMPS harmonic/shift/cut with Umin = K (RC - R0)^2 / 2, i.e. E = K/2 [(r - R0)^2 - (RC - R0)^2]
// for r <= RC and 0 beyond: continuous at RC, offset by -Umin against leb.
CULSM_HD real spring_energy(real k, real r0, real code, real r2) {
  if (!engaged(code, r2)) return real(0);
  const real dr = sqrt(r2) - r0;
  real e = real(0.5) * k * dr * dr;
  if (is_reversible(code)) {
    const real drc = sqrt(-code) - r0;
    e -= real(0.5) * k * drc * drc;
  }
  return e;
}

// The law at mechanical equilibrium (minimisation, physics/fire.hpp): an intact irreversible spring
// is linear elastic at any length, since whether it breaks is decided on the relaxed state, not
// on a trial configuration of the minimiser (LAMMPS: bond_style harmonic, then bonds beyond RC
// deleted); a reversible spring carries force exactly while r <= RC, as in dynamics.
CULSM_HD bool engaged_at_rest(real code, real r2) { return (code > real(0)) | ((code < real(0)) & (r2 <= -code)); }

// An intact irreversible spring stretched past RC: to be broken once the state is relaxed.
CULSM_HD bool overstretched(real code, real r2) { return (code > real(0)) & (r2 > code); }

// Force factor (F_i = f (x_j - x_i)) and energy of a spring under the equilibrium law, with the
// rounding of spring_force_factor and spring_energy.
CULSM_HD real rest_force_factor(real k, real r0, real code, real r2, real& energy) {
  const real r = sqrt(r2);
  const real dr = r - r0;
  const real f = k * dr / r;
  real e = real(0.5) * k * dr * dr;
  if (is_reversible(code)) {
    const real drc = sqrt(-code) - r0;
    e -= real(0.5) * k * drc * drc;
  }
  const bool on = engaged_at_rest(code, r2);
  energy = on ? e : real(0);
  return on ? f : real(0);
}

}  // namespace culsm
