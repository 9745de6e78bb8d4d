// Per-particle spring adjacency for the deterministic force gather.
//
// Each particle sums the forces of its own springs in a fixed slot order, so no two threads ever
// add into the same particle and no floating-point atomics are needed: results do not depend on
// thread count or scheduling. The table is ELLPACK-style (a fixed number of slots per particle,
// width = the largest degree) in slot-major order, entry[k * n + i] for slot k of particle i, so
// that consecutive particles read consecutive entries (SIMD lanes on the CPU, coalesced loads on
// the GPU). An entry is 2 s + e: spring s, e = 0 when the particle is the spring's first end
// (force +f d), e = 1 when it is the second (force -f d). Unused slots point at a padding spring
// with index m whose force is always zero.
#pragma once

#include <cstdint>
#include <vector>

#include "model/system.hpp"

namespace culsm {

struct Adjacency {
  int64_t n = 0;      // particles
  int64_t m = 0;      // springs; spring index m is the zero-force padding spring
  int width = 0;      // slots per particle
  std::vector<int32_t> entry;  // width * n entries, slot-major

  static int32_t encode(int64_t spring, int end) { return static_cast<int32_t>(2 * spring + end); }
};

// The largest number of springs at one particle: the adjacency's width.
int adjacency_width(int64_t n, const std::vector<int32_t>& si, const std::vector<int32_t>& sj);

// Slots are filled in increasing spring index, so the summation order is a property of the input.
Adjacency build_adjacency(int64_t n, const std::vector<int32_t>& si, const std::vector<int32_t>& sj);

}  // namespace culsm
