// Where a small scene's step time goes: the latency of each link of one resident or cluster step,
// measured alone on this card, so that the ~3 us floor of every step design at 3k-47k particles
// (bench/RESULTS.md) can be split into barrier, exchange and arithmetic.
//   usage: culsm_step_latency     (one line per measurement: ns per iteration, from CUDA events
//   over many iterations, and SM cycles per iteration from clock64() in one thread, whose ratio
//   is the clock the card ran at)
//   - cluster.sync() alone, clusters of 1-16 blocks (the cluster step's barrier);
//   - cluster exchange: 6 distributed-shared-memory loads from the next block, a store, the
//     barrier (the cluster step without its arithmetic);
//   - grid.sync() alone on the resident step's grids (3k-47k particles), and the release/acquire
//     barriers of grid_barrier.cuh on the same grids;
//   - dependent load chains: shared memory, another block's shared memory, L2 (a step's loads);
//   - one spring's force factor (square root and division in float64, --fmad=false as in the
//     engine) as a dependent chain, six independent ones (a particle's slots), and one
//     particle's whole step of arithmetic: the latency that no occupancy hides where a scene
//     has one particle per thread and a few warps per SM.
#include <cooperative_groups.h>
#include <cuda_runtime.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "backend/cuda/cluster_launch.hpp"
#include "backend/kernel_data.hpp"
#include "grid_barrier.cuh"
#include "physics/spring_law.hpp"

namespace cg = cooperative_groups;
using culsm::real;

namespace {

void check(cudaError_t err, const char* what) {
  if (err == cudaSuccess) return;
  std::fprintf(stderr, "culsm_step_latency: %s: %s\n", what, cudaGetErrorString(err));
  std::exit(1);
}

// The barrier alone: cluster.sync() (Cluster, the cluster step's) or grid.sync() (the resident
// step's). Thread 0 of block 0 writes the SM cycles its loop took.
template <bool Cluster>
__global__ void sync_kernel(int64_t iterations, long long* cycles) {
  const auto group = [] {
    if constexpr (Cluster) return cg::this_cluster();
    else return cg::this_grid();
  }();
  group.sync();
  const long long start = clock64();
  for (int64_t k = 0; k < iterations; ++k) group.sync();
  if (blockIdx.x == 0 && threadIdx.x == 0) *cycles = clock64() - start;
}

// A grid barrier of grid_barrier.cuh alone.
template <class Barrier>
__global__ void barrier_kernel(int64_t iterations, long long* cycles, unsigned* count) {
  Barrier barrier{count};
  barrier();
  const long long start = clock64();
  for (int64_t k = 0; k < iterations; ++k) barrier();
  if (blockIdx.x == 0 && threadIdx.x == 0) *cycles = clock64() - start;
}

// The cluster step's exchange without its arithmetic: each thread reads 6 positions of the next
// block's buffer through distributed shared memory (remote = 1; 0: its own block's, plain
// shared loads), writes its own into the other buffer, and the cluster waits.
__global__ void cluster_exchange_kernel(int64_t iterations, long long* cycles, real* sink, int remote) {
  const cg::cluster_group cluster = cg::this_cluster();
  extern __shared__ real buffer[];  // 2 x blockDim.x
  const unsigned t = threadIdx.x, n = blockDim.x;
  buffer[t] = t;
  buffer[n + t] = 0;
  cluster.sync();
  real* other = remote ? cluster.map_shared_rank(buffer, (cluster.block_rank() + 1) % cluster.num_blocks()) : buffer;
  real acc = 0;
  const long long start = clock64();
  unsigned cur = 0;
  for (int64_t k = 0; k < iterations; ++k) {
    real sum = 0;
#pragma unroll
    for (int s = 0; s < 6; ++s) sum += *(volatile real*)&other[cur + (t + 37 * s) % n];
    buffer[n - cur + t] = sum * real(0.5);
    acc += sum;
    cur = n - cur;
    cluster.sync();
  }
  if (blockIdx.x == 0 && threadIdx.x == 0) *cycles = clock64() - start;
  if (acc == real(-1)) *sink = acc;  // keeps the loads
}

// Dependent loads, each address from the previous value. where: 0 this block's shared memory, 1
// the next block's (distributed shared memory), 2 global memory through L2 (ld.global.cg), 3
// this block's shared memory through its distributed shared memory address (mapa to its own rank).
__global__ void chain_kernel(int where, const int* global_ring, int64_t iterations, long long* cycles, int* sink) {
  const cg::cluster_group cluster = cg::this_cluster();
  __shared__ int ring[1024];
  for (int k = threadIdx.x; k < 1024; k += blockDim.x) ring[k] = (k + 97) % 1024;
  cluster.sync();
  if (blockIdx.x == 0 && threadIdx.x == 0) {
    const int* remote = cluster.map_shared_rank(ring, where == 3 ? 0 : 1);
    int at = 0;
    const long long start = clock64();
    for (int64_t k = 0; k < iterations; ++k) {
      if (where == 0) at = *(volatile int*)&ring[at];
      else if (where == 1 || where == 3) at = *(volatile const int*)&remote[at];
      else at = __ldcg(global_ring + at);
    }
    *cycles = clock64() - start;
    *sink = at;
  }
  cluster.sync();  // the other block's shared memory stays until the chain is done
}

// One spring's force factor after another, each length from the previous factor.
__global__ void spring_chain_kernel(int64_t iterations, long long* cycles, real* sink) {
  real r2 = 1.0201;
  const long long start = clock64();
  for (int64_t k = 0; k < iterations; ++k) r2 = real(1.0201) + real(1e-3) * culsm::spring_force_factor(1.0, 1.0, 1.21, r2);
  *cycles = clock64() - start;
  *sink = r2;
}

// Six independent spring chains per iteration, as a particle's six slots: as long as one chain
// when the compiler interleaves them, six times as long when each division's and square root's
// slow-path branch keeps it from doing so.
__global__ void spring_ilp_kernel(int64_t iterations, long long* cycles, real* sink) {
  real r2[6];
  for (int s = 0; s < 6; ++s) r2[s] = 1.0201 + 1e-4 * s;
  const long long start = clock64();
  for (int64_t k = 0; k < iterations; ++k) {
#pragma unroll
    for (int s = 0; s < 6; ++s) r2[s] = real(1.0201) + real(1e-3) * culsm::spring_force_factor(1.0, 1.0, 1.21, r2[s]);
  }
  *cycles = clock64() - start;
  real sum = 0;
  for (int s = 0; s < 6; ++s) sum += r2[s];
  *sink = sum;
}

// One particle's whole step of arithmetic in 2D with 6 slots (sum_slot_forces, finish_component:
// the resident and cluster steps' body) as a dependent chain, the neighbours held still: the
// latency a step pays after its loads and before its store, however many particles run.
__global__ void particle_chain_kernel(int64_t iterations, long long* cycles, real* sink) {
  __shared__ culsm::SlotParams table[1];
  table[0] = culsm::SlotParams{1.0, 1.0, 1.21, 0.0};
  __syncthreads();
  const real angle[6][2] = {{1, 0}, {0.5, 0.8660254}, {-0.5, 0.8660254}, {-1, 0}, {-0.5, -0.8660254}, {0.5, -0.8660254}};
  real nbx[6][2];
  int32_t w[6];
  for (int s = 0; s < 6; ++s) {
    w[s] = 0;
    for (int c = 0; c < 2; ++c) nbx[s][c] = 1.004 * angle[s][c];
  }
  real x[2] = {1e-3, -2e-3}, v[2] = {0, 0};
  const long long start = clock64();
  for (int64_t k = 0; k < iterations; ++k) {
    real d[6][2], out[2] = {0, 0};
#pragma unroll
    for (int s = 0; s < 6; ++s)
#pragma unroll
      for (int c = 0; c < 2; ++c) d[s][c] = nbx[s][c] - x[c];
    culsm::sum_slot_forces<2, 6>(w, d, table, out);
#pragma unroll
    for (int c = 0; c < 2; ++c)
      culsm::finish_component<culsm::StepEnd::fused_next_initial>(x[c], v[c], out[c], 0.01, 0.05, 0.1, false, 0.0);
  }
  *cycles = clock64() - start;
  *sink = x[0] + x[1];
}

struct Timer {
  cudaEvent_t a{}, b{};
  Timer() {
    check(cudaEventCreate(&a), "cudaEventCreate");
    check(cudaEventCreate(&b), "cudaEventCreate");
  }
  ~Timer() {
    cudaEventDestroy(a);
    cudaEventDestroy(b);
  }
};

// Runs `launch` twice (the first warms up), prints ns and cycles per iteration.
template <class Launch>
void measure(const char* what, int64_t iterations, long long* cycles, Launch launch) {
  Timer t;
  launch();
  check(cudaDeviceSynchronize(), what);
  check(cudaEventRecord(t.a), "cudaEventRecord");
  launch();
  check(cudaEventRecord(t.b), "cudaEventRecord");
  check(cudaEventSynchronize(t.b), what);
  float ms = 0;
  check(cudaEventElapsedTime(&ms, t.a, t.b), "cudaEventElapsedTime");
  long long c = 0;
  check(cudaMemcpy(&c, cycles, sizeof c, cudaMemcpyDeviceToHost), "cudaMemcpy");
  const double ns = 1e6 * ms / static_cast<double>(iterations);
  const double per = static_cast<double>(c) / static_cast<double>(iterations);
  std::printf("%-58s %9.1f ns %9.0f cycles  (%.2f GHz)\n", what, ns, per, per / ns);
}

void launch_cluster(const void* kernel, int blocks, int threads, size_t shared, void** args) {
  const culsm::ClusterLaunch launch(blocks, threads, shared, nullptr);
  check(cudaLaunchKernelExC(&launch.config, kernel, args), "cudaLaunchKernelExC");
}

}  // namespace

int main() {
  cudaDeviceProp prop{};
  check(cudaGetDeviceProperties(&prop, 0), "cudaGetDeviceProperties");
  std::printf("%s, %d SMs\n", prop.name, prop.multiProcessorCount);
  long long* cycles = nullptr;
  real* rsink = nullptr;
  int *isink = nullptr, *ring = nullptr;
  check(cudaMalloc(&cycles, sizeof *cycles), "cudaMalloc");
  check(cudaMalloc(&rsink, sizeof *rsink), "cudaMalloc");
  check(cudaMalloc(&isink, sizeof *isink), "cudaMalloc");
  check(cudaMalloc(&ring, (1 << 20) * sizeof(int)), "cudaMalloc");
  {  // a ring of 1M ints (4 MiB, in L2), stride 4099 ints: each load a new line
    int* host = new int[1 << 20];
    for (int k = 0; k < (1 << 20); ++k) host[k] = (k + 4099) % (1 << 20);
    check(cudaMemcpy(ring, host, (1 << 20) * sizeof(int), cudaMemcpyHostToDevice), "cudaMemcpy");
    delete[] host;
  }
  for (const void* k : {reinterpret_cast<const void*>(sync_kernel<true>),
                        reinterpret_cast<const void*>(cluster_exchange_kernel)})
    check(cudaFuncSetAttribute(k, cudaFuncAttributeNonPortableClusterSizeAllowed, 1), "cudaFuncSetAttribute");

  int64_t iterations = 100000;
  char what[96];
  for (const int threads : {192, 768})
    for (const int blocks : {1, 2, 4, 8, 16}) {
      void* args[] = {&iterations, &cycles};
      std::snprintf(what, sizeof what, "cluster.sync, %d blocks x %d threads", blocks, threads);
      measure(what, iterations, cycles, [&] {
        launch_cluster(reinterpret_cast<const void*>(sync_kernel<true>), blocks, threads, 0, args);
      });
    }
  for (int remote = 1; remote >= 0; --remote) {
    for (const int threads : {192, 768}) {
      void* args[] = {&iterations, &cycles, &rsink, &remote};
      std::snprintf(what, sizeof what, "cluster exchange (6 %s loads, store, sync), 16 x %d",
                    remote ? "remote" : "local", threads);
      measure(what, iterations, cycles, [&] {
        launch_cluster(reinterpret_cast<const void*>(cluster_exchange_kernel), 16, threads,
                       2 * threads * sizeof(real), args);
      });
    }
  }
  int64_t grid_iterations = 20000;
  unsigned* count = nullptr;
  check(cudaMalloc(&count, culsm::kGridBarrierWords * sizeof(unsigned)), "cudaMalloc");
  // The resident step's grids: one lane in blocks of 128 at 3k, 12k, 47k; 2-8 lanes in blocks of
  // 256 (375 blocks: 8 lanes at 12k, 4 at 24k, 2 at 47k); and 2 lanes at 47k at one block per SM,
  // in blocks of 768 (the spread grid is 128 x 736) and 1024.
  const int grids[][2] = {{24, 128}, {94, 128}, {368, 128}, {132, 256}, {188, 256}, {375, 256}, {123, 768}, {92, 1024}};
  for (const auto& g : grids) {
    const int blocks = g[0], threads = g[1];
    void* args[] = {&grid_iterations, &cycles};
    std::snprintf(what, sizeof what, "grid.sync, %d blocks x %d threads", blocks, threads);
    measure(what, grid_iterations, cycles, [&] {
      check(cudaLaunchCooperativeKernel(reinterpret_cast<const void*>(sync_kernel<false>), blocks, threads, args),
            "cudaLaunchCooperativeKernel");
    });
    const std::pair<const char*, const void*> barriers[] = {
        {"CountBarrier", reinterpret_cast<const void*>(barrier_kernel<culsm::CountBarrier>)},
        {"FlagBarrier", reinterpret_cast<const void*>(barrier_kernel<culsm::FlagBarrier>)}};
    for (const auto& barrier : barriers) {
      void* bargs[] = {&grid_iterations, &cycles, &count};
      std::snprintf(what, sizeof what, "%s, %d blocks x %d threads", barrier.first, blocks, threads);
      measure(what, grid_iterations, cycles, [&] {
        check(cudaMemset(count, 0, culsm::kGridBarrierWords * sizeof(unsigned)), "cudaMemset");
        check(cudaLaunchCooperativeKernel(barrier.second, blocks, threads, bargs), "cudaLaunchCooperativeKernel");
      });
    }
  }
  const char* chains[] = {"dependent load chain: shared memory", "dependent load chain: another block's shared memory",
                          "dependent load chain: L2 (ld.global.cg)",
                          "dependent load chain: own shared memory via its cluster address"};
  for (int where = 0; where < 4; ++where) {
    void* args[] = {&where, &ring, &iterations, &cycles, &isink};
    measure(chains[where], iterations, cycles, [&] {
      launch_cluster(reinterpret_cast<const void*>(chain_kernel), 2, 32, 0, args);
    });
  }
  measure("dependent chain: one spring's force factor (sqrt, divide)", iterations, cycles, [&] {
    spring_chain_kernel<<<1, 1>>>(iterations, cycles, rsink);
  });
  measure("six independent spring chains (a particle's slots)", iterations, cycles, [&] {
    spring_ilp_kernel<<<1, 1>>>(iterations, cycles, rsink);
  });
  measure("one particle's step arithmetic, 2D, 6 slots (dependent)", iterations, cycles, [&] {
    particle_chain_kernel<<<1, 1>>>(iterations, cycles, rsink);
  });
  check(cudaGetLastError(), "launch");
  return 0;
}
