// FIRE 2.0 energy minimisation (Guenole et al., Comput. Mater. Sci. 175 (2020) 109584) as LAMMPS
// `min_style fire` runs it: semi-implicit Euler, inertia correction (half step back) on uphill
// moves, an initial delay, and the same parameters and stopping rules. The iteration's control
// (time step, mixing, stopping) is this one definition, executed by the CPU backend's loop and
// by the CUDA backend's one-thread control kernel; the per-particle passes live in
// backend/kernel_data.hpp (relax_force_body, fire_move_body).
//
// Where we differ from LAMMPS (culsm_src/README.md, "Minimisation"):
//   - the force criterion is the largest force on one free particle (LAMMPS `min_modify norm
//     max`), met when it is at most FTOL (LAMMPS: below);
//   - the move limit is taken from the largest velocity component of all free particles
//     (dtv = dmax / vmax where dt vmax > dmax), which is LAMMPS' per-particle rule in exact
//     arithmetic and independent of the order particles are visited;
//   - after an inertia correction the forces are re-evaluated (as in LAMMPS), but not at the first
//     iteration, where nothing has moved yet (the same numbers).
#pragma once

#include <cstdint>

#include "physics/precision.hpp"

namespace culsm {

// `min_modify` keywords with LAMMPS' defaults, except dt and dmax (see app/minimize.cpp: from the
// scene's stability limit and spring lengths when not given).
struct FireParams {
  real dt = 0;      // initial time step (LAMMPS: the timestep)
  real dmax = 0;    // largest move of any particle component per iteration
  int64_t delaystep = 20;
  real dtgrow = 1.1;
  real dtshrink = 0.5;
  real alpha0 = 0.25;
  real alphashrink = 0.99;
  real tmax = 10.0;  // dtmax = tmax dt
  real tmin = 0.02;  // dtmin = tmin dt
  bool halfstepback = true;
  bool initialdelay = true;
  int64_t vdfmax = 2000;  // consecutive uphill iterations before giving up (0: never)
};

// Why a minimisation stopped.
enum class FireStop : int32_t { running = 0, ftol = 1, etol = 2, maxiter = 3, vdfmax = 4 };

// Sums and maxima over the free particles, from the force pass (reduced in a fixed tree,
// kernel_data.hpp): v.f, v.v, f.f, the largest |v| component, the largest per-particle |f|^2, and
// the energy.
struct FireSums {
  real vf = 0, vv = 0, ff = 0, vmax = 0, fmax2 = 0, energy = 0;
};

// The control state of one minimisation, advanced once per iteration.
struct FireControl {
  FireParams prm;
  real ftol2 = 0, etol = 0;
  int64_t maxiter = 0;
  real dt = 0, dtmax = 0, dtmin = 0, alpha = 0;
  int64_t iter = 0;           // iterations done
  int64_t last_negative = 0;  // iteration of the last uphill (v.f <= 0) step
  int64_t negative_run = 0;   // consecutive uphill iterations
  real ecurrent = 0, eprevious = 0;
  FireStop stop = FireStop::running;
  // This iteration's decisions, for the passes.
  bool mix = false;        // v = scale1 v + scale2 f after the kick
  real scale1 = 0, scale2 = 0;
  bool restart = false;    // uphill: half step back (when halfstepback), v = 0, forces again
  real dtv = 0;            // the move's time step (dt limited by dmax)
};

constexpr real kFireEpsEnergy = 1.0e-8;  // LAMMPS EPS_ENERGY: energy tolerance's floor

CULSM_HD FireControl fire_start(const FireParams& prm, real ftol, real etol, int64_t maxiter, real energy) {
  FireControl c;
  c.prm = prm;
  c.ftol2 = ftol * ftol;
  c.etol = etol;
  c.maxiter = maxiter;
  c.dt = prm.dt;
  c.dtmax = prm.tmax * prm.dt;
  c.dtmin = prm.tmin * prm.dt;
  c.alpha = prm.alpha0;
  c.ecurrent = energy;
  return c;
}

// Start of an iteration, from the sums of the state it starts in: the uphill test, the time step
// and mixing. Sets c.restart when the velocities must be zeroed (and positions moved half a step
// back) before the move.
CULSM_HD void fire_begin(FireControl& c, const FireSums& s) {
  const int64_t it = ++c.iter;
  if (s.vf > real(0)) {
    c.negative_run = 0;
    c.mix = true;
    c.restart = false;
    c.scale1 = real(1) - c.alpha;
    c.scale2 = s.ff <= real(1e-20) ? real(0) : c.alpha * sqrt(s.vv / s.ff);
    if (it - c.last_negative > c.prm.delaystep) {
      c.dt = fmin(c.dt * c.prm.dtgrow, c.dtmax);
      c.alpha *= c.prm.alphashrink;
    }
    return;
  }
  c.last_negative = it;
  c.mix = false;
  c.restart = true;
  if (!(c.prm.initialdelay && it < c.prm.delaystep)) {
    c.alpha = c.prm.alpha0;
    if (c.dt * c.prm.dtshrink >= c.dtmin) c.dt *= c.prm.dtshrink;
  }
  if (c.prm.vdfmax > 0 && ++c.negative_run > c.prm.vdfmax) c.stop = FireStop::vdfmax;
}

// The move's time step from the largest velocity component it would have (after a restart: that
// of v = dt F / m, with the forces at the corrected positions).
CULSM_HD void fire_limit(FireControl& c, real vmax) { c.dtv = c.dt * vmax > c.prm.dmax ? c.prm.dmax / vmax : c.dt; }

// End of an iteration, from the sums at the moved positions: the stopping rules.
CULSM_HD void fire_end(FireControl& c, const FireSums& s) {
  c.eprevious = c.ecurrent;
  c.ecurrent = s.energy;
  if (c.etol > real(0) && c.iter - c.last_negative > c.prm.delaystep &&
      fabs(c.ecurrent - c.eprevious) <
          c.etol * real(0.5) * (fabs(c.ecurrent) + fabs(c.eprevious) + kFireEpsEnergy)) {
    c.stop = FireStop::etol;
  } else if (s.fmax2 <= c.ftol2) {
    c.stop = FireStop::ftol;
  } else if (c.iter >= c.maxiter) {
    c.stop = FireStop::maxiter;
  }
}

}  // namespace culsm
