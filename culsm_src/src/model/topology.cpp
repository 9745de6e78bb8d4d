#include "model/topology.hpp"

#include <algorithm>

namespace culsm {

int adjacency_width(int64_t n, const std::vector<int32_t>& si, const std::vector<int32_t>& sj) {
  std::vector<int32_t> degree(static_cast<size_t>(n), 0);
  for (size_t s = 0; s < si.size(); ++s) {
    ++degree[si[s]];
    ++degree[sj[s]];
  }
  return n > 0 ? *std::max_element(degree.begin(), degree.end()) : 0;
}

Adjacency build_adjacency(int64_t n, const std::vector<int32_t>& si, const std::vector<int32_t>& sj) {
  Adjacency a;
  a.n = n;
  a.m = static_cast<int64_t>(si.size());
  a.width = adjacency_width(n, si, sj);
  a.entry.assign(static_cast<size_t>(a.width) * static_cast<size_t>(a.n), Adjacency::encode(a.m, 0));
  std::vector<int32_t> degree(static_cast<size_t>(a.n), 0);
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
