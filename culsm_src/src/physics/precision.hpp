// Precision types and the host/device qualifier, defined once for the whole engine.
#pragma once

#include <cmath>

#if defined(__CUDACC__)
#define CULSM_HD __host__ __device__ __forceinline__
#else
#define CULSM_HD inline
#endif

// Complete unrolling of the short loops over components and slots, requested before
// vectorisation so the CPU compiler sees straight-line code across particles.
#if defined(__CUDACC__)  // both nvcc passes; the host pass hides it from gcc (CMakeLists.txt)
#define CULSM_UNROLL _Pragma("unroll")
#elif defined(__clang__)
#define CULSM_UNROLL _Pragma("clang loop unroll(full)")
#elif defined(__GNUC__)
#define CULSM_UNROLL _Pragma("GCC unroll 16")
#else
#define CULSM_UNROLL
#endif

namespace culsm {

// Float64 everywhere by default: the spring stretch r - R0 is a small difference of large
// coordinates, so it needs the full mantissa (see issue 3 for the mixed-precision mode).
using real = double;

// Spatial dimension is a compile-time parameter of every kernel so 2D scenes carry no z arrays.
constexpr int kMaxDim = 3;

CULSM_HD bool is_finite(real v) {
#if defined(__CUDA_ARCH__)
  return isfinite(v);
#else
  return std::isfinite(v);
#endif
}

}  // namespace culsm
