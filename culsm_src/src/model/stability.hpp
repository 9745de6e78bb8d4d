// Stability of velocity Verlet, checked before every run.
//
// Verlet is stable for dt < 2 / omega_max, omega_max^2 the largest eigenvalue of the mass-weighted
// linearised stiffness A = M^-1/2 H M^-1/2 over the free components (a prescribed component is
// moved, not integrated). Each spring s = (i, j), current length r, unit vector n, adds to H the
// blocks +-H_s of the linearised law F = K (r - R0) d / r (physics/spring_law.hpp):
//   H_s = K n n^T + g (I - n n^T),   g = f / r = K (1 - R0 / r),
// the second term the geometric stiffness of a spring under tension f (zero at r = R0, negative in
// compression). Springs broken for good do not count; every other spring does (a `cut` spring
// beyond RC re-engages when it comes back).
//
// Two estimates:
// - Gershgorin (cheap, O(springs), every run): since H_s <= K I on the ends' relative motion
//   (g < K as R0 > 0), A is bounded by the mass-weighted graph Laplacian with weights K, and
//   Gershgorin on that gives  omega_max^2 <= max_i sum_{springs s of i} K_s (1/m_i + 1/sqrt(m_i m_j)),
//   2 z K / m for z equal springs: an upper bound, about twice the true value on lattices.
// - Lanczos (sharp, only when DT exceeds the Gershgorin limit): the largest Ritz value theta of A
//   (matrix-free, one gather over the springs per iteration) is a lower bound of omega_max^2, so
//   DT > 2 / sqrt(theta) is certainly unstable; the Ritz pair's residual r bounds the distance to
//   an eigenvalue, which gives the reported interval [theta, min(theta + r, Gershgorin)].
#pragma once

#include "model/system.hpp"

namespace culsm {

struct StabilityEstimate {
  real omega_max = 0;  // upper bound, rad per time unit
  real dt_max = 0;     // 2 / omega_max (infinite when nothing can vibrate)
};

// The Gershgorin bound.
StabilityEstimate estimate_stability(const System& sys);

struct SharpEstimate {
  real lambda_lo = 0;  // omega_max^2 >= lambda_lo (largest Ritz value, less round-off)
  real lambda_hi = 0;  // omega_max^2 <= lambda_hi when the Ritz pair has converged to the top
  int iterations = 0;
  bool converged = false;  // residual below tolerance, or an invariant subspace was found
  // Above dt_unstable the run certainly blows up; below dt_stable it does not (up to the window).
  real dt_unstable() const;
  real dt_stable() const;
};

// Lanczos on A from a fixed start vector (a hash of particle index and component), at most
// max_iterations products; the same System gives the same bits for any thread count (threads 0:
// as many as pay off). gershgorin is omega_max^2 of estimate_stability, the interval's cap. With
// dt > 0 it stops early once dt is clearly on one side of the interval.
SharpEstimate sharp_stability(const System& sys, real gershgorin, real dt = 0, int threads = 0,
                              int max_iterations = 100);

}  // namespace culsm
