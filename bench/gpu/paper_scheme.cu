// Baseline for the GPU benchmark: the original CuLSM's scheme, one thread per spring with
// atomicAdd on the particle forces and a separate launch and device synchronisation per stage,
// on the same physics headers as the engine. It exists so that bench/bench_gpu.py measures the
// engine's speed-up over that design instead of assuming it.
//   usage: culsm_paper_scheme SETUP DT STEPS
// SETUP is a culsm script without `run` (bench/throughput_lattice.py writes one per specimen):
// the engine's own command executor builds the system from it, so both runs step the same
// springs, masses and clamps.
#include <cuda_runtime.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "app/session.hpp"
#include "io/errors.hpp"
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
  int* fixed;     // per particle type: x and y prescribed (the benchmark's clamps fix both)
  double* vfix;   // per particle type: prescribed x velocity
  double hdtm, dt;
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

__device__ bool fixed_type(const Arrays& a, int i) { return a.fixed[a.type[i]] != 0; }
__device__ double clamp_v(const Arrays& a, int i) { return a.vfix[a.type[i]]; }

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
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s SETUP DT STEPS\n", argv[0]);
    return 1;
  }
  Session session;
  session.options.quiet = true;
  std::ifstream in(argv[1]);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  try {
    execute_script(session, lines, argv[1]);
  } catch (const Error& e) {
    std::fprintf(stderr, "culsm_paper_scheme: %s\n", e.what());
    return e.code();
  }
  const System& sys = session.sys;
  const double dt = std::atof(argv[2]);
  const long steps = std::atol(argv[3]);
  std::vector<int> fixed(sys.ptypes.size(), 0);
  std::vector<double> vfix(sys.ptypes.size(), 0);
  for (size_t t = 1; t < sys.ptypes.size(); ++t) {
    fixed[t] = sys.ptypes[t].is_fixed();
    vfix[t] = sys.ptypes[t].v_fixed[0];
    if (sys.ptypes[t].mass != sys.ptypes[1].mass) {
      std::fprintf(stderr, "culsm_paper_scheme: one mass for all types expected\n");
      return 2;
    }
  }
  Arrays a{};
  a.n = static_cast<int>(sys.n());
  a.m = static_cast<int>(sys.m());
  a.x = upload(sys.x[0]);
  a.y = upload(sys.x[1]);
  a.vx = upload(sys.v[0]);
  a.vy = upload(sys.v[1]);
  a.fx = upload(std::vector<double>(a.n, 0));
  a.fy = upload(std::vector<double>(a.n, 0));
  a.k = upload(sys.k);
  a.r0 = upload(sys.r0);
  a.code = upload(sys.cutoff_code);
  a.si = upload(sys.si);
  a.sj = upload(sys.sj);
  a.type = upload(sys.type);
  a.fixed = upload(fixed);
  a.vfix = upload(vfix);
  a.hdtm = 0.5 * dt / sys.ptypes[1].mass;
  a.dt = dt;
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
