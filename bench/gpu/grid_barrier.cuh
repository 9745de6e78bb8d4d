// Grid barriers for a cooperative launch (every block co-resident), candidates that were timed
// against cooperative_groups' grid.sync() (each block's thread 0 fences with fence.sc, adds to
// one counter and polls that same counter): these order by release/acquire alone. Both passed
// the GPU tests as the resident step's barrier and both were slower there (H200, fifteenth
// session, bench/RESULTS.md; commit da1ff37 holds the engine's -DCULSM_GRID_BARRIER knob), so
// only the latency tool (step_latency.cu) keeps them, to time them on other cards. `count`
// points at kGridBarrierWords zeroed words, zeroed again before every launch.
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
