#include "model/stability.hpp"

#include <cmath>
#include <limits>

namespace culsm {

StabilityEstimate estimate_stability(const System& sys) {
  std::vector<real> row(static_cast<size_t>(sys.n()), 0);
  for (int64_t s = 0; s < sys.m(); ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    const int32_t i = sys.si[s], j = sys.sj[s];
    const real mi = sys.ptypes[sys.type[i]].mass, mj = sys.ptypes[sys.type[j]].mass;
    const real cross = sys.k[s] / std::sqrt(mi * mj);
    row[i] += sys.k[s] / mi + cross;
    row[j] += sys.k[s] / mj + cross;
  }
  real bound = 0;
  for (int64_t i = 0; i < sys.n(); ++i) {
    const auto& pt = sys.ptypes[sys.type[i]];
    const bool all_fixed = pt.fixed[0] && pt.fixed[1] && (sys.dim == 2 || pt.fixed[2]);
    if (!all_fixed) bound = std::max(bound, row[i]);
  }
  StabilityEstimate e;
  e.omega_max = std::sqrt(bound);
  e.dt_max = bound > 0 ? 2 / e.omega_max : std::numeric_limits<real>::infinity();
  return e;
}

}  // namespace culsm
