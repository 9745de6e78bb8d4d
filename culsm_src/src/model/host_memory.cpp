#include "model/host_memory.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <sstream>

#include "io/errors.hpp"
#include "model/system.hpp"

namespace culsm {
namespace {

using Bytes = std::optional<uint64_t>;

// Values above this are "no limit" (cgroup v1 reports unlimited as ~2^63 rounded to a page).
constexpr uint64_t kUnlimited = uint64_t{1} << 60;

// The number in a one-value file (cgroup memory.max, memory.limit_in_bytes); none for "max".
Bytes read_number(const std::string& path) {
  std::ifstream in(path);
  uint64_t v = 0;
  if (!(in >> v)) return std::nullopt;
  return v;
}

// "KEY value [kB]" lines (/proc/meminfo, /proc/self/status, memory.stat); kB values in bytes.
Bytes read_key(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string k, unit;
    uint64_t v = 0;
    if (!(ls >> k >> v) || k != key) continue;
    ls >> unit;
    return unit == "kB" ? v * 1024 : v;
  }
  return std::nullopt;
}

// The memory cgroup's limit less its working set; none when there is no limit. cgroup v2 ("0::P")
// is checked at P and every ancestor (a job step inherits its job's limit), v1 at its own group.
Bytes cgroup_available() {
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  Bytes best;
  auto consider = [&](Bytes limit, Bytes usage, Bytes inactive_file) {
    if (!limit || *limit >= kUnlimited || !usage) return;
    const uint64_t used = *usage - std::min(*usage, inactive_file.value_or(0));
    const uint64_t left = *limit > used ? *limit - used : 0;
    if (!best || left < *best) best = left;
  };
  while (std::getline(in, line)) {
    const auto a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1);
    std::string path = line.substr(b + 1);
    if (controllers.empty()) {  // v2
      for (;;) {
        const std::string dir = "/sys/fs/cgroup" + (path == "/" ? std::string() : path);
        consider(read_number(dir + "/memory.max"), read_number(dir + "/memory.current"),
                 read_key(dir + "/memory.stat", "inactive_file"));
        if (path.empty() || path == "/") break;
        path = path.substr(0, path.rfind('/'));
        if (path.empty()) path = "/";
      }
    } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {  // v1
      // Inside a container the group's own folder is mounted as the hierarchy's root.
      for (const std::string& dir : {"/sys/fs/cgroup/memory" + path, std::string("/sys/fs/cgroup/memory")}) {
        const Bytes limit = read_number(dir + "/memory.limit_in_bytes");
        if (!limit) continue;
        consider(limit, read_number(dir + "/memory.usage_in_bytes"),
                 read_key(dir + "/memory.stat", "total_inactive_file"));
        break;
      }
    }
  }
  return best;
}

// RLIMIT less what is in use, when the limit is set.
Bytes rlimit_left(int resource, Bytes in_use) {
  rlimit rl{};
  if (getrlimit(resource, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY || !in_use) return std::nullopt;
  const uint64_t cap = rl.rlim_cur;
  return cap > *in_use ? cap - *in_use : 0;
}

Bytes address_space_in_use() {
  std::ifstream in("/proc/self/statm");
  uint64_t pages = 0;
  if (!(in >> pages)) return std::nullopt;
  return pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

std::string mib(uint64_t bytes) { return std::to_string(bytes >> 20); }

}  // namespace

HostMemory available_host_memory() {
  HostMemory out;
  auto take = [&](Bytes b, const char* name) {
    if (b && *b < out.bytes) out = {*b, name};
  };
  take(read_key("/proc/meminfo", "MemAvailable:"), "MemAvailable");
  take(rlimit_left(RLIMIT_AS, address_space_in_use()), "ulimit -v");
  take(rlimit_left(RLIMIT_DATA, read_key("/proc/self/status", "VmData:")), "ulimit -d");
  take(cgroup_available(), "cgroup memory limit");
  return out;
}

uint64_t scene_host_bytes(int64_t n, int64_t m) {
  // System: id, type, x, v, f (3 components); spring ends and type, K, R0, cutoff code.
  constexpr uint64_t particle = sizeof(int64_t) + sizeof(int32_t) + 9 * sizeof(real);
  constexpr uint64_t spring = 3 * sizeof(int32_t) + 3 * sizeof(real);
  // The backend's copy: type and x, v, f in 2D per particle; per spring the same spring arrays
  // and the permutation back to System order (backend/device_arrays.hpp).
  constexpr uint64_t flat_particle = sizeof(int32_t) + 6 * sizeof(real);
  constexpr uint64_t flat_spring = spring + sizeof(int64_t);
  return static_cast<uint64_t>(n) * (particle + flat_particle) + static_cast<uint64_t>(m) * (spring + flat_spring);
}

void require_host_memory(uint64_t bytes, const std::string& what) {
  const HostMemory avail = available_host_memory();
  if (bytes <= avail.bytes) return;
  throw ResourceError(what + " needs at least " + mib(bytes) + " MiB of host memory, " + mib(avail.bytes) +
                      " MiB are available (" + avail.limit + ")");
}

}  // namespace culsm
