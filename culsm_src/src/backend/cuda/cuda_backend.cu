// CUDA backend: the shared kernel bodies (backend/kernel_data.hpp), one thread per spring and one
// per particle. Batches of steps are captured once into a CUDA graph and replayed, so a batch
// costs one launch and no host synchronisation. Determinism: every kernel writes only its own
// elements; floating-point reductions sum fixed blocks in a fixed tree order (no float atomics);
// only integer counters use atomics, which are exact.
#include <cooperative_groups.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <future>
#include <utility>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "backend/backend.hpp"
#include "backend/device_arrays.hpp"
#include "backend/cuda/cluster_launch.hpp"
#include "backend/cuda/fire_kernels.cuh"
#include "backend/kernel_data.hpp"
#include "io/errors.hpp"

namespace culsm {
namespace {

#define CULSM_CUDA_CHECK(call)                                                                  \
  do {                                                                                          \
    const cudaError_t err_ = (call);                                                            \
    if (err_ != cudaSuccess)                                                                    \
      throw Error(kExitDevice, std::string("CUDA error in ") + #call + ": " + cudaGetErrorString(err_)); \
  } while (0)

constexpr int kBlock = 256;
constexpr int kReduceBlock = 256;       // threads per reduction block (power of two)
constexpr int64_t kMaxGraphSteps = 1000;  // longer batches replay several graphs (same bits)
// Threads per block of the persistent batch: small blocks spread a small scene over more SMs.
// A build-time knob (-DCULSM_PERSISTENT_BLOCK=N in CMAKE_CUDA_FLAGS) for timing other sizes.
#ifndef CULSM_PERSISTENT_BLOCK
#define CULSM_PERSISTENT_BLOCK 128
#endif
constexpr int kPersistentBlock = CULSM_PERSISTENT_BLOCK;
static_assert(kPersistentBlock >= 32 && kPersistentBlock <= 1024 && kPersistentBlock % 32 == 0,
              "CULSM_PERSISTENT_BLOCK: a multiple of the warp size, at most 1024");
int blocks_for(int64_t count) { return static_cast<int>((count + kBlock - 1) / kBlock); }
// Blocks of a persistent batch at one thread per particle (before capping at what fits).
int64_t persistent_blocks_for(int64_t n) { return (n + kPersistentBlock - 1) / kPersistentBlock; }

// Threads per particle the resident batch is compiled for, most first (resident_batch). More
// lanes cut each thread's chain of springs, but past about 3 blocks of 256 per SM the SMs' issue
// slots cost more than that saves: `auto` takes the most lanes whose threads are at most
// kResidentThreadsPerSm per SM (the fastest at 6k-47k, H200, fourteenth session,
// bench/RESULTS.md); --lanes N the most up to N that the card holds co-resident.
// The grid barrier costs by blocks (H100, sixteenth session: grid.sync 1.05 us on 132 blocks
// of 256, 1.38 on 375), and a step lasts as long as its busiest SM's threads. So 2-8 lanes run
// spread: at most one block per SM, the threads split evenly in blocks of up to kSpreadBlock,
// from a build bounded there (80 registers for one block per SM). Against blocks of 256 (up to
// 3 per SM), us per step (H100, sixteenth session, bench/RESULTS.md): 6k 1.93 against 2.01,
// 12k 2.26 against 2.37, 24k 2.68 against 2.95, 47k 3.22 against 3.48; blocks of 1024 (64
// registers, spills) were slower everywhere. Where that build spills, or holds no such block,
// the lanes run in blocks of 256, several per SM. One lane runs in blocks of 128, its scenes the
// largest: 256 was slower there (47k, H200: 3.98 against 3.67 us, fourteenth session).
constexpr int kResidentLanes[] = {8, 4, 2, 1};
constexpr int64_t kResidentThreadsPerSm = 3 * 256;
constexpr int kSpreadBlock = 768;
constexpr int resident_block(int lanes) { return lanes > 1 ? 2 * kPersistentBlock : kPersistentBlock; }
static_assert(resident_block(2) <= 1024, "CULSM_PERSISTENT_BLOCK: at most 512 (the resident batch doubles it)");
int64_t blocks_of(int64_t threads, int block) { return (threads + block - 1) / block; }
// The spread block for `threads` threads on `sms` SMs: their even share in whole warps, and no
// fewer than 256 (3k particles at 8 lanes: 126 blocks of 192 were 1.5% slower than 94 of 256).
int spread_block(int64_t threads, int sms) {
  return static_cast<int>(std::max<int64_t>(resident_block(2), (blocks_of(threads, sms) + 31) / 32 * 32));
}

template <int D>
__global__ void spring_kernel(KernelData<D> p) {
  const int64_t s = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (s < p.m) spring_body(p, s);
}

template <int D, int W, StepEnd End>
__global__ void particle_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) particle_body<D, W, End>(p, i);
}

// Blocks of kBlock threads the fused kernel's registers must leave room for on one SM
// (__launch_bounds__' second argument; -DCULSM_FUSED_MIN_BLOCKS=N in CMAKE_CUDA_FLAGS). 4 caps
// the kernel at 64 registers (a few bytes of spill) for 50% occupancy instead of 37.5% at the
// compiler's free choice (0: 70-72 registers, 3 blocks of 256): 1.13x-1.17x per step at 1M and
// 4M in float64 and mixed, where the load stalls dominate, and 4-10% slower at 12k-47k, where
// `auto` runs the resident batch in float64 (2D scenes, H200, eleventh session,
// bench/RESULTS.md; 3D scenes pass the GPU tests with it but were not timed).
#ifndef CULSM_FUSED_MIN_BLOCKS
#define CULSM_FUSED_MIN_BLOCKS 4
#endif
#if CULSM_FUSED_MIN_BLOCKS > 0
#define CULSM_FUSED_BOUNDS __launch_bounds__(kBlock, CULSM_FUSED_MIN_BLOCKS)
#else
#define CULSM_FUSED_BOUNDS __launch_bounds__(kBlock)
#endif

// 32-bit thread index: n < 2^31, and the grid of blocks_for(n) blocks stays below 2^32 threads.
template <int D, int W, StepEnd End, bool Mixed>
__global__ void CULSM_FUSED_BOUNDS fused_kernel(KernelData<D> p) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < p.n) fused_particle_body<D, W, End, Mixed>(p, static_cast<BodyIndex>(i));
}

// A whole fused batch in one cooperative launch (StepChoice::persistent): fused_batch_body
// (kernel_data.hpp, the CPU's batch too), each thread striding over the elements of every pass,
// grid.sync() as its barrier. The graph (enqueue_fused_batch) launches the same passes as one
// kernel each; where a step takes a few microseconds the gap between graph nodes costs as much
// as the step, and a barrier among co-resident blocks costs less.
template <int D, int W, bool Mixed>
__global__ void __launch_bounds__(kPersistentBlock) persistent_batch_kernel(KernelData<D> p, int64_t nsteps) {
  namespace cg = cooperative_groups;
  const cg::grid_group grid = cg::this_grid();
  const int64_t first = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  const int64_t stride = static_cast<int64_t>(gridDim.x) * blockDim.x;
  const auto share = [first, stride](int64_t count, const auto& fn) {
    for (int64_t k = first; k < count; k += stride) fn(k);
  };
  fused_batch_body<D, W, Mixed>(p, nsteps, share, [&grid] { grid.sync(); });
}

// The persistent batch for a scene the card holds at G threads ("lanes") per particle (float64, a
// compiled width): each lane keeps its particle's position, velocity and type data, and its own
// slots' words, in registers for the whole batch, and the parameter sets in shared memory, so a
// step reads only the neighbours' positions and writes its own. Lane q of a particle evaluates
// slots q, q + G, ...: at one lane per particle a step waits for each of its springs in turn
// (a square root and a division in float64, 110 ns each, which the compiler does not overlap
// across their slow-path branches: bench/RESULTS.md, thirteenth session), and 12k particles
// leave an SM four warps to hide that. With G > 1 the products reach every lane by shuffles,
// summed in slot order; every lane runs finish_component on the same values and lane 0 stores.
// Same arithmetic in the same order as fused_batch_body (finish_component, sum_slot_forces), so
// the same bits for every G. Two kernels run it, differing in how positions travel between steps
// (`Exchange`) and in the barrier between steps:
//   bind(k, j)          the lane's k-th slot's neighbour is particle j (once per batch);
//   publish(c, x)       this particle's component c into the buffer the next step reads;
//   read(k, c, w)       the neighbour's component c in the buffer this step reads (w: the word);
//   flip()              the buffer written becomes the one read.
template <int D, int W, int G, class Exchange, class Barrier>
__device__ void resident_batch(const KernelData<D>& p, int64_t nsteps, int nsets, bool mine, int32_t i, int q,
                               Exchange& ex, Barrier barrier) {
  static_assert(32 % G == 0, "a particle's lanes lie in one warp");
  constexpr int K = (W + G - 1) / G;  // slots per lane
  __shared__ SlotParams table[kSlotTypeMask + 1];
  for (int k = threadIdx.x; k < nsets; k += blockDim.x) table[k] = p.slot_params[k];
  const int32_t n = static_cast<int32_t>(p.n);
  const auto has = [q](int k) { return q + k * G < W; };  // always, at G = 1 (q = 0)
  // With G > 1 every lane of a warp runs the steps (the shuffles want them all); a lane past
  // the last particle computes on zeros and stores nothing.
  const bool runs = mine || G > 1;
  real x[D] = {}, v[D] = {}, f[D] = {}, h = 0, vfix[D] = {};
  int32_t mask = 0, w[K] = {};
  if (mine) {
    const int32_t t = p.type[i];
    h = p.half_dt_over_m[t];
    mask = p.fixed_mask[t];
    CULSM_UNROLL
    for (int k = 0; k < K; ++k) {
      if (!has(k)) continue;
      w[k] = p.word[(q + k * G) * n + i];
      ex.bind(k, i + (w[k] >> kSlotOffsetShift));  // slot_neighbour
    }
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) {
      vfix[c] = p.v_fixed[3 * t + c];
      x[c] = p.x[c][i];
      v[c] = p.v[c][i];
      initial_integrate(x[c], v[c], p.f[c][i], h, p.dt, (mask >> c) & 1u, vfix[c]);  // initial_body
    }
  }
  if constexpr (G > 1) __syncwarp();  // the lanes have read p.x[.][i] before lane 0 may overwrite it
  if (mine && q == 0) {
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) ex.publish(c, x[c]);
  }
  ex.flip();
  // One evaluation of particle i's springs from the positions read this step; broken flags stay in w.
  const auto force = [&](real out[D]) {
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) out[c] = 0;
    if constexpr (G == 1) {
      real d[W][D];
      CULSM_UNROLL
      for (int slot = 0; slot < W; ++slot) {
        CULSM_UNROLL
        for (int c = 0; c < D; ++c) d[slot][c] = ex.read(slot, c, w[slot]) - x[c];
      }
      const uint32_t breaks = sum_slot_forces<D, W>(w, d, table, out);
      CULSM_UNROLL
      for (int slot = 0; slot < W; ++slot)
        if ((breaks >> slot) & 1u) w[slot] |= kSlotBroken;
    } else {
      real prod[K][D] = {};
      if (mine) {
        CULSM_UNROLL
        for (int k = 0; k < K; ++k) {
          if (!has(k)) continue;
          real d[D];
          CULSM_UNROLL
          for (int c = 0; c < D; ++c) d[c] = ex.read(k, c, w[k]) - x[c];
          bool broken = false;
          const real fac = slot_factor<D>(w[k], d, table, broken);  // sum_slot_forces' per-slot body
          if (broken) w[k] |= kSlotBroken;
          CULSM_UNROLL
          for (int c = 0; c < D; ++c) prod[k][c] = fac * d[c];
        }
      }
      CULSM_UNROLL
      for (int slot = 0; slot < W; ++slot) {  // sum_slot_forces' order
        CULSM_UNROLL
        for (int c = 0; c < D; ++c) out[c] += __shfl_sync(0xffffffffu, prod[slot / G][c], slot % G, G);
      }
    }
  };
  for (int64_t s = 0; s + 1 < nsteps; ++s) {
    barrier();  // the previous phase's positions are written (and, first, the table filled)
    if (runs) {
      real fs[D];
      force(fs);
      CULSM_UNROLL
      for (int c = 0; c < D; ++c) {
        finish_component<StepEnd::fused_next_initial>(x[c], v[c], fs[c], p.damping, h, p.dt, (mask >> c) & 1u, vfix[c]);
        if (mine && q == 0) ex.publish(c, x[c]);
      }
    }
    ex.flip();
  }
  barrier();
  if (runs) {
    real fs[D];
    force(fs);
    CULSM_UNROLL
    for (int c = 0; c < D; ++c)
      f[c] = finish_component<StepEnd::final_only>(x[c], v[c], fs[c], p.damping, h, p.dt, (mask >> c) & 1u, vfix[c]);
  }
  barrier();  // the last step's neighbour reads are done: x may go home
  if (mine) {
    if (q == 0) {
      CULSM_UNROLL
      for (int c = 0; c < D; ++c) {
        p.x[c][i] = x[c];
        p.v[c][i] = v[c];
        p.f[c][i] = f[c];
      }
    }
    CULSM_UNROLL
    for (int k = 0; k < K; ++k)
      if (has(k)) p.word[(q + k * G) * n + i] = w[k];
  }
  barrier();  // every slot word is stored before the springs' codes follow them
  const int64_t stride = static_cast<int64_t>(gridDim.x) * blockDim.x;
  for (int64_t k = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x; k < p.m; k += stride)
    sync_code_body(p, k);
}

// Positions through global memory: the two buffers p.x and p.xn, read at j = i + the word's offset.
template <int D, int W>
struct GlobalExchange {
  real* cur[D];
  real* next[D];
  int32_t i;
  __device__ GlobalExchange(const KernelData<D>& p, int32_t self) : i(self) {
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) {
      cur[c] = p.xn[c];  // flipped once before the first read: the initial drift goes to p.x
      next[c] = p.x[c];
    }
  }
  __device__ void bind(int, int32_t) {}
  __device__ void publish(int c, real x) { next[c][i] = x; }
  __device__ real read(int, int c, int32_t w) const { return cur[c][i + (w >> kSlotOffsetShift)]; }
  __device__ void flip() {
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) swap_pointers(cur[c], next[c]);
  }
};

// The resident step: steps ordered by grid.sync(). After that barrier every other load of the
// strided kernel goes back to L2, one dependent round trip after another; at 12k-47k particles
// those, not bandwidth, are the step. (A point-to-point ordering among neighbouring blocks was
// slower at 12k and 47k: bench/RESULTS.md, eleventh session.)
// Bound: resident_block(G), or kSpreadBlock for the spread grid (fit_resident).
template <int D, int W, int G, int Bound>
__global__ void __launch_bounds__(Bound) resident_batch_kernel(KernelData<D> p, int64_t nsteps, int nsets) {
  namespace cg = cooperative_groups;
  const cg::grid_group grid = cg::this_grid();
  const uint32_t thread = blockIdx.x * blockDim.x + threadIdx.x;
  const uint32_t ui = thread / G;
  const bool mine = ui < p.n;
  const int32_t i = mine ? static_cast<int32_t>(ui) : 0;
  GlobalExchange<D, W> ex(p, i);
  resident_batch<D, W, G>(p, nsteps, nsets, mine, i, static_cast<int>(thread % G), ex, [&grid] { grid.sync(); });
}

// The cluster step (StepChoice::cluster, Hopper and later): the resident batch with the whole
// scene in one thread-block cluster, one particle per thread. The positions live,
// double-buffered, in the shared memory of the block that owns them; a neighbour's position is
// read from its owner's shared memory through distributed shared memory, and steps are ordered
// by the cluster's hardware barrier, so a step makes no round trip to L2. The price: at most
// kClusterMaxBlocks SMs do the arithmetic. Block b owns particles [b * chunk, (b + 1) * chunk)
// (chunk = blockDim.x); `magic` = ceil(2^32 / chunk) gives a neighbour's block as one __umulhi
// (exact for j * chunk < 2^32, here below 2^14 * 2^10). 768 threads leave 80 registers per
// thread (2D, 6 slots: 16 bytes of spill; 1024 threads, 64 registers: 156 bytes), so the step
// holds up to 16 x 768 = 12,288 particles: the paper's 12,046-particle example, not its 47k
// composite.
constexpr int kClusterMaxThreads = 768;
constexpr int kClusterMaxBlocks = 16;  // the non-portable cluster size of sm_90 (8 is portable)

// The 32-bit shared::cluster address of `local` (in this block's shared memory) in block
// `rank`'s shared memory: half the registers of a generic pointer (map_shared_rank).
__device__ uint32_t cluster_address(const real* local, uint32_t rank) {
  uint32_t out = 0;
  const auto at = static_cast<uint32_t>(__cvta_generic_to_shared(local));
  asm volatile("mapa.shared::cluster.u32 %0, %1, %2;" : "=r"(out) : "r"(at), "r"(rank));
  return out;
}

// A load from distributed shared memory; volatile and a memory clobber keep it between the
// cluster barriers it sits between (the compiler sees neither the address's aliasing nor the
// other blocks' stores).
__device__ real load_cluster(uint32_t address) {
  real out;
  asm volatile("ld.shared::cluster.f64 %0, [%1];" : "=d"(out) : "r"(address) : "memory");
  return out;
}

// Positions through the cluster's shared memory: `pos` is [buffer][component][local particle],
// 2 x D x chunk reals in each block.
template <int D, int W>
struct ClusterExchange {
  real* pos;
  uint32_t chunk, l, magic;
  uint32_t cur = D * chunk, next = 0;  // buffer offsets; flipped once before the first read
  uint32_t nb[W];                      // each slot's neighbour in buffer 0 of its owner (shared::cluster)
  __device__ void bind(int slot, int32_t j) {
    const uint32_t owner = __umulhi(static_cast<uint32_t>(j), magic);
    nb[slot] = cluster_address(pos + (static_cast<uint32_t>(j) - owner * chunk), owner);
  }
  __device__ void publish(int c, real x) { pos[next + c * chunk + l] = x; }
  __device__ real read(int slot, int c, int32_t) const {
    return load_cluster(nb[slot] + (cur + c * chunk) * static_cast<uint32_t>(sizeof(real)));
  }
  __device__ void flip() {
    next = cur;
    cur = D * chunk - cur;
  }
};

template <int D, int W>
__global__ void __launch_bounds__(kClusterMaxThreads, 1)
    cluster_batch_kernel(KernelData<D> p, int64_t nsteps, int nsets, uint32_t magic) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 900
  namespace cg = cooperative_groups;
  const cg::cluster_group cluster = cg::this_cluster();
  extern __shared__ real pos[];
  const uint32_t ui = blockIdx.x * blockDim.x + threadIdx.x;  // the grid is the one cluster
  const bool mine = ui < p.n;
  const int32_t i = mine ? static_cast<int32_t>(ui) : 0;
  ClusterExchange<D, W> ex{pos, blockDim.x, threadIdx.x, magic};
  // The first barrier also waits for every block to run: its shared memory is reachable only
  // then; the third and fourth keep each block's until the others' last reads are done.
  resident_batch<D, W, 1>(p, nsteps, nsets, mine, i, 0, ex, [&cluster] { cluster.sync(); });
#endif
}

template <int D>
__global__ void fold_in_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) fold_in_body(p, i);
}

template <int D>
__global__ void fold_out_kernel(KernelData<D> p, int64_t drifts) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) fold_out_body(p, i, drifts);
}

template <int D>
__global__ void fused_force_kernel(KernelData<D> p) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < p.n) fused_force_body(p, static_cast<BodyIndex>(i));
}

template <int D>
__global__ void sync_code_kernel(KernelData<D> p) {
  const int64_t s = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (s < p.m) sync_code_body(p, s);
}

// Positions home from the other buffer when a fused batch ends on it.
template <int D>
__global__ void copy_positions_kernel(KernelData<D> p, KernelData<D> from) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  for (int c = 0; c < D; ++c) p.x[c][i] = from.x[c][i];
}

template <int D>
__global__ void initial_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) initial_body(p, i);
}

template <int D>
__global__ void force_kernel(KernelData<D> p) {
  const int64_t i = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (i < p.n) force_body(p, i);
}

// One reduction block: elements [begin, end), at most kReduceBlock of them. Blocks are counted
// from the start of each segment, so a segment's partials do not depend on what else is loaded.
struct BlockRange {
  int64_t begin, end;
};

// Blocks of the one launch that answers CudaBackend::inspect, by role in grid order: per part's
// reduction block (BlockRange) the spring energy and broken count, then the kinetic energy; then
// the finiteness check over every particle; then the reactions on the fixed particles and the fix
// anchors, kReduceBlock each.
struct InspectGrid {
  int spring_blocks = 0, particle_blocks = 0, finite_blocks = 0, reaction_blocks = 0, anchor_blocks = 0;
  int64_t nfixed = 0, ntypes = 0;
  int total() const { return spring_blocks + particle_blocks + finite_blocks + reaction_blocks + anchor_blocks; }
};

// Sums a[0..kReduceBlock) (and b, when given) into a[0] with a fixed shared-memory tree: the same
// order on every run, whatever else the launch computes.
__device__ void tree_sum(real* a, real* b) {
  const int t = static_cast<int>(threadIdx.x);
  for (int stride = kReduceBlock / 2; stride > 0; stride /= 2) {
    __syncthreads();
    if (t < stride) {
      a[t] += a[t + stride];
      if (b) b[t] += b[t + stride];
    }
  }
}

// out: pe partials (spring blocks), broken partials (spring blocks; counts as reals, exact below
// 2^53), ke partials (particle blocks), reactions (3 x nfixed, component-major: summed on the host
// in particle order, as the CPU backend does), anchors (3 per type; 0 where none). first_bad: the
// lowest particle failing finite_body (atomicMin: integers, so exact in any order).
template <int D>
__global__ void inspect_kernel(KernelData<D> p, const BlockRange* spring_blocks, const BlockRange* particle_blocks,
                               InspectGrid g, const int32_t* fixed, const int64_t* anchor, real* out,
                               unsigned long long* first_bad) {
  __shared__ real a[kReduceBlock], b[kReduceBlock];
  const int t = static_cast<int>(threadIdx.x);
  int block = static_cast<int>(blockIdx.x);
  if (block < g.spring_blocks) {
    const BlockRange r = spring_blocks[block];
    const int64_t s = r.begin + t;
    a[t] = s < r.end ? spring_energy_body(p, s) : real(0);
    b[t] = s < r.end && broken_body(p, s) ? real(1) : real(0);
    tree_sum(a, b);
    if (t == 0) {
      out[block] = a[0];
      out[g.spring_blocks + block] = b[0];
    }
    return;
  }
  block -= g.spring_blocks;
  if (block < g.particle_blocks) {
    const BlockRange r = particle_blocks[block];
    const int64_t i = r.begin + t;
    a[t] = i < r.end ? kinetic_energy_body(p, i) : real(0);
    tree_sum(a, nullptr);
    if (t == 0) out[2 * g.spring_blocks + block] = a[0];
    return;
  }
  block -= g.particle_blocks;
  if (block < g.finite_blocks) {
    const int64_t i = static_cast<int64_t>(block) * kReduceBlock + t;
    if (i < p.n && !finite_body(p, i)) atomicMin(first_bad, static_cast<unsigned long long>(i));
    return;
  }
  block -= g.finite_blocks;
  real* const forces = out + 2 * g.spring_blocks + g.particle_blocks;
  if (block < g.reaction_blocks) {
    const int64_t k = static_cast<int64_t>(block) * kReduceBlock + t;
    if (k >= g.nfixed) return;
    const int64_t i = fixed[k];
    real acc[D];
    for (int c = 0; c < D; ++c) acc[c] = 0;
    for (int slot = 0; slot < p.width; ++slot) {
      real d[D];
      const real fac = slot_force(p, i, p.entry[slot * p.n + i], d);
      for (int c = 0; c < D; ++c) acc[c] += fac * d[c];
    }
    for (int c = 0; c < D; ++c) forces[c * g.nfixed + k] = acc[c];
    return;
  }
  block -= g.reaction_blocks;
  const int64_t type = static_cast<int64_t>(block) * kReduceBlock + t;
  if (type >= g.ntypes) return;
  real* const anchors = forces + 3 * g.nfixed;
  for (int c = 0; c < 3; ++c) anchors[3 * type + c] = (anchor[type] >= 0 && c < D) ? p.x[c][anchor[type]] : real(0);
}

// Stress of particles [first, first + count) into out (6 x count, Voigt-major).
template <int D>
__global__ void stress_kernel(KernelData<D> p, int64_t first, int64_t count, real* out) {
  const int64_t k = blockIdx.x * static_cast<int64_t>(blockDim.x) + threadIdx.x;
  if (k >= count) return;
  real s[6];
  stress_body(p, first + k, s);
  for (int q = 0; q < 6; ++q) out[q * count + k] = s[q];
}

// Launch shape of cluster_batch_kernel: one cluster of `blocks` blocks.
struct ClusterShape {
  int blocks = 0, threads = 0;
  size_t shared = 0;  // dynamic shared memory per block: the two position buffers
  uint32_t magic = 0;  // ceil(2^32 / threads)
};

// Launch shape of resident_batch_kernel: `lanes` threads per particle in blocks of `threads`,
// from the kSpreadBlock-bounded build where `spread` (fit_resident).
struct ResidentShape {
  int lanes = 0, threads = 0;
  bool spread = false;
};

// A typed device allocation.
template <typename T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  ~DeviceBuffer() { if (ptr_) cudaFree(ptr_); }
  // Copies run on the backend's stream and wait for it: the stream is non-blocking, so a plain
  // cudaMemcpy (legacy default stream) would not wait for kernels still running on it.
  void upload(const std::vector<T>& host, cudaStream_t stream) {
    resize(host.size());
    if (host.empty()) return;
    CULSM_CUDA_CHECK(cudaMemcpyAsync(ptr_, host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice, stream));
    CULSM_CUDA_CHECK(cudaStreamSynchronize(stream));
  }
  void resize(size_t n) {
    if (n == size_) return;
    if (ptr_) CULSM_CUDA_CHECK(cudaFree(ptr_));
    ptr_ = nullptr;
    size_ = n;
    if (n > 0) CULSM_CUDA_CHECK(cudaMalloc(&ptr_, n * sizeof(T)));
  }
  void download(std::vector<T>& host, size_t n, cudaStream_t stream) const {
    host.resize(n);
    if (n == 0) return;
    CULSM_CUDA_CHECK(cudaMemcpyAsync(host.data(), ptr_, n * sizeof(T), cudaMemcpyDeviceToHost, stream));
    CULSM_CUDA_CHECK(cudaStreamSynchronize(stream));
  }
  // At least n elements (contents unspecified): grows, never shrinks, so requests of varying size
  // do not reallocate.
  void reserve(size_t n) {
    if (n > size_) resize(n);
  }
  T* get() const { return ptr_; }
  size_t size() const { return size_; }

 private:
  T* ptr_ = nullptr;
  size_t size_ = 0;
};

// Page-locked host memory: device-to-host copies into it run asynchronously.
class PinnedBuffer final : public HostBuffer {
 public:
  explicit PinnedBuffer(size_t count) {
    if (count == 0) return;
    CULSM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&data_), count * sizeof(real)));
    size_ = count;
  }
  ~PinnedBuffer() override { if (data_) cudaFreeHost(data_); }
};

// Page-locked staging for the small copies of every output step (reductions, reactions, the
// instability flag): a copy to or from pageable memory is staged through a driver buffer and
// returns only when done, several per output, which at a thermo row every 100 steps was part
// of a small scene's wall time.
template <class T>
class PinnedArray {
 public:
  PinnedArray() = default;
  PinnedArray(const PinnedArray&) = delete;
  PinnedArray& operator=(const PinnedArray&) = delete;
  ~PinnedArray() { if (ptr_) cudaFreeHost(ptr_); }
  // At least `count` elements (at least one), contents unspecified; grows, never shrinks.
  T* reserve(size_t count) {
    count = std::max<size_t>(count, 1);
    if (count > capacity_) {
      if (ptr_) cudaFreeHost(ptr_);
      ptr_ = nullptr;
      capacity_ = 0;
      CULSM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&ptr_), count * sizeof(T)));
      capacity_ = count;
    }
    return ptr_;
  }

 private:
  T* ptr_ = nullptr;
  size_t capacity_ = 0;
};

// Completion of the copies enqueued on a stream so far.
class EventCopy final : public PendingCopy {
 public:
  explicit EventCopy(cudaStream_t stream) {
    CULSM_CUDA_CHECK(cudaEventCreateWithFlags(&event_, cudaEventDisableTiming));
    CULSM_CUDA_CHECK(cudaEventRecord(event_, stream));
  }
  ~EventCopy() override { cudaEventDestroy(event_); }
  void wait() override { CULSM_CUDA_CHECK(cudaEventSynchronize(event_)); }

 private:
  cudaEvent_t event_ = nullptr;
};

class CudaBackend final : public Backend {
 public:
  CudaBackend(StepChoice step, Precision precision, int lanes)
      : step_(step), mixed_(precision == Precision::mixed), max_lanes_(lanes) {
    CULSM_CUDA_CHECK(cudaGetDevice(&device_));
    cudaDeviceProp prop{};
    CULSM_CUDA_CHECK(cudaGetDeviceProperties(&prop, device_));
    name_ = prop.name;
    sms_ = prop.multiProcessorCount;
    cooperative_ = prop.cooperativeLaunch != 0;
    int clusters = 0;
    CULSM_CUDA_CHECK(cudaDeviceGetAttribute(&clusters, cudaDevAttrClusterLaunch, device_));
    clusters_ = clusters != 0;  // sm_90 and later; fit_cluster checks the kernel was compiled for it
    CULSM_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
  }
  ~CudaBackend() override {
    clear_graphs();
    cudaStreamDestroy(stream_);
  }

  std::string describe() const override {
    return "cuda device " + std::to_string(device_) + " (" + name_ + ")" +
           (cluster_.blocks > 0   ? " fused persistent cluster"
            : resident_.lanes > 0 ? " fused persistent resident"
            : persistent_         ? " fused persistent"
            : fused_              ? " fused"
                                  : " two-pass");
  }

  // The resident grid, e.g. "128 blocks of 736 threads, spread" (47k particles at 2 lanes, 132 SMs).
  std::string resident_grid() const {
    const int64_t blocks = blocks_of(model_.n * resident_.lanes, std::max(resident_.threads, 1));
    return std::to_string(blocks) + " blocks of " + std::to_string(resident_.threads) + " threads" +
           (resident_.spread ? ", spread" : "");
  }

  std::string memory_report() const override {
    const std::string shape = cluster_.blocks > 0 ? " (" + std::to_string(cluster_.blocks) + " blocks of " +
                                                        std::to_string(cluster_.threads) + " threads)"
                              : resident_.lanes > 1 ? " (" + std::to_string(resident_.lanes) +
                                                          " threads per particle, " + resident_grid() + ")"
                                                    : "";
    return describe() + shape + ": " + gib(free_bytes_) + " of " + gib(total_bytes_) + " GiB free, the scene needs " +
           gib(needed_bytes_) + " GiB";
  }

  void load(const System& sys) override {
    model_ = flatten(sys);
    // The fused step moves about a third of the bytes; it needs per-type spring parameters.
    fused_ = step_ != StepChoice::two_pass && build_slot_model(model_, slots_);
    if (mixed_ && !fused_) throw Error(kExitUsage, kMixedNeedsFused);
    // auto: register-resident where the card holds the scene at one thread per particle (float64),
    // the fastest step at 12k-47k; else the fused step's graph, faster per step than the strided
    // persistent batch at every size measured (47k 3.8-4.0 against 4.4 us, 1M 1.3x-1.5x, 4M
    // 1.2x-1.4x: H200, eleventh session, bench/RESULTS.md), so that batch runs only on request.
    // cluster: one thread-block cluster where it holds the scene, else as resident; only on
    // request, being slower than resident from 6k particles on (twelfth session).
    const bool cooperative_fused = fused_ && cooperative_;
    cluster_ = ClusterShape{};
    if (fused_ && !mixed_ && clusters_ && step_ == StepChoice::cluster) cluster_ = fit_cluster();
    const bool resident_asked = step_ == StepChoice::resident || step_ == StepChoice::cluster;
    resident_ = cluster_.blocks > 0 ? ResidentShape{1, 0, false}
                : cooperative_fused && !mixed_ && (resident_asked || step_ == StepChoice::automatic) ? fit_resident()
                                                                                                     : ResidentShape{};
    persistent_ = resident_.lanes > 0 || (cooperative_fused && (step_ == StepChoice::persistent || resident_asked));
    check_fits();
    const size_t m1 = static_cast<size_t>(model_.m) + 1, n = static_cast<size_t>(model_.n);
    for (int c = 0; c < model_.dim; ++c) {  // a 2D scene carries no z arrays
      x_[c].upload(sys.x[c], stream_);
      v_[c].upload(sys.v[c], stream_);
      f_[c].upload(sys.f[c], stream_);
      fs_[c].resize(fused_ ? 0 : m1);  // per-spring forces: two-pass step only
      xn_[c].resize(fused_ && !mixed_ ? n : 0);  // second position buffer: fused float64 step only
      for (auto* b : {&xr_[c], &u_[c], &un_[c], &vm_[c]}) b->resize(mixed_ ? n : 0);
      xprev_[c].upload(sys.x_prev[c], stream_);
    }
    type_.upload(model_.type, stream_);
    mass_.upload(model_.mass, stream_);
    fixed_mask_.upload(model_.fixed_mask, stream_);
    v_fixed_.upload(model_.v_fixed, stream_);
    half_dt_over_m_.resize(model_.mass.size());
    si_.upload(model_.si, stream_);
    sj_.upload(model_.sj, stream_);
    k_.upload(model_.k, stream_);
    r0_.upload(model_.r0, stream_);
    code_.upload(model_.code, stream_);
    entry_.upload(model_.adj.entry, stream_);
    fixed_particles_.upload(model_.fixed_particles, stream_);
    if (fused_) {
      word_.upload(slots_.word, stream_);
      slot_params_.upload(slots_.params, stream_);
      first_slot_.upload(slots_.first_slot, stream_);
    } else {
      for (auto* b : {&word_, &first_slot_}) b->resize(0);
    }
    anchor_dev_.upload(model_.anchor, stream_);
    stress_.resize(0);  // allocated by the first dump that wants stress (counted in check_fits)
    table_parts_.clear();  // block tables are rebuilt for the new model on the next observe
    first_bad_.resize(1);
    forces_valid_ = sys.forces_valid;
    clear_graphs();
  }

  void setup(const RunParams& params) override {
    if (params.dt != params_.dt || params.damping != params_.damping) clear_graphs();
    params_ = params;
    set_time_step(model_, params.dt);
    half_dt_over_m_.upload(model_.half_dt_over_m, stream_);
    if (!forces_valid_) {
      dispatch([&](auto p) {
        if (fused_) {
          fused_force_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
          if (p.m > 0) sync_code_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(p);
        } else {
          spring_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(p);
          force_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
        }
      });
      CULSM_CUDA_CHECK(cudaGetLastError());
      forces_valid_ = true;
    }
  }

  void advance(int64_t nsteps) override {
    // Mixed: also a new reference every kMixedMaxBatch steps (kernel_data.hpp, fold_in_body).
    const int64_t longest = mixed_ ? std::min(kMaxGraphSteps, kMixedMaxBatch) : kMaxGraphSteps;
    while (nsteps > 0) {
      const int64_t batch = std::min(nsteps, longest);
      if (persistent_) dispatch([&](auto p) { launch_persistent_any(p, batch); });
      else CULSM_CUDA_CHECK(cudaGraphLaunch(graph_for(batch), stream_));
      nsteps -= batch;
    }
  }

  void fetch(System& sys) override {
    CULSM_CUDA_CHECK(cudaStreamSynchronize(stream_));
    const size_t n = static_cast<size_t>(model_.n);
    for (int c = 0; c < model_.dim; ++c) {
      x_[c].download(sys.x[c], n, stream_);
      v_[c].download(sys.v[c], n, stream_);
      f_[c].download(sys.f[c], n, stream_);
      xprev_[c].download(sys.x_prev[c], xprev_[c].size(), stream_);
    }
    std::vector<real> code;
    code_.download(code, static_cast<size_t>(model_.m) + 1, stream_);
    model_.unpermute_codes(code, sys.cutoff_code);
    sys.forces_valid = forces_valid_;
  }

  Segment whole() const override { return whole_segment(model_); }

  std::vector<Observation> observe(const std::vector<Segment>& parts) override {
    return inspect_all(parts).observations;
  }

  Inspection inspect(const std::vector<Segment>& parts) override {
    Inspection r = inspect_all(parts);
    if (r.first_unstable >= 0) r.observations.clear();
    return r;
  }

  std::unique_ptr<HostBuffer> host_buffer(size_t count) override { return std::make_unique<PinnedBuffer>(count); }

  // Enqueued on the step stream, so the batches launched after it wait for it to have read the
  // state: the host goes on at once and the writer thread waits on the event.
  std::unique_ptr<PendingCopy> copy_motion(real* out, const Segment& part) override {
    const size_t n = static_cast<size_t>(part.n);
    for (int c = 0; c < model_.dim; ++c) {
      CULSM_CUDA_CHECK(cudaMemcpyAsync(out + c * n, x_[c].get() + part.p0, n * sizeof(real), cudaMemcpyDeviceToHost,
                                       stream_));
      CULSM_CUDA_CHECK(cudaMemcpyAsync(out + (model_.dim + c) * n, v_[c].get() + part.p0, n * sizeof(real),
                                       cudaMemcpyDeviceToHost, stream_));
    }
    return std::make_unique<EventCopy>(stream_);
  }

  void stress(std::array<std::vector<real>, 6>& out, const Segment& part) override {
    const size_t n = static_cast<size_t>(part.n);
    for (auto& a : out) a.clear();
    if (n == 0) return;
    stress_.resize(6 * static_cast<size_t>(model_.n));
    dispatch([&](auto p) {
      stress_kernel<<<blocks_for(part.n), kBlock, 0, stream_>>>(p, part.p0, part.n, stress_.get());
    });
    CULSM_CUDA_CHECK(cudaGetLastError());
    std::vector<real> all;
    stress_.download(all, 6 * n, stream_);
    for (int q = 0; q < 6; ++q) out[q].assign(all.begin() + q * n, all.begin() + (q + 1) * n);
  }

  int64_t first_unstable() override { return inspect_all({}).first_unstable; }

  // FIRE on the device (fire_kernels.cuh): chunks of kFireChunk iterations replayed as one graph,
  // the host reading only the stop flag between chunks.
  MinimizeResult minimize(const MinimizeRequest& rq) override {
    const int64_t blocks = std::max<int64_t>(1, (model_.n + kFireBlock - 1) / kFireBlock);
    fire_partial_.resize(static_cast<size_t>(blocks));
    fire_dev_.resize(1);
    FireDevice* host = fire_host_.reserve(1);
    dispatch([&](auto p) {
      zero_velocity_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
      CULSM_CUDA_CHECK(cudaMemsetAsync(fire_dev_.get(), 0, sizeof(FireDevice), stream_));  // stop: running
      fire_force_kernel<<<blocks, kFireBlock, 0, stream_>>>(p, fire_dev_.get(), false, fire_partial_.get());
      fire_control_kernel<<<1, kFireBlock, 0, stream_>>>(fire_dev_.get(), fire_partial_.get(), blocks, FireStage::start,
                                                         rq.fire, rq.ftol, rq.etol, rq.maxiter);
    });
    CULSM_CUDA_CHECK(cudaGetLastError());
    // fire_end stops at maxiter, so this ends; chunks past the stop do nothing.
    for (;;) {
      CULSM_CUDA_CHECK(cudaGraphLaunch(fire_chunk_graph(blocks), stream_));
      CULSM_CUDA_CHECK(cudaMemcpyAsync(host, fire_dev_.get(), sizeof(FireDevice), cudaMemcpyDeviceToHost, stream_));
      CULSM_CUDA_CHECK(cudaStreamSynchronize(stream_));
      if (host->ctl.stop != FireStop::running) break;
    }
    dispatch([&](auto p) { zero_velocity_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p); });
    CULSM_CUDA_CHECK(cudaGetLastError());
    forces_valid_ = false;  // the minimiser's forces, not a step's
    return {host->ctl.iter, host->ctl.stop, std::sqrt(host->sums.fmax2), host->sums.energy};
  }

  int64_t break_overstretched(BreakPolicy policy) override {
    if (model_.m == 0) return 0;
    scan_dev_.resize(3);
    unsigned long long* host = scan_host_.reserve(3);
    const unsigned long long init[3] = {0, 0, ~0ull};
    CULSM_CUDA_CHECK(cudaMemcpyAsync(scan_dev_.get(), init, sizeof init, cudaMemcpyHostToDevice, stream_));
    dispatch([&](auto p) {
      overstretch_scan_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(p, scan_dev_.get());
      overstretch_break_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(p, scan_dev_.get(),
                                                                         policy == BreakPolicy::all);
      if (policy == BreakPolicy::one) break_one_kernel<<<1, 1, 0, stream_>>>(code_.get(), scan_dev_.get());
    });
    CULSM_CUDA_CHECK(cudaGetLastError());
    CULSM_CUDA_CHECK(cudaMemcpyAsync(host, scan_dev_.get(), 3 * sizeof *host, cudaMemcpyDeviceToHost, stream_));
    CULSM_CUDA_CHECK(cudaStreamSynchronize(stream_));
    const int64_t count = static_cast<int64_t>(host[0]);
    if (count > 0) forces_valid_ = false;
    return policy == BreakPolicy::one ? std::min<int64_t>(count, 1) : count;
  }

  void load_increment(real dload) override {
    const bool extrapolate = xprev_[0].size() == static_cast<size_t>(model_.n) && model_.n > 0;
    for (int c = 0; c < model_.dim; ++c) xprev_[c].resize(static_cast<size_t>(model_.n));
    dispatch([&](auto p) { increment_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p, dload, extrapolate); });
    CULSM_CUDA_CHECK(cudaGetLastError());
    forces_valid_ = false;
  }

  void forget_increment() override {
    dispatch([&](auto p) { forget_increment_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p); });
    CULSM_CUDA_CHECK(cudaGetLastError());
  }

 private:
  static constexpr int kFireChunk = 32;  // iterations between the host's looks at the stop flag

  // One chunk of FIRE iterations, captured once per loaded model (the pointers it holds).
  cudaGraphExec_t fire_chunk_graph(int64_t blocks) {
    if (fire_graph_) return fire_graph_;
    cudaGraph_t graph;
    CULSM_CUDA_CHECK(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeThreadLocal));
    dispatch([&](auto p) {
      FireDevice* fire = fire_dev_.get();
      FireSums* partial = fire_partial_.get();
      const int nb = blocks_for(p.n);
      for (int k = 0; k < kFireChunk; ++k) {
        fire_begin_kernel<<<1, 1, 0, stream_>>>(fire);
        fire_back_kernel<<<nb, kBlock, 0, stream_>>>(p, fire);
        fire_force_kernel<<<blocks, kFireBlock, 0, stream_>>>(p, fire, true, partial);
        fire_control_kernel<<<1, kFireBlock, 0, stream_>>>(fire, partial, blocks, FireStage::limit, FireParams{}, 0, 0, 0);
        fire_move_kernel<<<nb, kBlock, 0, stream_>>>(p, fire);
        fire_force_kernel<<<blocks, kFireBlock, 0, stream_>>>(p, fire, false, partial);
        fire_control_kernel<<<1, kFireBlock, 0, stream_>>>(fire, partial, blocks, FireStage::end, FireParams{}, 0, 0, 0);
      }
    });
    CULSM_CUDA_CHECK(cudaStreamEndCapture(stream_, &graph));
    CULSM_CUDA_CHECK(cudaGraphInstantiate(&fire_graph_, graph, 0));
    CULSM_CUDA_CHECK(cudaGraphDestroy(graph));
    return fire_graph_;
  }

  template <int D>
  KernelData<D> view() const {
    KernelData<D> p;
    p.n = model_.n;
    p.m = model_.m;
    p.width = model_.adj.width;
    for (int c = 0; c < D; ++c) {
      p.x[c] = x_[c].get();
      p.v[c] = v_[c].get();
      p.f[c] = f_[c].get();
      p.fs[c] = fs_[c].get();
      p.xprev[c] = xprev_[c].get();
    }
    p.type = type_.get();
    p.mass = mass_.get();
    p.half_dt_over_m = half_dt_over_m_.get();
    p.fixed_mask = fixed_mask_.get();
    p.v_fixed = v_fixed_.get();
    p.si = si_.get();
    p.sj = sj_.get();
    p.k = k_.get();
    p.r0 = r0_.get();
    p.code = code_.get();
    p.entry = entry_.get();
    p.dt = params_.dt;
    p.damping = params_.damping;
    p.runaway_v2 = model_.runaway_v2;
    if (fused_) {
      p.word = word_.get();
      p.slot_params = slot_params_.get();
      p.first_slot = first_slot_.get();
      for (int c = 0; c < D; ++c) p.xn[c] = xn_[c].get();
    }
    if (mixed_)
      for (int c = 0; c < D; ++c) {
        p.xr[c] = xr_[c].get();
        p.u[c] = u_[c].get();
        p.un[c] = un_[c].get();
        p.vm[c] = vm_[c].get();
      }
    return p;
  }

  template <typename Fn>
  void dispatch(Fn&& fn) {
    if (model_.dim == 2) fn(view<2>());
    else fn(view<3>());
  }

  // The finiteness check over every particle and each part's energies, counts, reactions and
  // anchors, in one launch (inspect_kernel), two copies and one synchronisation, however many
  // scenes of an ensemble the parts are: at a thermo row every 100 steps of a small scene, each
  // further launch and synchronisation costs as much as several steps.
  Inspection inspect_all(const std::vector<Segment>& parts) {
    if (!parts.empty()) set_block_tables(parts);  // unchanged parts keep their uploaded tables
    InspectGrid g;
    if (!parts.empty()) {
      g.spring_blocks = static_cast<int>(spring_blocks_.size());
      g.particle_blocks = static_cast<int>(particle_blocks_.size());
      g.nfixed = static_cast<int64_t>(model_.fixed_particles.size());
      g.ntypes = static_cast<int64_t>(model_.anchor.size());
      g.reaction_blocks = static_cast<int>((g.nfixed + kReduceBlock - 1) / kReduceBlock);
      g.anchor_blocks = static_cast<int>((g.ntypes + kReduceBlock - 1) / kReduceBlock);
    }
    g.finite_blocks = static_cast<int>((model_.n + kReduceBlock - 1) / kReduceBlock);
    const size_t ns = static_cast<size_t>(g.spring_blocks), np = static_cast<size_t>(g.particle_blocks);
    const size_t nf = static_cast<size_t>(g.nfixed), nt = static_cast<size_t>(g.ntypes);
    const size_t count = 2 * ns + np + 3 * nf + 3 * nt;
    inspect_out_.reserve(count);
    real* host = inspect_host_.reserve(count);
    unsigned long long* first = first_host_.reserve(1);
    CULSM_CUDA_CHECK(cudaMemsetAsync(first_bad_.get(), 0xff, sizeof *first, stream_));  // ~0: none found
    if (g.total() > 0)
      dispatch([&](auto p) {
        inspect_kernel<<<g.total(), kReduceBlock, 0, stream_>>>(p, spring_blocks_dev_.get(), particle_blocks_dev_.get(),
                                                                g, fixed_particles_.get(), anchor_dev_.get(),
                                                                inspect_out_.get(), first_bad_.get());
      });
    CULSM_CUDA_CHECK(cudaGetLastError());
    CULSM_CUDA_CHECK(cudaMemcpyAsync(first, first_bad_.get(), sizeof *first, cudaMemcpyDeviceToHost, stream_));
    if (count > 0)
      CULSM_CUDA_CHECK(
          cudaMemcpyAsync(host, inspect_out_.get(), count * sizeof(real), cudaMemcpyDeviceToHost, stream_));
    CULSM_CUDA_CHECK(cudaStreamSynchronize(stream_));
    Inspection r;
    r.first_unstable = *first == ~0ull ? -1 : static_cast<int64_t>(*first);
    if (parts.empty()) return r;
    const real* forces = host + 2 * ns + np;
    const real* anchors = forces + 3 * nf;
    std::vector<std::array<real, 3>> anchor(nt);
    for (size_t t = 0; t < nt; ++t) anchor[t] = {anchors[3 * t], anchors[3 * t + 1], anchors[3 * t + 2]};
    std::vector<std::array<real, 3>> reaction(model_.mass.size(), {0, 0, 0});
    for (size_t k = 0; k < nf; ++k)  // particle order, as the CPU backend
      for (int c = 0; c < model_.dim; ++c) reaction[model_.type[model_.fixed_particles[k]]][c] += forces[c * nf + k];
    r.observations.resize(parts.size());
    for (size_t k = 0; k < parts.size(); ++k) {
      Observation& o = r.observations[k];
      real broken = 0;
      for (size_t b = spring_first_[k]; b < spring_first_[k + 1]; ++b) {  // block order
        o.pe += host[b];
        broken += host[ns + b];
      }
      for (size_t b = particle_first_[k]; b < particle_first_[k + 1]; ++b) o.ke += host[2 * ns + b];
      o.broken = static_cast<int64_t>(broken);
      o.intact = parts[k].m - o.broken;
      slice_types(reaction, anchor, parts[k], o);
    }
    return r;
  }

  // Reduction blocks of each part (counted from the part's start), uploaded when the parts change.
  void set_block_tables(const std::vector<Segment>& parts) {
    auto same = [](const Segment& a, const Segment& b) {
      return a.p0 == b.p0 && a.n == b.n && a.s0 == b.s0 && a.m == b.m;
    };
    if (parts.size() == table_parts_.size() && std::equal(parts.begin(), parts.end(), table_parts_.begin(), same))
      return;
    table_parts_ = parts;
    spring_blocks_.clear();
    particle_blocks_.clear();
    spring_first_.assign(1, 0);
    particle_first_.assign(1, 0);
    auto add = [](std::vector<BlockRange>& blocks, int64_t first, int64_t count) {
      for (int64_t b = first; b < first + count; b += kReduceBlock)
        blocks.push_back({b, std::min<int64_t>(b + kReduceBlock, first + count)});
    };
    for (const Segment& part : parts) {
      add(spring_blocks_, part.s0, part.m);
      add(particle_blocks_, part.p0, part.n);
      spring_first_.push_back(spring_blocks_.size());
      particle_first_.push_back(particle_blocks_.size());
    }
    spring_blocks_dev_.upload(spring_blocks_, stream_);
    particle_blocks_dev_.upload(particle_blocks_, stream_);
  }


  // One batch: initial half step, nsteps - 1 fused steps, a final step; captured once per length.
  // Fused batch: one kernel per step, positions (mixed: displacements) ping-pong between the two
  // buffers; a mixed batch folds into float64 at both ends.
  template <int D, int W, bool Mixed>
  void enqueue_fused_batch(const KernelData<D>& home, int64_t nsteps) {
    KernelData<D> p = home;
    initial_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
    if (Mixed) fold_in_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
    for (int64_t s = 0; s + 1 < nsteps; ++s) {
      p.drift = s;
      fused_kernel<D, W, StepEnd::fused_next_initial, Mixed><<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
      for (int c = 0; c < D; ++c) {
        if (Mixed) std::swap(p.u[c], p.un[c]);
        else std::swap(p.x[c], p.xn[c]);
      }
    }
    fused_kernel<D, W, StepEnd::final_only, Mixed><<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
    if (Mixed) fold_out_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p, nsteps - 1);
    else if (p.x[0] != home.x[0]) copy_positions_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(home, p);
    if (p.m > 0) sync_code_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(home);
  }

  template <int D, int W>
  void enqueue_batch(const KernelData<D>& p, int64_t nsteps) {
    if (fused_ && mixed_) return enqueue_fused_batch<D, W, true>(p, nsteps);
    if (fused_) return enqueue_fused_batch<D, W, false>(p, nsteps);
    initial_kernel<<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
    for (int64_t s = 0; s < nsteps; ++s) {
      spring_kernel<<<blocks_for(p.m), kBlock, 0, stream_>>>(p);
      if (s + 1 < nsteps) particle_kernel<D, W, StepEnd::fused_next_initial><<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
      else particle_kernel<D, W, StepEnd::final_only><<<blocks_for(p.n), kBlock, 0, stream_>>>(p);
    }
  }

  template <int D>
  void enqueue_batch_any(const KernelData<D>& p, int64_t nsteps) {
    with_width(p.width, [&](auto width) { enqueue_batch<D, decltype(width)::value>(p, nsteps); });
  }

  // Blocks of `threads` threads of `kernel` one SM holds at once, asked once per pair.
  int blocks_per_sm(const void* kernel, int threads = kPersistentBlock) {
    const auto key = std::make_pair(kernel, threads);
    const auto it = blocks_per_sm_.find(key);
    if (it != blocks_per_sm_.end()) return it->second;
    int per_sm = 0;
    CULSM_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, threads, 0));
    blocks_per_sm_.emplace(key, per_sm);
    return per_sm;
  }

  // The resident batch's launch for the loaded scene: the most of kResidentLanes whose threads
  // are at most kResidentThreadsPerSm per SM (or, with --lanes N, at most N) that the card holds
  // co-resident (a cooperative launch needs that), with a compiled width; spread over the SMs
  // where the spread build holds its block without spilling; lanes = 0 where none fits.
  ResidentShape fit_resident() {
    ResidentShape shape;
    dispatch([&](auto p) {
      constexpr int D = decltype(p)::dim;
      with_width(p.width, [&](auto width) {
        constexpr int W = decltype(width)::value;
        if constexpr (W > 0) {
          for (const int g : kResidentLanes) {
            if (shape.lanes > 0) break;  // the most that fits, found
            const bool wide = g > 1 && p.n * g > kResidentThreadsPerSm * sms_;
            if (max_lanes_ > 0 ? g > max_lanes_ : wide) continue;
            with_lanes(g, [&](auto l) {
              constexpr int G = decltype(l)::value;
              const int64_t threads = p.n * G;
              if constexpr (G > 1) {
                const auto* spread = reinterpret_cast<const void*>(resident_batch_kernel<D, W, G, kSpreadBlock>);
                const int block = spread_block(threads, sms_);
                cudaFuncAttributes attr{};
                CULSM_CUDA_CHECK(cudaFuncGetAttributes(&attr, spread));
                if (block <= kSpreadBlock && attr.localSizeBytes == 0 && blocks_per_sm(spread, block) >= 1) {
                  shape = ResidentShape{G, block, true};
                  return;
                }
              }
              const auto* kernel = reinterpret_cast<const void*>(resident_batch_kernel<D, W, G, resident_block(G)>);
              const int per_sm = blocks_per_sm(kernel, resident_block(G));
              if (blocks_of(threads, resident_block(G)) <= static_cast<int64_t>(per_sm) * sms_)
                shape = ResidentShape{G, resident_block(G), false};
            });
          }
        }
      });
    });
    return shape;
  }

  template <class Fn>
  static void with_lanes(int lanes, Fn&& fn) {
    switch (lanes) {
      case 8: fn(std::integral_constant<int, 8>{}); break;
      case 4: fn(std::integral_constant<int, 4>{}); break;
      case 2: fn(std::integral_constant<int, 2>{}); break;
      default: fn(std::integral_constant<int, 1>{}); break;
    }
  }

  // The cluster step's shape for the loaded scene: the most blocks (each one more SM of
  // arithmetic) of a cluster the card can schedule, at up to kClusterMaxThreads particles each;
  // blocks = 0 where none holds the scene (over 16 x 768 particles, no compiled width, small clusters).
  ClusterShape fit_cluster() {
    ClusterShape best;
    dispatch([&](auto p) {
      constexpr int D = decltype(p)::dim;
      with_width(p.width, [&](auto width) {
        constexpr int W = decltype(width)::value;
        if constexpr (W > 0) {
          const auto kernel = cluster_batch_kernel<D, W>;
          cudaFuncAttributes compiled{};
          CULSM_CUDA_CHECK(cudaFuncGetAttributes(&compiled, kernel));
          if (compiled.binaryVersion < 90 || p.n == 0) return;  // its body is empty below sm_90 (a PTX JIT build)
          CULSM_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeNonPortableClusterSizeAllowed, 1));
          for (int blocks = kClusterMaxBlocks; blocks >= 1 && best.blocks == 0; --blocks) {
            ClusterShape shape;
            shape.blocks = blocks;
            const int64_t per_block = (p.n + blocks - 1) / blocks;
            shape.threads = static_cast<int>((per_block + 31) / 32 * 32);
            if (shape.threads > kClusterMaxThreads) break;  // fewer blocks hold less
            shape.shared = 2 * static_cast<size_t>(D) * static_cast<size_t>(shape.threads) * sizeof(real);
            shape.magic = static_cast<uint32_t>(((uint64_t(1) << 32) + shape.threads - 1) / shape.threads);
            CULSM_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize,
                                                  static_cast<int>(shape.shared)));
            ClusterLaunch launch(shape.blocks, shape.threads, shape.shared, stream_);
            int fits = 0;
            if (cudaOccupancyMaxActiveClusters(&fits, kernel, &launch.config) != cudaSuccess) {
              cudaGetLastError();  // a size the card refuses: try a smaller one
              continue;
            }
            if (fits >= 1) best = shape;
          }
        }
      });
    });
    return best;
  }

  // One cooperative launch per batch; a cooperative launch must have every block resident. The
  // register-resident kernel where load() chose it (fit_resident); otherwise the strided one,
  // with the grid that fits, at most one block per kPersistentBlock particles.
  template <int D, int W, bool Mixed>
  void launch_persistent(KernelData<D> p, int64_t nsteps) {
    if constexpr (!Mixed && W > 0) {
      if (cluster_.blocks > 0) {
        int nsets = static_cast<int>(slots_.params.size());
        ClusterLaunch launch(cluster_.blocks, cluster_.threads, cluster_.shared, stream_);
        CULSM_CUDA_CHECK(
            cudaLaunchKernelEx(&launch.config, cluster_batch_kernel<D, W>, p, nsteps, nsets, cluster_.magic));
        return;
      }
      if (resident_.lanes > 0) {
        int nsets = static_cast<int>(slots_.params.size());
        with_lanes(resident_.lanes, [&](auto lanes) {
          constexpr int G = decltype(lanes)::value;
          void* args[] = {&p, &nsteps, &nsets};
          const void* kernel = reinterpret_cast<const void*>(resident_batch_kernel<D, W, G, resident_block(G)>);
          if constexpr (G > 1)
            if (resident_.spread) kernel = reinterpret_cast<const void*>(resident_batch_kernel<D, W, G, kSpreadBlock>);
          const int blocks = static_cast<int>(blocks_of(p.n * G, resident_.threads));
          CULSM_CUDA_CHECK(cudaLaunchCooperativeKernel(kernel, blocks, resident_.threads, args, 0, stream_));
        });
        return;
      }
    }
    const void* kernel = reinterpret_cast<const void*>(persistent_batch_kernel<D, W, Mixed>);
    const int64_t wanted = persistent_blocks_for(p.n);
    const int blocks = static_cast<int>(std::min<int64_t>(wanted, static_cast<int64_t>(blocks_per_sm(kernel)) * sms_));
    if (blocks < 1) throw Error(kExitDevice, "the persistent step's kernel fits no block on " + name_);
    void* args[] = {&p, &nsteps};
    CULSM_CUDA_CHECK(cudaLaunchCooperativeKernel(kernel, blocks, kPersistentBlock, args, 0, stream_));
  }

  template <int D>
  void launch_persistent_any(const KernelData<D>& p, int64_t nsteps) {
    if (p.n == 0) return;
    with_width(p.width, [&](auto width) {
      constexpr int W = decltype(width)::value;
      if (mixed_) launch_persistent<D, W, true>(p, nsteps);
      else launch_persistent<D, W, false>(p, nsteps);
    });
  }

  cudaGraphExec_t graph_for(int64_t nsteps) {
    const auto it = graphs_.find(nsteps);
    if (it != graphs_.end()) return it->second;
    cudaGraph_t graph;
    CULSM_CUDA_CHECK(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeThreadLocal));
    dispatch([&](auto p) { enqueue_batch_any(p, nsteps); });
    CULSM_CUDA_CHECK(cudaStreamEndCapture(stream_, &graph));
    cudaGraphExec_t exec;
    CULSM_CUDA_CHECK(cudaGraphInstantiate(&exec, graph, 0));
    CULSM_CUDA_CHECK(cudaGraphDestroy(graph));
    graphs_.emplace(nsteps, exec);
    return exec;
  }

  void clear_graphs() {
    for (auto& [len, exec] : graphs_) cudaGraphExecDestroy(exec);
    graphs_.clear();
    if (fire_graph_) cudaGraphExecDestroy(fire_graph_);
    fire_graph_ = nullptr;
  }

  // Refuses a scene that does not fit before allocating anything: the bytes of every array the
  // chosen step allocates, the stress output included (bench/RESULTS.md states them per particle
  // and per spring).
  void check_fits() {
    const size_t n = static_cast<size_t>(model_.n), m = static_cast<size_t>(model_.m) + 1;
    const size_t D = static_cast<size_t>(model_.dim), W = static_cast<size_t>(model_.adj.width);
    const size_t per_particle = 3 * D * sizeof(real)       // x, v, f
                                + sizeof(int32_t)           // type
                                + W * sizeof(int32_t)       // adjacency entries (observe, stress)
                                + 6 * sizeof(real)          // stress output
                                + (fused_ ? W * sizeof(int32_t) : 0)               // slot words
                                + (fused_ && !mixed_ ? D * sizeof(real) : 0)       // x'
                                + (mixed_ ? 4 * D * sizeof(float) : 0);            // xr, u, u', v32
    const size_t per_spring = 2 * sizeof(int32_t) + 3 * sizeof(real)                // ends, K, R0, code
                              + (fused_ ? sizeof(int32_t) : D * sizeof(real));  // first slot | spring force
    const size_t reductions = ((2 * m + n) / kReduceBlock + 2) * (sizeof(real) + sizeof(BlockRange));
    needed_bytes_ = n * per_particle + m * per_spring + reductions;
    CULSM_CUDA_CHECK(cudaMemGetInfo(&free_bytes_, &total_bytes_));
    if (needed_bytes_ > free_bytes_)
      throw ResourceError("scene of " + std::to_string(n) + " particles and " + std::to_string(m - 1) +
                          " springs needs " + gib(needed_bytes_) + " GiB of GPU memory (" +
                          std::to_string(per_particle) + " B per particle, " + std::to_string(per_spring) +
                          " B per spring); " + name_ + " has " + gib(free_bytes_) + " GiB free");
  }

  static std::string gib(size_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", static_cast<double>(bytes) / double(1ull << 30));
    return buf;
  }

  StepChoice step_;
  bool mixed_;
  int device_ = 0;
  std::string name_;
  size_t needed_bytes_ = 0, free_bytes_ = 0, total_bytes_ = 0;
  cudaStream_t stream_ = nullptr;
  FlatModel model_;
  RunParams params_;
  bool forces_valid_ = false;
  std::array<DeviceBuffer<real>, 3> x_, v_, f_, fs_, xn_;
  std::array<DeviceBuffer<float>, 3> xr_, u_, un_, vm_;  // mixed precision only
  bool fused_ = false;
  bool persistent_ = false;   // fused batches as one cooperative kernel (StepChoice::persistent)
  bool cooperative_ = false;  // the device supports cooperative launches
  bool clusters_ = false;     // ... and thread-block cluster launches (sm_90 and later)
  ClusterShape cluster_;      // the cluster step's launch (StepChoice::cluster); blocks = 0: not run
  int max_lanes_;             // --lanes: the most threads per particle fit_resident may choose; 0: auto
  ResidentShape resident_;    // the resident batch's launch (state in registers); lanes = 0: not run
  int sms_ = 0;
  SlotModel slots_;
  DeviceBuffer<int32_t> word_, first_slot_;
  DeviceBuffer<SlotParams> slot_params_;
  DeviceBuffer<int32_t> type_, fixed_mask_, si_, sj_, entry_, fixed_particles_;
  DeviceBuffer<real> mass_, v_fixed_, half_dt_over_m_, k_, r0_, code_, stress_;
  DeviceBuffer<real> inspect_out_;               // inspect_kernel's out
  DeviceBuffer<unsigned long long> first_bad_;   // inspect_kernel's first_bad
  PinnedArray<real> inspect_host_;               // their copies
  PinnedArray<unsigned long long> first_host_;
  DeviceBuffer<int64_t> anchor_dev_;
  std::vector<Segment> table_parts_;
  std::vector<BlockRange> spring_blocks_, particle_blocks_;
  std::vector<size_t> spring_first_, particle_first_;  // per part: its first block (and one past the last part)
  DeviceBuffer<BlockRange> spring_blocks_dev_, particle_blocks_dev_;
  std::map<int64_t, cudaGraphExec_t> graphs_;
  std::map<std::pair<const void*, int>, int> blocks_per_sm_;  // (kernel, threads per block)
  // Minimisation and quasi-static loading.
  std::array<DeviceBuffer<real>, 3> xprev_;  // System::x_prev
  DeviceBuffer<FireSums> fire_partial_;
  DeviceBuffer<FireDevice> fire_dev_;
  PinnedArray<FireDevice> fire_host_;
  DeviceBuffer<unsigned long long> scan_dev_;
  PinnedArray<unsigned long long> scan_host_;
  cudaGraphExec_t fire_graph_ = nullptr;
};

}  // namespace

bool cuda_compiled() { return true; }

namespace {

int query_device_count() {
  int count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky "no driver" error
    return 0;
  }
  return count;
}

std::future<int>& initialisation() {
  static std::future<int> pending;
  return pending;
}

}  // namespace

void start_cuda_initialisation() {
  std::future<int>& pending = initialisation();
  if (pending.valid()) return;
  pending = std::async(std::launch::async, [] {
    const int count = query_device_count();
    // cudaFree(nullptr) creates the primary context, which every thread of the process shares.
    // A failure is left to the main thread's first call, which reports it (the error state is
    // per thread).
    if (count > 0 && cudaFree(nullptr) != cudaSuccess) cudaGetLastError();
    return count;
  });
}

void finish_cuda_initialisation() {
  if (initialisation().valid()) initialisation().wait();
}

int cuda_device_count() {
  static const int count = initialisation().valid() ? initialisation().get() : query_device_count();
  return count;
}

std::unique_ptr<Backend> make_cuda_backend(StepChoice step, Precision precision, int lanes) {
  return std::make_unique<CudaBackend>(step, precision, lanes);
}

}  // namespace culsm
