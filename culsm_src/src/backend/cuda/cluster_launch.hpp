// cudaLaunchKernelEx's configuration for a launch of one thread-block cluster (sm_90 and later):
// the grid is the cluster. Shared by the cluster step (cuda_backend.cu) and the latency tool
// (bench/gpu/step_latency.cu), so both time and run the same launch.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

namespace culsm {

// Points at its own attribute, so it is neither copied nor moved.
struct ClusterLaunch {
  cudaLaunchConfig_t config{};
  cudaLaunchAttribute attribute{};
  ClusterLaunch(int blocks, int threads, size_t shared, cudaStream_t stream) {
    attribute.id = cudaLaunchAttributeClusterDimension;
    attribute.val.clusterDim.x = static_cast<unsigned>(blocks);
    attribute.val.clusterDim.y = 1;
    attribute.val.clusterDim.z = 1;
    config.gridDim = dim3(static_cast<unsigned>(blocks));
    config.blockDim = dim3(static_cast<unsigned>(threads));
    config.dynamicSmemBytes = shared;
    config.stream = stream;
    config.attrs = &attribute;
    config.numAttrs = 1;
  }
  ClusterLaunch(const ClusterLaunch&) = delete;
  ClusterLaunch& operator=(const ClusterLaunch&) = delete;
};

}  // namespace culsm
