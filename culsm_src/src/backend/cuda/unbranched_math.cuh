// Float64 square root and division for the spring law (physics/spring_law.hpp's `Math`), written
// as the fast paths that nvcc 13.0 itself emits for `sqrt(a)` and `a / b` on sm_90, instruction
// for instruction (SASS: the MUFU.RSQ64H / MUFU.RCP64H seed, then DMUL and DFMA), but without the
// branch to the slow path that follows each one. That branch is why a thread's springs ran in
// series: ptxas does not schedule one spring's arithmetic across the previous spring's branch,
// and six independent factors took 5.4x one (bench/RESULTS.md, thirteenth session). Without it,
// a particle's springs overlap.
//
// Same bits: where nvcc's code takes its fast path, that path's result is the correctly rounded
// IEEE result (CUDA's float64 sqrt and division are IEEE round-to-nearest), and this is the same
// sequence of correctly rounded operations on the same seed. Each operation checks the condition
// under which nvcc's code takes its fast path (or a stricter one) and clears `exact` where it
// fails; the caller then repeats the evaluation with sqrt and / (kernel_data.hpp,
// sum_slot_forces). tests/culsm/test_unbranched_math.cu compares both with the device's own sqrt
// and / bit for bit, over random and edge-case inputs.
#pragma once

#include <cstdint>

#include "physics/precision.hpp"

namespace culsm {

struct UnbranchedMath {
  bool exact = true;  // every result so far is the IEEE one

  __device__ __forceinline__ real sqrt_rn(real a) {
    const uint32_t hi = static_cast<uint32_t>(__double2hiint(a));
    // nvcc's fast-path test: a positive, normal, at least 2^-970 and finite.
    const uint32_t shifted = hi + 0xfcb00000u;
    exact &= shifted < 0x7ca00000u;
    // The seed: MUFU.RSQ64H of the high word; nvcc's code leaves `shifted` in the low word.
    const real y0 = __hiloint2double(__double2hiint(rsqrt_seed(a)), static_cast<int>(shifted));
    const real e = __fma_rn(a, -__dmul_rn(y0, y0), 1.0);                       // 1 - a y0^2
    const real y = __fma_rn(__fma_rn(e, 0.375, 0.5), __dmul_rn(y0, e), y0);  // 1/sqrt(a)
    const real s = __dmul_rn(a, y);
    const real half_y = __hiloint2double(__double2hiint(y) - 0x00100000, __double2loint(y));  // y / 2
    return __fma_rn(__fma_rn(s, -s, a), half_y, s);
  }

  __device__ __forceinline__ real div_rn(real a, real b) {
    const real y0 = __hiloint2double(__double2hiint(rcp_seed(b)), 1);  // MUFU.RCP64H; low word 1, as nvcc's
    const real e0 = __fma_rn(-b, y0, 1.0);
    const real y1 = __fma_rn(y0, __fma_rn(e0, e0, e0), y0);
    const real y = __fma_rn(y1, __fma_rn(-b, y1, 1.0), y1);  // 1/b
    const real q0 = __dmul_rn(a, y);
    const real q = __fma_rn(y, __fma_rn(-b, q0, a), q0);
    const uint32_t a_hi = static_cast<uint32_t>(__double2hiint(a));
    const uint32_t b_hi = static_cast<uint32_t>(__double2hiint(b));
    const uint32_t a_abs = a_hi & 0x7fffffffu;
    const uint32_t q_abs = static_cast<uint32_t>(__double2hiint(q)) & 0x7fffffffu;
    // nvcc's fast-path test reads the high words as float32: |a| >= 2^-120 (0x03600000), b's
    // finite, and |q|'s above 0x00100000 and not NaN. Stricter here, so as not to lean on how
    // float32 subnormals compare: |q|'s a normal, finite float32.
    const bool fast = a_abs >= 0x03600000u && (b_hi & 0x7f800000u) != 0x7f800000u && q_abs >= 0x00800000u &&
                      q_abs < 0x7f800000u;
    // A zero numerator (a spring at its rest length) leaves nvcc's fast path; IEEE's +-0 / b for
    // a normal b is the zero of sign(a) xor sign(b).
    const uint32_t b_exp = b_hi & 0x7ff00000u;
    const bool zero = a_abs == 0 && __double2loint(a) == 0 && b_exp != 0 && b_exp != 0x7ff00000u;
    exact &= fast | zero;
    return zero ? __hiloint2double(static_cast<int>((a_hi ^ b_hi) & 0x80000000u), 0) : q;
  }

 private:
  // The bare approximations (MUFU.RSQ64H, MUFU.RCP64H of the high word; low word 0).
  __device__ __forceinline__ static real rsqrt_seed(real a) {
    real out;
    asm("rsqrt.approx.ftz.f64 %0, %1;" : "=d"(out) : "d"(a));
    return out;
  }
  __device__ __forceinline__ static real rcp_seed(real b) {
    real out;
    asm("rcp.approx.ftz.f64 %0, %1;" : "=d"(out) : "d"(b));
    return out;
  }
};

}  // namespace culsm
