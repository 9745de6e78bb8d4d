#include "model/topology.hpp"

#include <algorithm>

namespace culsm {

Adjacency build_adjacency(int64_t n, const std::vector<int32_t>& si, const std::vector<int32_t>& sj) {
  Adjacency a;
  a.n = n;
  a.m = static_cast<int64_t>(si.size());
  std::vector<int32_t> degree(static_cast<size_t>(a.n), 0);
  for (int64_t s = 0; s < a.m; ++s) {
    ++degree[si[s]];
    ++degree[sj[s]];
  }
  a.width = a.n > 0 ? *std::max_element(degree.begin(), degree.end()) : 0;
  a.entry.assign(static_cast<size_t>(a.width) * static_cast<size_t>(a.n), Adjacency::encode(a.m, 0));
  std::fill(degree.begin(), degree.end(), 0);
  for (int64_t s = 0; s < a.m; ++s) {
    const int32_t ends[2] = {si[s], sj[s]};
    for (int e = 0; e < 2; ++e) {
      const int32_t i = ends[e];
      a.entry[static_cast<size_t>(degree[i]) * a.n + i] = Adjacency::encode(s, e);
      ++degree[i];
    }
  }
  return a;
}

}  // namespace culsm
