// UnbranchedMath (backend/cuda/unbranched_math.cuh), the resident step's square root and
// division, against the device's own sqrt and / and the host's, bit for bit, wherever it says its
// result is exact; and that it says so for every input a spring's arithmetic produces, so the
// resident step really runs it. Skipped without a GPU.
#include <gtest/gtest.h>

#include <cuda_runtime.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "backend/cuda/unbranched_math.cuh"

using culsm::UnbranchedMath;

namespace {

enum class Op : int { sqrt = 0, div = 1 };

// Where the inputs come from (Source), per sample index.
enum class Source : int {
  bits = 0,      // any 64-bit pattern: every sign, exponent, NaN, inf, subnormal
  spring = 1,    // what spring_force_factor sees: r^2 around r0^2, k (r - r0) with k, r0 in [1e-3, 1e3]
  midpoint = 2,  // the double nearest to a rounding boundary: hardest for correct rounding
  edges = 3,     // products of edge values: zeros, subnormals, the fast paths' range limits, +-1 ulp
};

__host__ __device__ uint64_t splitmix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

__device__ double from_bits(uint64_t b) { return __longlong_as_double(static_cast<long long>(b)); }
__device__ uint64_t to_bits(double v) { return static_cast<uint64_t>(__double_as_longlong(v)); }
// A double in [2^lo, 2^hi) with a random mantissa.
__device__ double scaled(uint64_t r, int lo, int hi) {
  const int e = lo + static_cast<int>((r >> 52) % static_cast<uint64_t>(hi - lo));
  return ldexp(from_bits(0x3ff0000000000000ull | (r & 0xfffffffffffffull)), e);
}

__constant__ uint64_t kEdges[] = {
    0x0000000000000000ull, 0x8000000000000000ull, 0x0000000000000001ull, 0x000fffffffffffffull,  // 0, -0, subnormals
    0x0010000000000000ull, 0x034fffffffffffffull, 0x0350000000000000ull, 0x0360000000000000ull,  // sqrt, div limits
    0x035fffffffffffffull, 0x3ff0000000000000ull, 0x3fefffffffffffffull, 0x3ff0000000000001ull,  // 1 and neighbours
    0x3fffffffffffffffull, 0x7fdfffffffffffffull, 0x7fefffffffffffffull, 0x7ff0000000000000ull,  // large, inf
    0x7ff8000000000000ull, 0x0080000000000000ull, 0x7f80000000000000ull, 0x4000000000000000ull,  // NaN, q limits
};
constexpr int kEdgeCount = sizeof(kEdges) / sizeof(kEdges[0]);

__device__ void inputs(Op op, Source src, uint64_t seed, uint64_t i, double& a, double& b) {
  const uint64_t r = splitmix(seed ^ splitmix(i)), s = splitmix(r), t = splitmix(s);
  b = 1;
  switch (src) {
    case Source::bits:
      a = from_bits(r);
      b = from_bits(s);
      break;
    case Source::spring: {
      const double r0 = scaled(r, -10, 10), k = scaled(s, -10, 10);
      const double len = r0 * (0.5 + scaled(t, -60, 0));  // 0.5 r0 .. 1.5 r0, and very close to 0.5 r0
      const double len2 = len * len;
      if (op == Op::sqrt) {
        a = len2;
      } else {
        a = k * ((t & 1) ? len - r0 : r0 - len);
        b = len;
        if ((t & 0x1e) == 0) a = 0;  // at rest: r == r0
      }
      break;
    }
    case Source::midpoint: {
      // m + 1/2 (m a 53-bit integer) is a rounding boundary; its square (for sqrt) and its product
      // with b (for division) rounded to double are inputs whose results lie next to it.
      const double m = static_cast<double>((r >> 11) | (1ull << 52)) + 0.5;  // exact: 54 bits, m + 1/2
      const double mid = ldexp(m, static_cast<int>(t % 200) - 152);
      const double off = static_cast<double>(static_cast<int64_t>(s % 7) - 3);  // -3 .. 3 ulps
      if (op == Op::sqrt) {
        a = mid * mid;
      } else {
        b = scaled(s, -100, 100);
        a = mid * b;
      }
      a = from_bits(to_bits(a) + static_cast<uint64_t>(static_cast<int64_t>(off)));
      break;
    }
    case Source::edges: {
      const uint64_t e = kEdges[i % kEdgeCount], f = kEdges[(i / kEdgeCount) % kEdgeCount];
      const int64_t nudge = static_cast<int64_t>((i / (kEdgeCount * kEdgeCount)) % 5) - 2;  // -2 .. 2 ulps
      a = from_bits(e + static_cast<uint64_t>(nudge));
      b = from_bits(f ^ ((r & 1) << 63));
      break;
    }
  }
}

struct Tally {
  unsigned long long samples, exact, mismatched;
};

// Each thread its samples; the first `keep` samples' inputs and exactness go to the host, which
// recomputes them with its own sqrt and /.
__global__ void check(Op op, Source src, uint64_t seed, uint64_t n, uint64_t keep, double* ka, double* kb,
                      double* kgot, int* kexact, Tally* out) {
  unsigned long long exact = 0, mismatched = 0;
  const uint64_t stride = static_cast<uint64_t>(gridDim.x) * blockDim.x;
  for (uint64_t i = blockIdx.x * static_cast<uint64_t>(blockDim.x) + threadIdx.x; i < n; i += stride) {
    double a, b;
    inputs(op, src, seed, i, a, b);
    UnbranchedMath math;
    const double got = op == Op::sqrt ? math.sqrt_rn(a) : math.div_rn(a, b);
    const double want = op == Op::sqrt ? sqrt(a) : a / b;
    if (math.exact) {
      ++exact;
      // NaN results are never exact, so the bits decide
      if (to_bits(got) != to_bits(want)) ++mismatched;
    }
    if (i < keep) {
      ka[i] = a;
      kb[i] = b;
      kgot[i] = got;
      kexact[i] = math.exact;
    }
  }
  atomicAdd(&out->exact, exact);
  atomicAdd(&out->mismatched, mismatched);
}

bool have_gpu() {
  int count = 0;
  return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
}

struct Result {
  Tally tally{};
  uint64_t host_checked = 0, host_mismatched = 0;
};

Result run(Op op, Source src, uint64_t n) {
  constexpr uint64_t kKeep = 1 << 20;
  const uint64_t keep = n < kKeep ? n : kKeep;
  double *ka, *kb, *kgot;
  int* kexact;
  Tally* tally;
  EXPECT_EQ(cudaMalloc(&ka, keep * sizeof(double)), cudaSuccess);
  EXPECT_EQ(cudaMalloc(&kb, keep * sizeof(double)), cudaSuccess);
  EXPECT_EQ(cudaMalloc(&kgot, keep * sizeof(double)), cudaSuccess);
  EXPECT_EQ(cudaMalloc(&kexact, keep * sizeof(int)), cudaSuccess);
  EXPECT_EQ(cudaMalloc(&tally, sizeof(Tally)), cudaSuccess);
  EXPECT_EQ(cudaMemset(tally, 0, sizeof(Tally)), cudaSuccess);
  check<<<1024, 256>>>(op, src, 0x5eed0000u + static_cast<uint64_t>(src), n, keep, ka, kb, kgot, kexact, tally);
  EXPECT_EQ(cudaDeviceSynchronize(), cudaSuccess);
  Result res;
  EXPECT_EQ(cudaMemcpy(&res.tally, tally, sizeof(Tally), cudaMemcpyDeviceToHost), cudaSuccess);
  res.tally.samples = n;
  std::vector<double> a(keep), b(keep), got(keep);
  std::vector<int> exact(keep);
  EXPECT_EQ(cudaMemcpy(a.data(), ka, keep * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
  EXPECT_EQ(cudaMemcpy(b.data(), kb, keep * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
  EXPECT_EQ(cudaMemcpy(got.data(), kgot, keep * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
  EXPECT_EQ(cudaMemcpy(exact.data(), kexact, keep * sizeof(int), cudaMemcpyDeviceToHost), cudaSuccess);
  for (uint64_t i = 0; i < keep; ++i) {
    if (!exact[i]) continue;
    const double want = op == Op::sqrt ? std::sqrt(a[i]) : a[i] / b[i];
    ++res.host_checked;
    if (std::memcmp(&want, &got[i], sizeof(double)) != 0) ++res.host_mismatched;
  }
  for (void* ptr : {static_cast<void*>(ka), static_cast<void*>(kb), static_cast<void*>(kgot),
                    static_cast<void*>(kexact), static_cast<void*>(tally)})
    cudaFree(ptr);
  return res;
}

// The bits where exact; `min_exact`: the least fraction of samples it must call exact.
void expect_ieee(Op op, Source src, uint64_t n, double min_exact) {
  const Result r = run(op, src, n);
  const double fraction = static_cast<double>(r.tally.exact) / static_cast<double>(r.tally.samples);
  std::printf("unbranched %s, %s inputs: %llu samples, %.6f exact, %llu differ from the device's; host: %llu "
              "checked, %llu differ\n",
              op == Op::sqrt ? "sqrt" : "div",
              src == Source::bits ? "random-bit" : src == Source::spring ? "spring" : src == Source::midpoint ? "midpoint" : "edge",
              r.tally.samples, fraction, r.tally.mismatched, static_cast<unsigned long long>(r.host_checked),
              static_cast<unsigned long long>(r.host_mismatched));
  EXPECT_EQ(r.tally.mismatched, 0u);
  EXPECT_EQ(r.host_mismatched, 0u);
  EXPECT_GT(r.host_checked, 0u);
  EXPECT_GE(fraction, min_exact);
}

}  // namespace

// 2^28 samples a source (a fraction of a second on an H100). The least exact fractions: random
// bits reach the square root's fast path where positive, finite and above 2^-970 (48.7% of bit
// patterns) and the division's where |a| >= 2^-969, b is finite and 2^-1015 <= |a/b| < 2^1017
// (73.1%: numpy over 2e6 patterns); a spring's numbers (zero numerators among them) and the
// midpoints always. The edge values are there for their bits alone.
TEST(GpuUnbranchedMath, SquareRootIsIeeeBitForBit) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  expect_ieee(Op::sqrt, Source::bits, 1ull << 28, 0.48);
  expect_ieee(Op::sqrt, Source::spring, 1ull << 28, 1.0);
  expect_ieee(Op::sqrt, Source::midpoint, 1ull << 28, 1.0);
  expect_ieee(Op::sqrt, Source::edges, 5 * kEdgeCount * kEdgeCount * 64, 0.0);
}

TEST(GpuUnbranchedMath, DivisionIsIeeeBitForBit) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  expect_ieee(Op::div, Source::bits, 1ull << 28, 0.72);
  expect_ieee(Op::div, Source::spring, 1ull << 28, 1.0);
  expect_ieee(Op::div, Source::midpoint, 1ull << 28, 1.0);
  expect_ieee(Op::div, Source::edges, 5 * kEdgeCount * kEdgeCount * 64, 0.0);
}
