// The CUDA side of minimisation and quasi-static loading: the passes of kernel_data.hpp and the
// control of physics/fire.hpp, with the control state in device memory so that iterations run
// back to back without the host; the host reads the stop flag once per chunk of iterations
// (CudaBackend::minimize). Every kernel of an iteration returns at once after the stop, so the
// iterations a chunk launches past it change nothing. The reductions are fire_tree's: a block of
// kFireBlock particles per CUDA block, then the block partials in groups of kFireBlock, in the
// pairing the CPU backend runs, so both give the same bits.
#pragma once

#include <cuda_runtime.h>

#include "backend/kernel_data.hpp"
#include "physics/fire.hpp"

namespace culsm {

// The device-resident state of one minimisation: the control, and the sums of the last force pass.
struct FireDevice {
  FireControl ctl;
  FireSums sums;
};

// t[0..kFireBlock) of shared memory into t[0], with fire_tree's pairing.
__device__ inline void fire_tree_shared(FireSums* t) {
  const int k = static_cast<int>(threadIdx.x);
  for (int stride = kFireBlock / 2; stride > 0; stride /= 2) {
    __syncthreads();
    if (k < stride) fire_combine(t[k], t[k + stride]);
  }
  __syncthreads();
}

// Forces at the current positions, one block's terms into partial[blockIdx.x]. restart: the pass
// after an uphill step's half step back (only then, and with vmax of dt F / m).
template <int D>
__global__ void __launch_bounds__(kFireBlock) fire_force_kernel(KernelData<D> p, const FireDevice* fire, bool restart,
                                                                FireSums* partial) {
  if (fire->ctl.stop != FireStop::running || (restart && !fire->ctl.restart)) return;
  __shared__ FireSums t[kFireBlock];
  const int64_t i = static_cast<int64_t>(blockIdx.x) * kFireBlock + threadIdx.x;
  t[threadIdx.x] = i < p.n ? relax_force_body(p, i, restart ? fire->ctl.dt : real(0)) : FireSums{};
  fire_tree_shared(t);
  if (threadIdx.x == 0) partial[blockIdx.x] = t[0];
}

// The block partials reduced in place in groups of kFireBlock until one is left, by one block.
__device__ inline FireSums fire_reduce_partials(FireSums* partial, int64_t count) {
  __shared__ FireSums t[kFireBlock];
  while (count > 1) {
    const int64_t groups = (count + kFireBlock - 1) / kFireBlock;
    for (int64_t g = 0; g < groups; ++g) {
      const int64_t k = g * kFireBlock + threadIdx.x;
      t[threadIdx.x] = k < count ? partial[k] : FireSums{};
      fire_tree_shared(t);
      if (threadIdx.x == 0) partial[g] = t[0];  // g <= every index the next groups read
      __syncthreads();
    }
    count = groups;
  }
  return partial[0];
}

enum class FireStage { start, limit, end };

// The control after a force pass, on one block: start (a new minimisation), limit (after a
// restart's force pass: the move's time step), end (stopping rules; the sums kept for the next
// iteration's start).
__global__ void __launch_bounds__(kFireBlock) fire_control_kernel(FireDevice* fire, FireSums* partial, int64_t blocks,
                                                                  FireStage stage, FireParams prm, real ftol, real etol,
                                                                  int64_t maxiter) {
  if (stage != FireStage::start &&
      (fire->ctl.stop != FireStop::running || (stage == FireStage::limit && !fire->ctl.restart)))
    return;
  const FireSums s = fire_reduce_partials(partial, blocks);
  if (threadIdx.x != 0) return;
  if (stage == FireStage::start) fire->ctl = fire_start(prm, ftol, etol, maxiter, s.energy);
  else if (stage == FireStage::limit) fire_limit(fire->ctl, s.vmax);
  else fire_end(fire->ctl, s);
  fire->sums = s;
}

// Start of an iteration from the last force pass's sums; without a restart the move's time step
// follows from the current velocities at once.
__global__ void fire_begin_kernel(FireDevice* fire) {
  FireControl& c = fire->ctl;
  if (c.stop != FireStop::running) return;
  fire_begin(c, fire->sums);
  if (c.stop == FireStop::running && !c.restart) fire_limit(c, fire->sums.vmax);
}

template <int D>
__global__ void fire_back_kernel(KernelData<D> p, const FireDevice* fire) {
  const FireControl& c = fire->ctl;
  if (c.stop != FireStop::running || !c.restart) return;
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) fire_back_body(p, i, c.dt, c.prm.halfstepback);
}

template <int D>
__global__ void fire_move_kernel(KernelData<D> p, const FireDevice* fire) {
  const FireControl& c = fire->ctl;
  if (c.stop != FireStop::running) return;
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) fire_move_body(p, i, c.dtv, c.mix, c.scale1, c.scale2);
}

template <int D>
__global__ void zero_velocity_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n)
    for (int c = 0; c < D; ++c) p.v[c][i] = 0;
}

template <int D>
__global__ void increment_kernel(KernelData<D> p, real dload, bool extrapolate) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) increment_body(p, i, dload, extrapolate);
}

template <int D>
__global__ void forget_increment_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) forget_increment_body(p, i);
}

// Springs beyond their limit: how many, and the largest r^2 / RC^2 as its bits (positive doubles
// order as their bit patterns, so an integer atomicMax is exact). scan[0] count, scan[1] bits.
template <int D>
__global__ void overstretch_scan_kernel(KernelData<D> p, unsigned long long* scan) {
  const int64_t s = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (s >= p.m) return;
  const real over = overstretch_body(p, s);
  if (over <= 0) return;
  atomicAdd(&scan[0], 1ull);
  atomicMax(&scan[1], static_cast<unsigned long long>(__double_as_longlong(over)));
}

// policy one: the first spring with the largest ratio (scan[2], atomicMin); all: every one breaks.
template <int D>
__global__ void overstretch_break_kernel(KernelData<D> p, unsigned long long* scan, bool all) {
  const int64_t s = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (s >= p.m) return;
  const real over = overstretch_body(p, s);
  if (over <= 0) return;
  if (all) p.code[s] = 0;
  else if (static_cast<unsigned long long>(__double_as_longlong(over)) == scan[1])
    atomicMin(&scan[2], static_cast<unsigned long long>(s));
}

__global__ void break_one_kernel(real* code, const unsigned long long* scan) {
  if (scan[0] > 0) code[scan[2]] = 0;  // none beyond: scan[2] is still its initial ~0
}

}  // namespace culsm
