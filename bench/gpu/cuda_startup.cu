// The fixed cost a CuLSM process pays on a GPU before and after its steps, stage by stage, so the
// paper cadence's set-up (bench/gpu_check.sh) can be split into what the engine does and what
// the CUDA runtime does: creating the primary context (cudaFree(nullptr), which CuLSM overlaps
// with reading its input), the first allocation, the first launch of a kernel (module loading),
// and the context's destruction (which CuLSM pays at exit, after its last output).
//   usage: culsm_cuda_startup [exit]   (prints one line per stage, milliseconds since the previous
//   one; `exit` frees nothing and leaves the context to the process's exit, std::_Exit: the
//   process wall then says whether the driver's own clean-up is cheaper than cudaDeviceReset)
#include <cuda_runtime.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

__global__ void touch(double* p) { p[threadIdx.x] = threadIdx.x; }

void check(cudaError_t err, const char* what) {
  if (err == cudaSuccess) return;
  std::fprintf(stderr, "culsm_cuda_startup: %s: %s\n", what, cudaGetErrorString(err));
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  const bool leave_to_exit = argc > 1 && std::strcmp(argv[1], "exit") == 0;
  using clock = std::chrono::steady_clock;
  auto last = clock::now();
  auto stage = [&last](const char* name) {
    const auto now = clock::now();
    std::printf("%-36s %8.2f ms\n", name, std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
  };
  int count = 0;
  check(cudaGetDeviceCount(&count), "cudaGetDeviceCount");
  stage("driver (cudaGetDeviceCount)");
  check(cudaFree(nullptr), "cudaFree(nullptr)");
  stage("primary context (cudaFree(nullptr))");
  double* p = nullptr;
  check(cudaMalloc(&p, size_t{10} << 20), "cudaMalloc");
  stage("first allocation (10 MiB)");
  size_t free_bytes = 0, total_bytes = 0;
  check(cudaMemGetInfo(&free_bytes, &total_bytes), "cudaMemGetInfo");
  stage("cudaMemGetInfo");
  touch<<<1, 32>>>(p);
  check(cudaDeviceSynchronize(), "first launch");
  stage("first launch and sync (module load)");
  touch<<<1, 32>>>(p);
  check(cudaDeviceSynchronize(), "second launch");
  stage("second launch and sync");
  if (leave_to_exit) {
    std::fflush(stdout);
    std::_Exit(0);
  }
  check(cudaFree(p), "cudaFree");
  check(cudaDeviceReset(), "cudaDeviceReset");
  stage("teardown (cudaDeviceReset)");
  return 0;
}
