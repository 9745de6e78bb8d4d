// Built instead of backend/cuda/ when the engine is configured without CUDA.
#include "backend/backend.hpp"
#include "io/errors.hpp"

namespace culsm {

bool cuda_compiled() { return false; }
int cuda_device_count() { return 0; }
void start_cuda_initialisation() {}
void finish_cuda_initialisation() {}
std::unique_ptr<Backend> make_cuda_backend(StepChoice, Precision, int) {
  throw Error(kExitUsage, "this culsm was built without CUDA");
}

}  // namespace culsm
