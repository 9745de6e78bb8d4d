// Baseline for the GPU benchmark: the original CuLSM's scheme, one thread per spring with
// atomicAdd on the particle forces and a separate launch and device synchronisation per stage,
// on the same physics headers as the engine. It exists so that bench/bench_gpu.py measures the
// engine's speed-up over that design instead of assuming it.
//   usage: culsm_paper_scheme DATA K R0 RC DT STEPS
// DATA is a lattice of bench/throughput_lattice.py (atomic style, unit spacing): springs between
// neighbours at 0.9..1.1 as the engine's create_bonds makes them, all with K R0 RC; types 2 and 3
// are the left (held) and right (pulled at 1e-4) clamps.
#include <cuda_runtime.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "io/data_file.hpp"
#include "model/create_bonds.hpp"
#include "physics/integrator.hpp"
#include "physics/spring_law.hpp"

using namespace culsm;

#define CHECK(call)                                                                       \
  do {                                                                                    \
    const cudaError_t e_ = (call);                                                        \
    if (e_ != cudaSuccess) {                                                              \
      std::fprintf(stderr, "%s: %s\n", #call, cudaGetErrorString(e_));                    \
      std::exit(6);                                                                       \
    }                                                                                     \
  } while (0)

namespace {

struct Arrays {
  int n, m;
  double *x, *y, *vx, *vy, *fx, *fy, *k, *r0, *code;
  int *si, *sj, *type;
  double hdtm, dt, vpull;
};

__global__ void zero_forces(Arrays a) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < a.n) a.fx[i] = a.fy[i] = 0;
}

__global__ void spring_forces(Arrays a) {
  const int s = blockIdx.x * blockDim.x + threadIdx.x;
  if (s >= a.m) return;
  const int i = a.si[s], j = a.sj[s];
  const double dx = a.x[j] - a.x[i], dy = a.y[j] - a.y[i], r2 = dx * dx + dy * dy;
  const double code = a.code[s];
  const double fac = spring_force_factor(a.k[s], a.r0[s], code, r2);
  a.code[s] = next_cutoff_code(code, r2);
  atomicAdd(&a.fx[i], fac * dx);
  atomicAdd(&a.fy[i], fac * dy);
  atomicAdd(&a.fx[j], -fac * dx);
  atomicAdd(&a.fy[j], -fac * dy);
}

__device__ bool fixed_type(const Arrays& a, int i) { return a.type[i] == 2 || a.type[i] == 3; }
__device__ double clamp_v(const Arrays& a, int i) { return a.type[i] == 3 ? a.vpull : 0.0; }

__global__ void final_kick(Arrays a) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= a.n || fixed_type(a, i)) return;
  final_integrate(a.vx[i], a.fx[i], a.hdtm, false, 0);
  final_integrate(a.vy[i], a.fy[i], a.hdtm, false, 0);
}

__global__ void boundary(Arrays a) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= a.n || !fixed_type(a, i)) return;
  a.vx[i] = clamp_v(a, i);
  a.vy[i] = 0;
}

__global__ void initial_kick_drift(Arrays a) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= a.n) return;
  const bool f = fixed_type(a, i);
  initial_integrate(a.x[i], a.vx[i], a.fx[i], a.hdtm, a.dt, f, clamp_v(a, i));
  initial_integrate(a.y[i], a.vy[i], a.fy[i], a.hdtm, a.dt, f, 0);
}

template <typename T>
T* upload(const std::vector<T>& h) {
  T* d = nullptr;
  CHECK(cudaMalloc(&d, h.size() * sizeof(T)));
  CHECK(cudaMemcpy(d, h.data(), h.size() * sizeof(T), cudaMemcpyHostToDevice));
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s DATA K R0 RC DT STEPS\n", argv[0]);
    return 1;
  }
  System sys = read_data_file(argv[1]);
  for (const auto& [ti, tj] : {std::pair{1, 3}, {1, 1}, {2, 2}, {3, 3}, {1, 2}}) create_bonds(sys, ti, tj, 1, 0.9, 1.1);
  const double k = std::atof(argv[2]), r0 = std::atof(argv[3]), rc = std::atof(argv[4]), dt = std::atof(argv[5]);
  const long steps = std::atol(argv[6]);
  Arrays a{};
  a.n = static_cast<int>(sys.n());
  a.m = static_cast<int>(sys.m());
  a.x = upload(sys.x[0]);
  a.y = upload(sys.x[1]);
  a.vx = upload(sys.v[0]);
  a.vy = upload(sys.v[1]);
  a.fx = upload(std::vector<double>(a.n, 0));
  a.fy = upload(std::vector<double>(a.n, 0));
  a.k = upload(std::vector<double>(a.m, k));
  a.r0 = upload(std::vector<double>(a.m, r0));
  a.code = upload(std::vector<double>(a.m, encode_cutoff(SpringStyle::leb, rc)));
  a.si = upload(sys.si);
  a.sj = upload(sys.sj);
  a.type = upload(sys.type);
  a.hdtm = 0.5 * dt / sys.ptypes[1].mass;
  a.dt = dt;
  a.vpull = 1e-4;
  const int b = 256, gn = (a.n + b - 1) / b, gm = (a.m + b - 1) / b;
  auto step = [&] {  // five launches, each followed by a device synchronisation, as the original
    zero_forces<<<gn, b>>>(a);
    CHECK(cudaDeviceSynchronize());
    spring_forces<<<gm, b>>>(a);
    CHECK(cudaDeviceSynchronize());
    final_kick<<<gn, b>>>(a);
    CHECK(cudaDeviceSynchronize());
    boundary<<<gn, b>>>(a);
    CHECK(cudaDeviceSynchronize());
    initial_kick_drift<<<gn, b>>>(a);
    CHECK(cudaDeviceSynchronize());
  };
  for (int w = 0; w < 20; ++w) step();
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 0; s < steps; ++s) step();
  CHECK(cudaGetLastError());
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("Loop time of %.6g s on paper-scheme for %ld steps with %d particles: %.4g particle-steps/s\n", sec,
              steps, a.n, steps * static_cast<double>(a.n) / sec);
  return 0;
}
