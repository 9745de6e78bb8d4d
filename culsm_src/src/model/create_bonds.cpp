#include "model/create_bonds.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_set>

#include <stdexcept>

namespace culsm {
namespace {

uint64_t pair_key(int32_t a, int32_t b) {
  const auto lo = static_cast<uint64_t>(std::min(a, b)), hi = static_cast<uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

// The candidates sorted by cell (each cell's in index order) and a way to find a run of cells.
// Dense (a start offset per cell, a counting sort) where the cells are not many more than the
// candidates; sparse (binary search over the sorted cell indices) where they are: two clamp columns
// at opposite ends of a specimen span a box of mostly empty cells, which a dense list would have
// to allocate.
class CellList {
 public:
  CellList(const std::vector<int64_t>& cell_of, const std::vector<int32_t>& particle, int64_t cells)
      : dense_(cells <= 4 * static_cast<int64_t>(cell_of.size()) + 64), sorted_(cell_of.size()) {
    if (dense_) {
      start_.assign(static_cast<size_t>(cells) + 1, 0);
      for (const int64_t c : cell_of) ++start_[static_cast<size_t>(c) + 1];
      for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
      std::vector<int64_t> next(start_.begin(), start_.end() - 1);
      for (size_t k = 0; k < cell_of.size(); ++k) sorted_[static_cast<size_t>(next[cell_of[k]]++)] = particle[k];
      return;
    }
    std::vector<std::pair<int64_t, int32_t>> by_cell(cell_of.size());
    for (size_t k = 0; k < cell_of.size(); ++k) by_cell[k] = {cell_of[k], particle[k]};
    std::sort(by_cell.begin(), by_cell.end());
    key_.resize(by_cell.size());
    for (size_t k = 0; k < by_cell.size(); ++k) std::tie(key_[k], sorted_[k]) = by_cell[k];
  }

  // The particles of cells first..last.
  std::pair<const int32_t*, const int32_t*> range(int64_t first, int64_t last) const {
    if (dense_) return {sorted_.data() + start_[first], sorted_.data() + start_[last + 1]};
    const auto lo = std::lower_bound(key_.begin(), key_.end(), first);
    const auto hi = std::upper_bound(lo, key_.end(), last);
    return {sorted_.data() + (lo - key_.begin()), sorted_.data() + (hi - key_.begin())};
  }

 private:
  bool dense_;
  std::vector<int32_t> sorted_;
  std::vector<int64_t> start_;  // dense: cell c's particles are sorted_[start_[c], start_[c + 1])
  std::vector<int64_t> key_;    // sparse: the cell of each of sorted_
};

}  // namespace

int64_t create_bonds(System& sys, int ti, int tj, int spring_type, real rmin, real rmax) {
  const int dim = sys.dim;
  std::vector<int32_t> cand;
  for (int64_t i = 0; i < sys.n(); ++i)
    if (sys.type[i] == ti || sys.type[i] == tj) cand.push_back(static_cast<int32_t>(i));
  if (cand.empty()) return 0;

  // Cell list over the candidates' bounding box, cell edge rmax, so partners are in the 3^dim
  // surrounding cells.
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  std::array<int64_t, 3> nc{1, 1, 1};
  double total_cells = 1;
  for (int d = 0; d < dim; ++d) {
    lo[d] = hi[d] = sys.x[d][cand[0]];
    for (const int32_t i : cand) {
      lo[d] = std::min(lo[d], sys.x[d][i]);
      hi[d] = std::max(hi[d], sys.x[d][i]);
    }
    const double cells = std::floor((hi[d] - lo[d]) / rmax) + 1;
    total_cells *= cells;
    nc[d] = static_cast<int64_t>(std::min(cells, 9e18));
  }
  if (!(total_cells < 9e18))  // cell indices must fit in 64 bits
    throw std::invalid_argument("RMAX is too small for the particles' extent (more than 9e18 cells)");
  auto cell_coord = [&](int32_t i, int d) {
    return std::min<int64_t>(nc[d] - 1, static_cast<int64_t>((sys.x[d][i] - lo[d]) / rmax));
  };
  auto cell_index = [&](const std::array<int64_t, 3>& c) { return (c[2] * nc[1] + c[1]) * nc[0] + c[0]; };
  std::vector<int64_t> cell_of(cand.size());
  for (size_t c = 0; c < cand.size(); ++c) {
    std::array<int64_t, 3> cc{0, 0, 0};
    for (int d = 0; d < dim; ++d) cc[d] = cell_coord(cand[c], d);
    cell_of[c] = cell_index(cc);
  }
  const CellList cells(cell_of, cand, static_cast<int64_t>(total_cells));

  // Pairs already joined. A new spring joins one particle of type ti and one of type tj, so only
  // an existing spring with that pair of types can join the same two particles: a script of one
  // create_bonds per type pair (the usual one) builds no set at all.
  auto types_match = [&](int32_t i, int32_t j) {
    return (sys.type[i] == ti && sys.type[j] == tj) || (sys.type[i] == tj && sys.type[j] == ti);
  };
  std::unordered_set<uint64_t> existing;
  for (int64_t s = 0; s < sys.m(); ++s)
    if (types_match(sys.si[s], sys.sj[s])) existing.insert(pair_key(sys.si[s], sys.sj[s]));

  const real rmin2 = rmin * rmin, rmax2 = rmax * rmax;
  std::vector<std::pair<int32_t, int32_t>> found;
  for (const int32_t i : cand) {
    std::array<int64_t, 3> ci{0, 0, 0};
    for (int d = 0; d < dim; ++d) ci[d] = cell_coord(i, d);
    // The three cells dx = -1..1 of a row are consecutive indices: one search per row.
    for (int64_t dz = (dim == 3 ? -1 : 0); dz <= (dim == 3 ? 1 : 0); ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const int64_t cy = ci[1] + dy, cz = ci[2] + dz;
        if (cy < 0 || cy >= nc[1] || cz < 0 || cz >= nc[2]) continue;
        const int64_t first = cell_index({std::max<int64_t>(0, ci[0] - 1), cy, cz});
        const int64_t last = cell_index({std::min<int64_t>(nc[0] - 1, ci[0] + 1), cy, cz});
        const auto [begin, end] = cells.range(first, last);
        for (const int32_t* it = begin; it != end; ++it) {
          const int32_t j = *it;
          if (j <= i) continue;  // each unordered pair once
          if (!types_match(i, j)) continue;
          real r2 = 0;
          for (int d = 0; d < dim; ++d) {
            const real dd = sys.x[d][j] - sys.x[d][i];
            r2 += dd * dd;
          }
          if (r2 < rmin2 || r2 > rmax2) continue;
          if (!existing.empty() && existing.count(pair_key(i, j))) continue;
          found.emplace_back(i, j);
        }
      }
  }
  std::sort(found.begin(), found.end());
  for (const auto& [i, j] : found) {
    sys.si.push_back(i);
    sys.sj.push_back(j);
    sys.stype.push_back(spring_type);
    sys.k.push_back(0);
    sys.r0.push_back(0);
    sys.cutoff_code.push_back(0);
  }
  return static_cast<int64_t>(found.size());
}

}  // namespace culsm
