// Cheap stability estimate for velocity Verlet, checked before every run.
//
// Verlet is stable for dt < 2 / omega_max. omega_max^2 is the largest eigenvalue of the
// mass-weighted stiffness M^-1/2 H M^-1/2, and each spring of stiffness K between i and j adds
// K n n^T blocks to H (n its unit vector). Gershgorin's theorem over the blocks bounds it by
//   omega_max^2 <= max_i sum_{springs s of i} K_s (1/m_i + 1/sqrt(m_i m_j)),
// i.e. 2 z K / m for z equal springs and masses: an upper bound, so dt_est = 2 / sqrt(bound)
// errs on the safe side (issue 7 measures it against the exact eigenvalue). Springs that are
// broken for good and particles whose motion is fully prescribed do not count.
#pragma once

#include "model/system.hpp"

namespace culsm {

struct StabilityEstimate {
  real omega_max = 0;  // upper bound, rad per time unit
  real dt_max = 0;     // 2 / omega_max (infinite when nothing can vibrate)
};

StabilityEstimate estimate_stability(const System& sys);

}  // namespace culsm
