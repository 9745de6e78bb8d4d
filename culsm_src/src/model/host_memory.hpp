// Host memory: what a scene needs and what this process may still allocate, so that a scene that
// cannot fit is refused before its arrays exist (exit code 5, both numbers in the message) rather
// than dying halfway in a bad_alloc or, with overcommit, in the kernel's OOM killer.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

namespace culsm {

struct HostMemory {
  uint64_t bytes = std::numeric_limits<uint64_t>::max();  // max: no limit could be read
  std::string limit;  // the binding one: "MemAvailable", "ulimit -v", "ulimit -d", "cgroup memory limit"
};

// The smallest of: MemAvailable (/proc/meminfo), RLIMIT_AS less the address space in use,
// RLIMIT_DATA less the data segment in use, and the memory cgroup's limit less its working set
// (usage less inactive page cache, which the kernel reclaims first: the kubelet's definition).
HostMemory available_host_memory();

// A lower bound on the host memory of a run with n particles and m springs: the host state
// (System) plus the backend's flat copy of it (FlatModel, and the CPU backend's x, v, f in 2D).
uint64_t scene_host_bytes(int64_t n, int64_t m);

// Throws ResourceError "WHAT needs at least X MiB of host memory, Y MiB are available (LIMIT)"
// when bytes exceed available_host_memory().
void require_host_memory(uint64_t bytes, const std::string& what);

}  // namespace culsm
