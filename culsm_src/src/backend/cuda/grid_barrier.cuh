// Grid barriers for a cooperative launch (every block co-resident), alternatives to
// cooperative_groups' grid.sync(), which has each block's thread 0 fence (fence.sc), add to one
// counter and poll that same counter. These order by release/acquire alone. Shared by the
// resident step (cuda_backend.cu, -DCULSM_GRID_BARRIER=1 or 2) and the latency tool
// (bench/gpu/step_latency.cu), so both time the same barrier. `count` points at
// kGridBarrierWords zeroed words, zeroed again before every launch.
#pragma once

#include <cuda/atomic>

namespace culsm {

constexpr int kGridBarrierWords = 64;  // two 128-byte lines: the arrivals, the flag

// Each block adds 1 (release) to a counter that never resets within a launch and polls it
// (acquire) until it reaches the number of blocks times the barriers passed; a difference, so
// a wrap past 2^32 does not matter.
struct CountBarrier {
  unsigned* count;
  unsigned target = 0;
  __device__ void operator()() {
    __syncthreads();  // with thread 0's release, publishes the whole block's writes
    target += gridDim.x;
    if (threadIdx.x == 0) {
      cuda::atomic_ref<unsigned, cuda::thread_scope_device> arrived(*count);
      arrived.fetch_add(1, cuda::memory_order_release);
      while (static_cast<int>(arrived.load(cuda::memory_order_acquire) - target) < 0) {
      }
    }
    __syncthreads();  // with thread 0's acquire, every block's writes are visible to the block
  }
};

// The polls go to another line (count[32]) than the arrivals (count[0]), so they do not queue
// behind the atomics at L2: the last block to arrive (its fetch_add reads every other block's
// release) stores the barrier's number into the flag (release).
struct FlagBarrier {
  unsigned* count;
  unsigned passed = 0;
  __device__ void operator()() {
    __syncthreads();
    ++passed;
    if (threadIdx.x == 0) {
      cuda::atomic_ref<unsigned, cuda::thread_scope_device> arrived(count[0]), flag(count[32]);
      if (arrived.fetch_add(1, cuda::memory_order_acq_rel) == passed * gridDim.x - 1)
        flag.store(passed, cuda::memory_order_release);
      else
        while (flag.load(cuda::memory_order_acquire) != passed) {
        }
    }
    __syncthreads();
  }
};

}  // namespace culsm
